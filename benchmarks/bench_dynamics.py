"""Dynamics speed: tmlib.dynamics against roboticstoolbox's rne on the same model.

Goals: inverse dynamics of 100,000 configurations in one call at least 10x
faster per configuration than roboticstoolbox's ``rne`` on the same batch, equal
to 1e-9 N m; the SymPy derivation of the equations of motion in <= 10 s. The
derivation and the first compile run in fresh processes (SymPy caches).

Both inverse dynamics run on the whole batch, side by side: 5 rounds, in
each round each function's best of 3 calls by the wall clock and by this
thread's CPU time; the figures are the medians of the 5 rounds, with the load
average before and after (the machine may be busy: the CPU-time ratio is the
one other processes disturb least). The fresh-process timings give wall and
CPU seconds.

    python -m benchmarks.bench_dynamics
"""

import os
import subprocess
import sys
import time

import numpy as np

from tmlib import arm_data, dynamics

N_CONFIGS = 100_000

FRESH = {
    "derive M, V (absolute)": (
        "from tmlib import dynamics; t = time.perf_counter();"
        " dynamics._derive('absolute', (0, 1, 2, 3, 4), 5)"
    ),
    "equations_of_motion (Lagrange)": (
        "from tmlib import dynamics; t = time.perf_counter(); dynamics.equations_of_motion()"
    ),
    "first inverse_dynamics (compile)": (
        "from tmlib import dynamics; t = time.perf_counter();"
        " dynamics.inverse_dynamics([0] * 5, [0] * 5, [0] * 5)"
    ),
    "import dynamics": "t = time.perf_counter(); import tmlib.dynamics",
}


def fresh_seconds(name):
    """(wall, CPU) seconds of FRESH[name] in a new interpreter."""
    start = "t, c = time.perf_counter(), time.process_time()"
    code = FRESH[name].replace("t = time.perf_counter()", start)
    code = f"import time; {code}; print(time.perf_counter() - t, time.process_time() - c)"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    wall, cpu = map(float, run.stdout.split())
    return wall, cpu


def per_config(fn, repeat):
    """(wall, CPU) seconds per configuration: the best of ``repeat`` calls by the wall
    clock and by this thread's CPU time (which does not count other processes' turns)."""
    wall, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.thread_time()
        fn()
        cpu.append(time.thread_time() - start_cpu)
        wall.append(time.perf_counter() - start)
    return min(wall) / N_CONFIGS, min(cpu) / N_CONFIGS


def main():
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.5, 1.5, (N_CONFIGS, 5))
    qd = rng.uniform(-2, 2, (N_CONFIGS, 5))
    qdd = rng.uniform(-5, 5, (N_CONFIGS, 5))
    robot = dynamics.to_roboticstoolbox()
    ours = dynamics.inverse_dynamics(q, qd, qdd)  # compile outside the timing
    lambdified = dynamics._sympy_inverse_dynamics(q, qd, qdd)
    peer = robot.rne(q, qd, qdd)
    err = float(np.abs(ours - peer).max())
    err_sympy = float(np.abs(ours - lambdified).max())
    runs = {  # side by side, in turns, on the same batch
        "tmlib.dynamics.inverse_dynamics": lambda: dynamics.inverse_dynamics(q, qd, qdd),
        "  the lambdified SymPy form": lambda: dynamics._sympy_inverse_dynamics(q, qd, qdd),
        "roboticstoolbox rne": lambda: robot.rne(q, qd, qdd),
    }
    load = os.getloadavg()
    rounds = {name: [] for name in runs}
    for _ in range(5):
        for name, fn in runs.items():
            rounds[name].append(per_config(fn, 3))
    best = {name: np.median(np.array(r), axis=0) for name, r in rounds.items()}
    ratios = np.array(rounds["roboticstoolbox rne"]) / np.array(
        rounds["tmlib.dynamics.inverse_dynamics"]
    )
    print(f"inverse dynamics, {N_CONFIGS:,} configurations in one call (per configuration,")
    print("median of 5 side-by-side rounds, each the best of 3 calls):")
    print(f"  {'':34s} {'wall':>9s} {'CPU':>9s}")
    for name, (wall, cpu) in best.items():
        print(f"  {name:34s} {wall * 1e6:6.3f} us {cpu * 1e6:6.3f} us")
    (w_ours, c_ours), (w_peer, c_peer) = (
        best["tmlib.dynamics.inverse_dynamics"],
        best["roboticstoolbox rne"],
    )
    print(
        f"  speed-up over rne {w_peer / w_ours:5.1f}x wall, {c_peer / c_ours:5.1f}x CPU"
        f" (goal >= 10x); largest difference {err:.1e} N m (goal <= 1e-9)"
    )
    print(
        f"  the 5 rounds' CPU speed-ups {' '.join(f'{x:.1f}' for x in ratios[:, 1])};"
        f" load average {load[0]:.1f} before, {os.getloadavg()[0]:.1f} after"
    )
    print(f"  largest difference from the lambdified SymPy form {err_sympy:.1e} N m")
    prog = dynamics._fast(arm_data.DEFAULT)
    print(
        f"  per configuration: sin and cos of 4 angles by 36 SIMD operations (_sincos),"
        f" {prog.n_ops} ufunc calls over (N,) columns"
    )
    print("SymPy, each in a fresh interpreter (s):")
    print(f"  {'':34s} {'wall':>7s} {'CPU':>7s}")
    for name in FRESH:
        wall, cpu = fresh_seconds(name)
        print(f"  {name:34s} {wall:7.2f} {cpu:7.2f}")
    print("  goal: the derivation <= 10 s")


if __name__ == "__main__":
    main()
