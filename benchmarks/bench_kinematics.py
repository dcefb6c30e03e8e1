"""Inverse kinematics speed: cart_cmd against roboticstoolbox-python's ik_LM.

Goals (issue 2): <= 100 ns per pose for 100,000 poses in one cart_cmd call,
>= 1000x faster per pose than ik_LM on a sample of the same poses, and
``import tmlib`` in <= 0.5 s.

    python -m benchmarks.bench_kinematics
"""

import subprocess
import sys
import time

import numpy as np

from benchmarks._common import best_of, rtb_teachmover
from tmlib import arm, cart_cmd, kinematics

N_POSES = 100_000
N_PEER = 200  # ik_LM is iterative Python/C++: a sample is enough for its per-pose time


def drawing_poses(n, seed=0):
    """Pen-down poses over the calibration sheet, as a drawing job makes them."""
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.uniform(4, 12, n),
            rng.uniform(-4, 4, n),
            rng.uniform(0, 3, n),
            np.full(n, -90.0),
            rng.uniform(-30, 30, n),
            rng.uniform(0, 1, n),
        ]
    )


def peer_ik(poses):
    """ik_LM on the targets that tmlib's own FK gives for the same poses."""
    from spatialmath import SE3

    from tmlib.dh import geometric_to_dh

    robot = rtb_teachmover()
    rad = poses.copy()
    rad[:, 3:5] = np.radians(rad[:, 3:5])
    dh = geometric_to_dh(kinematics.inverse(rad, hand_length=arm.LL))
    targets = [SE3(robot.fkine(row).A) for row in dh]
    start = time.perf_counter()
    solved = sum(bool(robot.ik_LM(t, q0=np.zeros(5)).success) for t in targets)
    return (time.perf_counter() - start) / len(targets), solved


def import_time():
    code = "import time; t = time.perf_counter(); import tmlib; print(time.perf_counter() - t)"
    runs = [
        float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout)
        for _ in range(5)
    ]
    return min(runs)


def main():
    poses = drawing_poses(N_POSES)
    cart_cmd(poses)  # warm up
    ours = best_of(lambda: cart_cmd(poses), 15) / N_POSES
    peer, solved = peer_ik(poses[:N_PEER])
    imp = import_time()
    print(f"{'measure':48s} {'value':>14s} {'goal':>12s}")
    print(f"{'cart_cmd, 100,000 poses in one call':48s} {ours * 1e9:11.1f} ns {'<= 100 ns':>12s}")
    print(f"{f'ik_LM (roboticstoolbox), {N_PEER} of the same poses':48s} {peer * 1e9:11.0f} ns")
    print(f"{'  of which ik_LM converged':48s} {solved:>11d}/{N_PEER}")
    print(f"{'speed-up per pose':48s} {peer / ours:13.0f}x {'>= 1000x':>12s}")
    print(f"{'import tmlib (fresh process, best of 5)':48s} {imp:12.3f} s {'<= 0.5 s':>12s}")


if __name__ == "__main__":
    main()
