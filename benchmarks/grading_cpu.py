"""Where a graded submission's CPU time goes: the grader, bubblewrap, the kernel.

    python -m benchmarks.grading_cpu                      # 3 rounds, classes of 1 and 5
    python -m benchmarks.grading_cpu --tree /tmp/before   # and an older tree, side by side

A shared machine's wall clock measures its queue; CPU seconds measure the
work. Each round runs ``tmlib-course grade-all --jobs 1`` on a class of one
copy of notebook 01's solution and on a class of ``--copies`` copies, and
watches every process of its tree in ``/proc`` (each one's user + system
time, last seen before it ended). What one more submission costs is the
difference of the two runs over ``copies - 1``, per kind of process: the
class's own process (``grade-all``), the grader processes (``grade``, one per
submission where there is one), ``bwrap`` and the sandboxed ``kernel``;
"unseen" is what the waited-for processes cost in all (``getrusage``) beyond
what was watched: processes too short-lived to be seen. Each ``--tree`` (a
checkout of the course, ``.`` by default) is run in turn in every round, so
that the machine's load weighs on them alike; the figures are the medians of
the rounds.
"""

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
KINDS = ("grade-all", "grade", "bwrap", "kernel", "other", "unseen")
_TICK = os.sysconf("SC_CLK_TCK")
_PERIOD = 0.05  # seconds between two looks at /proc


def _kind(cmdline: list[str]) -> str:
    text = " ".join(cmdline)
    if "ipykernel_launcher" in text:
        return "kernel"
    if cmdline and Path(cmdline[0]).name == "bwrap":
        return "bwrap"
    if "tmlib.course.cli" in text:
        return "grade-all" if "grade-all" in cmdline else "grade"
    if "multiprocessing.forkserver" in text:  # the server graders are forked from, and they
        return "grade"
    return "other"


def _tree(top: int) -> dict[int, tuple[int, str, float]]:
    """pid -> (parent, kind, CPU seconds) for ``top`` and its descendants."""
    seen = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            stat = open(f"/proc/{entry.name}/stat").read()
            cmd = open(f"/proc/{entry.name}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        cpu = (int(fields[11]) + int(fields[12])) / _TICK
        seen[int(entry.name)] = (int(fields[1]), [c.decode(errors="replace") for c in cmd], cpu)
    ours, frontier = {top}, {top}
    while frontier:
        frontier = {p for p, (parent, _, _) in seen.items() if parent in frontier} - ours
        ours |= frontier
    return {p: (seen[p][0], _kind(seen[p][1]), seen[p][2]) for p in ours if p in seen}


def _class_cpu(tree: Path, copies: int, work: Path) -> dict[str, float]:
    """CPU seconds per kind of process of one ``grade-all`` of ``copies`` copies."""
    subs = work / "submissions"
    shutil.rmtree(work, ignore_errors=True)
    subs.mkdir(parents=True)
    for k in range(copies):
        shutil.copy(tree / NB01.relative_to(ROOT), subs / f"student{k:03d}.ipynb")
    env = {**os.environ, "PYTHONPATH": str(tree)}
    cmd = [sys.executable, "-m", "tmlib.course.cli", "grade-all", str(subs)]
    cmd += ["--key", str(tree / NB01.relative_to(ROOT)), "--jobs", "1", "--out", str(work / "out")]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.Popen(  # not run in a checkout: PYTHONPATH says which tmlib
        cmd, env=env, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    last: dict[int, tuple[str, float]] = {}
    while proc.poll() is None:
        for pid, (_, kind, cpu) in _tree(proc.pid).items():
            if pid in last and kind == "other":  # an ended process has no command line
                kind = last[pid][0]
            last[pid] = (kind, cpu)
        time.sleep(_PERIOD)
    said = proc.stdout.read().decode(errors="replace")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0 or said.count(": 18.0 (graded") != copies:
        raise SystemExit(f"{tree}: not every copy got 18/18:\n{said}")
    cpu = dict.fromkeys(KINDS, 0.0)
    for kind, seconds in last.values():
        cpu[kind] += seconds
    waited = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    cpu["unseen"] = max(0.0, waited - sum(cpu.values()))
    return cpu


def main(argv=()):
    p = argparse.ArgumentParser(prog="python -m benchmarks.grading_cpu")
    p.add_argument("--copies", type=int, default=5, help="submissions in the larger class (5)")
    p.add_argument("--rounds", type=int, default=3, help="rounds, each tree once a round (3)")
    p.add_argument("--tree", action="append", default=[], help="a checkout to compare (repeat)")
    args = p.parse_args(list(argv))
    if args.copies < 2 or args.rounds < 1:
        p.error(f"--copies must be >= 2 and --rounds >= 1, got {args.copies} and {args.rounds}")
    trees = [Path(t).resolve() for t in args.tree] or [ROOT]
    per: dict[Path, list[dict[str, float]]] = {t: [] for t in trees}
    with tempfile.TemporaryDirectory(prefix="grading-cpu-") as tmp:
        for r in range(args.rounds):
            for t in trees:
                one = _class_cpu(t, 1, Path(tmp) / "one")
                many = _class_cpu(t, args.copies, Path(tmp) / "many")
                extra = {k: (many[k] - one[k]) / (args.copies - 1) for k in KINDS}
                per[t].append(extra)
                load = " ".join(f"{x:.1f}" for x in os.getloadavg())
                print(
                    f"round {r + 1} {t}: {sum(extra.values()):.2f} CPU s a submission "
                    f"(a class of one: {sum(one.values()):.2f} s; load {load})",
                    flush=True,
                )
    print(f"\nCPU seconds one more submission costs (median of {args.rounds} rounds)")
    print(f"{'tree':30s}" + "".join(f"{k:>10s}" for k in KINDS) + f"{'total':>10s}")
    for t, rounds in per.items():
        med = {k: statistics.median(x[k] for x in rounds) for k in KINDS}
        total = statistics.median(sum(x.values()) for x in rounds)
        name = str(t) if len(str(t)) <= 29 else "..." + str(t)[-26:]
        print(f"{name:30s}" + "".join(f"{med[k]:10.2f}" for k in KINDS) + f"{total:10.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
