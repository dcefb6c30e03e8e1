"""A class graded in parallel: 100 copies of notebook 01's solution with ``--jobs 2``.

    python -m benchmarks.bench_grading                # 100 copies, --jobs 2
    python -m benchmarks.bench_grading --copies 10    # a quicker look

Goal: the wall time of ``tmlib-course grade-all --jobs 2`` within 1.3 x (copies
x one submission's time / 2), one submission's time being ``grade-all`` on a
single copy (the best of two runs: its grader process, its sandbox, its
kernel). Every copy should score full marks; any that does not is printed
with its results, since a grader that fails fast would flatter the figure.
"""

import argparse
import csv
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from tmlib.course import classroom, grade

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
GOAL = 1.3


def _class_of(folder: Path, copies: int) -> Path:
    subs = folder / "submissions"
    subs.mkdir(parents=True)
    for k in range(copies):
        shutil.copy(NB01, subs / f"student{k:03d}.ipynb")
    return subs


def _run(folder: Path, copies: int, jobs: int) -> float:
    subs = _class_of(folder, copies)
    start = time.perf_counter()
    book = classroom.grade_all(
        subs,
        NB01,
        folder / "out",
        jobs=jobs,
        unsafe=bool(grade.sandbox_problem()),
        progress=lambda *a: None,
    )
    seconds = time.perf_counter() - start
    rows = list(csv.DictReader(open(book, encoding="utf-8")))
    short = [r for r in rows if r["score"] != r["max_score"]]
    for r in short:  # the figure stands, but says what went wrong where
        results = folder / "out" / r["id"] / "results.json"
        said = results.read_text(encoding="utf-8")[:600] if results.exists() else ""
        print(f"  {r['id']}: {r['score']}/{r['max_score']}, {r['status']}\n{said}")
    print(f"  {copies - len(short)} of {copies} full marks in {seconds:.1f} s", flush=True)
    return seconds


def main(argv=()):
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_grading")
    p.add_argument("--copies", type=int, default=100, help="submissions in the class (100)")
    p.add_argument("--jobs", type=int, default=2, help="graded at once (2)")
    args = p.parse_args(list(argv))
    if args.copies < 1 or args.jobs < 1:
        p.error(f"--copies and --jobs must be >= 1, got {args.copies} and {args.jobs}")
    copies, jobs = args.copies, args.jobs
    problem = grade.sandbox_problem()
    print(f"sandbox: {'none (' + problem + ')' if problem else 'bubblewrap'}")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory(prefix="bench-grading-") as tmp:
        tmp = Path(tmp)
        single = min(_run(tmp / f"one{k}", 1, 1) for k in range(2))
        wall = _run(tmp / "class", copies, jobs)
    ideal = copies * single / jobs
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"one submission alone           {single:8.1f} s")
    print(f"{copies} submissions, --jobs {jobs}     {wall:8.1f} s")
    print(f"ideal ({copies} x one / {jobs})          {ideal:8.1f} s")
    verdict = "meets" if wall <= GOAL * ideal else "misses"
    print(f"ratio {wall / ideal:.2f} ({verdict} the goal of {GOAL})")


if __name__ == "__main__":
    main(sys.argv[1:])
