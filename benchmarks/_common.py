"""What every benchmark shares: a timer and the Teachmover as a roboticstoolbox peer."""

import time

import numpy as np

from tmlib import arm


def best_of(fn, repeat=5):
    """The fastest of ``repeat`` wall-clock runs of ``fn()``, in seconds: the
    least disturbed by whatever else the machine is doing."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def rtb_teachmover():
    """Table A-1 as a roboticstoolbox DHRobot, hand length LL fixed (the independent peer)."""
    from roboticstoolbox import DHRobot, RevoluteDH

    return DHRobot(
        [
            RevoluteDH(d=arm.H, alpha=np.pi / 2),
            RevoluteDH(a=arm.L),
            RevoluteDH(a=arm.L),
            RevoluteDH(alpha=np.pi / 2, offset=np.pi / 2),
            RevoluteDH(d=arm.LL),
        ],
        name="Teachmover",
    )
