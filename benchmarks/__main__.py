"""Run every benchmark: ``python -m benchmarks`` (what ``make bench`` does).

Each ``benchmarks/bench_*.py`` module measures its figures side by side with
its peer in one run and prints them; ``python -m benchmarks.bench_x`` runs one.
"""

import importlib
import pkgutil
import sys
import time

import benchmarks


def main(names=()):
    found = sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__))
    chosen = [n for n in found if n.startswith("bench_") and (not names or n[6:] in names)]
    for name in chosen:
        print(f"\n=== {name} ===", flush=True)
        start = time.perf_counter()
        importlib.import_module(f"benchmarks.{name}").main()
        print(f"({name} took {time.perf_counter() - start:.1f} s)", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
