"""Wall time of the whole nbval run over the six notebooks (goal <= 90 s on 2 cores).

    python -m benchmarks.bench_notebooks

The run is the one ``make test`` makes: every notebook executed top to bottom
in a fresh kernel, each cell's output compared with the saved one.
"""

import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NBVAL = [
    sys.executable,
    "-m",
    "pytest",
    "-q",
    "-o",
    "addopts=",
    "--nbval",
    "--nbval-sanitize-with",
    "notebooks/sanitize.cfg",
]


def nbval_seconds(paths):
    start = time.perf_counter()
    run = subprocess.run(NBVAL + paths, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    summary = run.stdout.strip().splitlines()[-1] if run.stdout.strip() else run.stderr[-200:]
    return seconds, run.returncode == 0, summary


def main():
    notebooks = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "notebooks").glob("*.ipynb"))
    print(f"{'run':40s} {'wall':>8s}  result")
    for nb in notebooks:
        seconds, ok, summary = nbval_seconds([nb])
        print(f"{Path(nb).stem:40s} {seconds:7.1f}s  {'ok' if ok else 'FAILED'}: {summary}")
    seconds, ok, summary = nbval_seconds(["notebooks"])
    verdict = "ok" if ok else "FAILED"
    print(f"{'all six in one run':40s} {seconds:7.1f}s  {verdict}: {summary} (goal <= 90 s)")


if __name__ == "__main__":
    main()
