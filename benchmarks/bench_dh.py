"""Denavit-Hartenberg speed: tmlib.dh against sympy.simplify, plain lambdify and roboticstoolbox.

Goals: the Teachmover's T (Eqn 26) derived and simplified in <= 3 s; the fully
populated 6-DOF T turned into a numeric function in <= 10 s; the numeric T for
100,000 configurations in <= 50 ms. Symbolic timings run in fresh processes,
because SymPy caches what it has once computed.

    python -m benchmarks.bench_dh
"""

import subprocess
import sys

import numpy as np

from benchmarks._common import best_of, rtb_teachmover
from tmlib import arm

N_CONFIGS = 100_000
N_PEER = 2_000  # roboticstoolbox's fkine is far slower per configuration: a sample will do

# Each snippet prints the seconds of the part it measures, in a fresh interpreter.
FRESH = {
    "teachmover_T": "from tmlib import dh; t = time.perf_counter(); dh.teachmover_T()",
    "simplify": (
        "import sympy; from tmlib import dh; t = time.perf_counter();"
        " sympy.simplify(dh.chain(dh.TEACHMOVER_DH))"
    ),
    "general cse": (
        "from tmlib import dh; t = time.perf_counter(); T, rows = dh.general_chain(6);"
        " dh.numeric(T, rows)"
    ),
    "general plain": (
        "import sympy; from tmlib import dh; t = time.perf_counter();"
        " T, rows = dh.general_chain(6);"
        " sympy.lambdify([s for r in rows for s in r], list(T), modules='numpy')"
    ),
    "import dh": "t = time.perf_counter(); import tmlib.dh",
}


def fresh_seconds(name):
    code = f"import time; {FRESH[name]}; print(time.perf_counter() - t)"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(run.stdout)


def numpy_chain(q):
    """The same T as a product of five numeric A matrices (Eqn 23 in numpy), for comparison."""
    rows = [(0, np.pi / 2, arm.H, 0), (arm.L, 0, 0, 0), (arm.L, 0, 0, 0)]
    rows += [(0, np.pi / 2, 0, np.pi / 2), (0, 0, arm.LL, 0)]
    t = None
    for k, (a, alpha, d, offset) in enumerate(rows):
        theta = q[:, k] + offset
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        m = np.zeros((len(q), 4, 4))
        m[:, 0, 0], m[:, 0, 1], m[:, 0, 2], m[:, 0, 3] = ct, -ca * st, sa * st, a * ct
        m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3] = st, ca * ct, -sa * ct, a * st
        m[:, 2, 1], m[:, 2, 2], m[:, 2, 3], m[:, 3, 3] = sa, ca, d, 1.0
        t = m if t is None else t @ m
    return t


def row(figure, ours, peer, goal, met):
    mark = "" if met is None else "yes" if met else "NO"
    print(f"{figure:<44} {ours:>14} {peer:>30} {goal:>10} {mark:>4}")


def main():
    from tmlib import dh

    print(f"{'figure':<44} {'tmlib.dh':>14} {'peer':>30} {'goal':>10} {'met':>4}")

    derive, simplify = fresh_seconds("teachmover_T"), fresh_seconds("simplify")
    row("Eqn 26: derive + simplify T (fresh process)", f"{derive:.3f} s",
        f"sympy.simplify {simplify:.2f} s", "<= 3 s", derive <= 3)  # fmt: skip

    general, plain = fresh_seconds("general cse"), fresh_seconds("general plain")
    row("6-DOF full T -> numeric function", f"{general:.2f} s",
        f"lambdify without cse {plain:.2f} s", "<= 10 s", general <= 10)  # fmt: skip

    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (N_CONFIGS, 5))
    fk = dh.teachmover_numeric()
    ours = best_of(lambda: fk(q), 7)
    direct = best_of(lambda: numpy_chain(q), 3)
    row(f"numeric T, {N_CONFIGS:,} configurations", f"{ours * 1e3:.1f} ms",
        f"numpy A1..A5 product {direct * 1e3:.0f} ms", "<= 50 ms", ours <= 0.05)  # fmt: skip

    robot, sample = rtb_teachmover(), q[:N_PEER]
    peer = best_of(lambda: robot.fkine(sample), 3) / N_PEER
    np.testing.assert_allclose(fk(sample), np.array(robot.fkine(sample).A), atol=1e-9)
    per = ours / N_CONFIGS
    row("  per configuration", f"{per * 1e9:.0f} ns",
        f"rtb fkine ({N_PEER:,}) {peer * 1e6:.1f} us", "", None)  # fmt: skip
    print(f"  tmlib.dh is {peer / per:,.0f}x faster per configuration than rtb's fkine")

    t, rows = dh.general_chain(6)
    general_fk = dh.numeric(t, rows)
    params = np.random.default_rng(1).uniform(-2, 2, (N_CONFIGS, 6, 4))
    print(f"  6-DOF full numeric T, {N_CONFIGS:,} parameter sets: "
          f"{best_of(lambda: general_fk(params), 3) * 1e3:.0f} ms")  # fmt: skip
    print(f"  import tmlib.dh (SymPy) in a fresh process: {fresh_seconds('import dh'):.2f} s")


if __name__ == "__main__":
    main()
