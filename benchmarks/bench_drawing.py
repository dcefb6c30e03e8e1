"""Drawing plans: @STEP commands per picture, against uniform sampling; planning time.

For every picture of the menu (Figure 6-1) at the default placement (4 in,
centred at x 7.5 in), ``plan_drawing`` plans the pen-down moves at the
default tolerance, 0.01 in, and reports the worst deviation d it reached.
Uniform sampling then gets the same job: each stroke is sampled every h
inches, the coarsest h (of 60, from 1 in down to 0.005 in) whose worst
deviation is at most d, and its moves are counted. Three samplers, from the
simplest to the strongest:

* ``naive``: every point of the stroke, each line between them cut into
  equal parts no longer than h, registers from ``cart_cmd`` (what a simple
  drawing program sends);
* ``snapped``: the same points, registers from ``nearest_registers``;
* ``corners``: only the stroke's corners (turns over 20 deg) kept, the runs
  between them sampled every h along their length, ``nearest_registers``
  (it may skip the points of a smooth curve, as the planner does).

Goal (issue): at least 3x fewer commands than uniform sampling at the same
worst-case deviation. A second table sums the six pictures at other
tolerances.

The ``floor`` column is a lower bound on the pen-down moves of *any* plan,
for the pictures made of straight lines (square, house, palm tree). A
joint-interpolated move bows away from its own chord; inside a tube of radius
tol round a straight line that bow can be at most 2 tol. So, even with
real-valued registers and waypoints anywhere in the tube, a line needs at
least as many moves as the fewest pieces it can be cut into with each
piece's bow (ends on the line, ``kinematics.inverse``, no rounding) at most
2 tol: ``bow_floor`` finds that number. A bend of over 20 deg between two
lines is a waypoint of every plan (the pen's path in a joint move bends by
at most 0.24 rad per inch on the sheet, far too little to turn it within
0.01 in; measured each run); a gentler bend might be passed by one move, so
the floor is the lines' sum less one per gentle bend. ``uniform / floor`` is
the most any planner could gain over the best of the three samplers.

Every deviation is measured the same way (``waypoint_deviations``: both ways
between the pen's joint-interpolated curve and the stroke). Planning time is
the best of 5 runs for the palm tree.

    python -m benchmarks.bench_drawing
"""

import time

import numpy as np

from tmlib import cart_cmd, kinematics
from tmlib.drawing import (
    DEFAULT_TOLERANCE,
    MENU,
    SHAPES,
    bow_floor,
    nearest_registers,
    pen_poses,
    place,
    plan_drawing,
    resample,
    waypoint_deviations,
)

SPACINGS = np.geomspace(1.0, 0.005, 60)
TOLERANCES = (0.0075, 0.01, 0.02, 0.05)
CORNER_DEG = 20.0
GENTLE_BEND_DEG = 20.0


def _flat(points):
    return np.column_stack([points, np.zeros(len(points))])


def turns(stroke):
    """How far the stroke turns at each of its inner points, degrees."""
    d = np.diff(stroke, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    return np.degrees(np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi))


def uniform_points(stroke, h):
    """naive / snapped sampling: the stroke's own points, lines cut into parts <= h."""
    pts, _ = resample(stroke, h)
    return _flat(pts), np.arange(len(pts))


def corner_points(stroke, h, fine=0.01):
    """corners sampling: a fine polyline, with waypoints every ~h between corners."""
    dense, index = resample(stroke, fine)
    corners = [0, *(index[1:-1][turns(stroke) > CORNER_DEG]), len(dense) - 1]
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    way = {0}
    for a, b in zip(corners[:-1], corners[1:], strict=True):
        n = max(1, int(np.ceil((arc[b] - arc[a]) / h - 1e-9)))
        for target in np.linspace(arc[a], arc[b], n + 1)[1:]:
            way.add(a + int(np.abs(arc[a : b + 1] - target).argmin()))
    return _flat(dense), np.array(sorted(way))


def uniform(strokes, h, sampler, snap):
    """(commands, worst deviation) of a uniform sampling of the pen-down strokes."""
    commands, worst = 0, 0.0
    for stroke in strokes:
        if len(stroke) < 2:
            continue
        points, way = sampler(stroke, h)
        poses = pen_poses(points)
        regs = nearest_registers(poses) if snap else cart_cmd(poses)
        commands += len(way) - 1
        worst = max(worst, float(waypoint_deviations(points, regs, way).max()))
    return commands, worst


def coarsest(strokes, target, sampler, snap):
    """(h, commands, worst) for the coarsest spacing whose worst deviation <= target."""
    for h in SPACINGS:
        commands, worst = uniform(strokes, h, sampler, snap)
        if worst <= target:
            return h, commands, worst
    return None


def sharpest_joint_bend(n=20_000, seed=0):
    """The most a pen-down joint move bends (rad per inch), over random moves on the sheet."""
    rng = np.random.default_rng(seed)
    a = np.column_stack([rng.uniform(4.5, 10.5, n), rng.uniform(-3, 3, n)])
    heading = rng.uniform(0, 2 * np.pi, n)
    b = a + rng.uniform(0.1, 2, n)[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    keep = (np.hypot(*b.T) > 4.5) & (np.hypot(*b.T) < 11)  # the sheet, roughly
    q = []
    for ends in (a[keep], b[keep]):
        poses = pen_poses(ends)
        poses[:, 3:5] = np.radians(poses[:, 3:5])
        q.append(kinematics.inverse(poses))
    s = np.linspace(0.0, 1.0, 201)[None, :, None]
    c = kinematics.forward(q[0][:, None] + s * (q[1] - q[0])[:, None])[..., :3]
    v, acc = np.gradient(c, axis=1), np.gradient(np.gradient(c, axis=1), axis=1)
    bend = np.linalg.norm(np.cross(v, acc), axis=-1) / np.linalg.norm(v, axis=-1) ** 3
    return float(bend[:, 2:-2].max())


def polyline_floor(strokes, tol):
    """The floor of a picture of straight lines (see above), or None for curves."""
    lines = [(a, b) for s in strokes for a, b in zip(s[:-1], s[1:], strict=True)]
    gentle = 0
    for stroke in strokes:
        gentle += int((turns(stroke) <= GENTLE_BEND_DEG).sum())
    if 2 * gentle >= len(lines):
        return None  # a curve drawn as many short lines: the bound would say nothing
    return sum(bow_floor(a, b, tol) for a, b in lines) - gentle


def main():
    print("pen-down @STEP commands at tolerance 0.01 in, 4 in pictures at (7.5, 0) in")
    head = (
        f"{'picture':<10} {'plan':>5} {'worst in':>9} {'plan s':>7} | "
        f"{'naive':>12} {'snapped':>12} {'corners':>12} | {'floor':>5} {'uniform/floor':>13}"
    )
    print(head)
    print("-" * len(head))
    ratios = {"naive": [], "snapped": [], "corners": []}
    for name in MENU:
        strokes = place(SHAPES[name])
        start = time.perf_counter()
        plan = plan_drawing(strokes)
        seconds = time.perf_counter() - start
        planned, target = plan.counts()["draw"], plan.deviation
        cells, uniform_counts = [], []
        for key, sampler, snap in (
            ("naive", uniform_points, False),
            ("snapped", uniform_points, True),
            ("corners", corner_points, True),
        ):
            found = coarsest(strokes, target, sampler, snap)
            if found is None:
                cells.append(f"{'none':>12}")
                continue
            h, commands, _ = found
            uniform_counts.append(commands)
            ratios[key].append(commands / planned)
            cells.append(f"{commands:>5} {commands / planned:4.1f}x")
        floor = polyline_floor(strokes, plan.tolerance)
        if floor is None:
            cells.append(f"| {'-':>5} {'-':>13}")
        else:  # against the best of the three samplers
            cells.append(f"| {floor:>5} {min(uniform_counts) / floor:12.1f}x")
        print(f"{name:<10} {planned:>5} {target:>9.5f} {seconds:>7.3f} | " + " ".join(cells))
    print("-" * len(head))
    means = "  ".join(f"{k} {np.mean(v):.1f}x" for k, v in ratios.items() if v)
    print(f"mean ratio, uniform / plan: {means}  (goal >= 3x)")
    # what the floor assumes: a bend over 20 deg needs a waypoint
    half = np.radians(GENTLE_BEND_DEG) / 2
    needed = 2 * half / (4 * DEFAULT_TOLERANCE / np.tan(half))
    print(
        f"floor: a joint move's pen path bends at most {sharpest_joint_bend():.2f} rad/in on "
        f"the sheet; passing a {GENTLE_BEND_DEG:g} deg bend within {DEFAULT_TOLERANCE} in "
        f"takes about {needed:.1f} rad/in"
    )

    print("\nall six pictures, pen-down commands by tolerance (uniform at the plan's worst)")
    print(f"{'tolerance':>9} {'plan':>5} {'naive':>12} {'corners':>12}")
    for tol in TOLERANCES:
        planned = naive = corners = 0
        for name in MENU:
            strokes = place(SHAPES[name])
            plan = plan_drawing(strokes, tolerance=tol)
            planned += plan.counts()["draw"]
            found = [
                coarsest(strokes, plan.deviation, sampler, snap)
                for sampler, snap in ((uniform_points, False), (corner_points, True))
            ]
            if None in found:
                naive = corners = None
                break
            naive, corners = naive + found[0][1], corners + found[1][1]
        if naive is None:
            print(f"{tol:>9g} {planned:>5}   (no uniform spacing reaches the plan's worst)")
            continue
        print(
            f"{tol:>9g} {planned:>5} {naive:>5} {naive / planned:4.1f}x "
            f"{corners:>5} {corners / planned:4.1f}x"
        )

    palm = place(SHAPES["palm tree"])
    times = []
    for _ in range(5):
        start = time.perf_counter()
        plan = plan_drawing(palm)
        times.append(time.perf_counter() - start)
    print(
        f"\nplanning the palm tree ({len(palm)} strokes, {len(plan)} moves): "
        f"best {min(times) * 1e3:.0f} ms, median {np.median(times) * 1e3:.0f} ms of 5"
    )


if __name__ == "__main__":
    main()
