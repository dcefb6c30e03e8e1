"""Drawing (Chapter 6): shapes, points files, units, placement, reachability, planning.

The planning tests do not trust the planner's own measure of its deviation:
they sample every move's joint-interpolated path afresh and measure it against
the strokes with their own distance function.
"""

import math
import re
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmlib import Unreachable, arm, cart_cmd, cart_disp, joints, kinematics
from tmlib.drawing import (
    A4,
    DEFAULT_CENTER,
    DEFAULT_SIZE,
    LETTER,
    MENU,
    PALM_TREE_POINTS,
    SHAPES,
    as_strokes,
    bounding_box,
    bow_floor,
    check_reachable,
    connect_the_dots,
    fit_unit_box,
    interpolate,
    nearest_registers,
    parse_points,
    pen_poses,
    place,
    plan_drawing,
    planning,
    plot_plan,
    plot_strokes,
    read_points,
    resample,
    to_inches,
    waypoint_deviations,
)

TOL = 0.01
#: A plan measures each move's deviation at planning._CHECK_SAMPLES points of its joint
#: path; between them the pen's curve strays a little further, about 1e-6 in on the
#: longest moves of a sheet. A path measured more densely than the plan may exceed the
#: tolerance by this much, and no more.
BETWEEN_SAMPLES = 1e-5
#: The same samples measured by this file's distance and by the planner's differ by rounding.
ROUNDING = 1e-9


# --- independent geometry for the checks ------------------------------------------------


def distance_to_polyline(points, polyline):
    """Distance from each point (n, d) to a polyline (m, d), brute force."""
    points = np.asarray(points, dtype=float)
    poly = np.asarray(polyline, dtype=float)
    if len(poly) == 1:
        return np.linalg.norm(points - poly[0], axis=1)
    best = np.full(len(points), np.inf)
    for a, b in zip(poly[:-1], poly[1:], strict=True):
        ab = b - a
        t = np.zeros(len(points))
        if ab @ ab > 0:
            t = np.clip((points - a) @ ab / (ab @ ab), 0, 1)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return best


def pen_path(start, end, n=200):
    """The pen tip along one joint-interpolated move, computed here, not by the planner."""
    s = np.linspace(0, 1, n)[:, None]
    regs = np.asarray(start, float) + s * (np.asarray(end, float) - np.asarray(start, float))
    return cart_disp(regs)[:, :3]


def joint_range_problems(regs):
    """The names of the ranges a set of register vectors (n, 6) leaves, by the arm's table."""
    t1, t2, t3, p, r, g = joints.steps_to_angles(regs).T
    values = {
        "base": t1,
        "shoulder": t2,
        "elbow": t3,
        "elbow bend": t3 - t2,
        "pitch": p - t3,
        "roll": r,
        "grip": g,
    }
    eps = 1e-9
    return [
        name
        for name, v in values.items()
        if ((v < arm.JOINT_LIMITS[name][0] - eps) | (v > arm.JOINT_LIMITS[name][1] + eps)).any()
    ]


@pytest.fixture(scope="module")
def plans():
    return {name: plan_drawing(place(SHAPES[name])) for name in MENU}


def moves_with_starts(plan):
    starts = [np.array(plan.start)] + [np.array(m.registers) for m in plan.moves[:-1]]
    return list(zip(starts, plan.moves, strict=True))


# --- shapes --------------------------------------------------------------------------


def test_the_menu_of_figure_6_1_has_every_picture():
    assert MENU == ("circle", "square", "fish", "heart", "house", "palm tree")
    assert set(SHAPES) == set(MENU)


@pytest.mark.parametrize("name", MENU)
def test_every_shape_fills_a_unit_box_and_cannot_be_changed_by_accident(name):
    u0, v0, u1, v1 = bounding_box(SHAPES[name])
    assert (u0, v0) == (0, 0)
    assert max(u1, v1) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        SHAPES[name][0][0, 0] = 5.0


@pytest.mark.parametrize("name", ["circle", "square", "heart"])
def test_outlines_are_closed(name):
    (stroke,) = SHAPES[name]
    assert np.allclose(stroke[0], stroke[-1])


def test_the_fish_has_a_closed_body_with_a_tail_and_a_round_eye_inside_it():
    body, eye = SHAPES["fish"]
    assert np.allclose(body[0], body[-1]) and np.allclose(eye[0], eye[-1])
    # the tail: the body reaches the right edge of the box, with a vertical tail end
    right = body[np.isclose(body[:, 0], 1.0)]
    assert len(right) == 2 and abs(right[0, 1] - right[1, 1]) > 0.3
    # the eye is a small circle inside the body's outline, near the nose
    centre = eye[:-1].mean(axis=0)  # the last point repeats the first
    radii = np.linalg.norm(eye - centre, axis=1)
    assert radii.std() < 1e-3 and radii.mean() < 0.05
    assert centre[0] < 0.4 and body[:, 1].min() < centre[1] < body[:, 1].max()


def test_the_heart_is_symmetric_with_a_point_at_the_bottom():
    (h,) = SHAPES["heart"]
    mirrored = np.column_stack([1 - h[:, 0], h[:, 1]])
    # every point's mirror image lies on the heart's outline
    assert distance_to_polyline(mirrored, h).max() < 1e-3
    bottom = h[h[:, 1].argmin()]
    assert bottom[0] == pytest.approx(0.5, abs=1e-3) and bottom[1] == 0


def test_the_house_has_walls_a_roof_on_them_and_a_door_on_the_ground():
    walls, roof, door = SHAPES["house"]
    assert np.allclose(walls[0], walls[-1])
    assert roof[:, 1].max() == pytest.approx(1.0) and roof[:, 1].min() == walls[:, 1].max()
    assert door[:, 1].min() == 0 and door[:, 0].min() > 0 and door[:, 0].max() < 1


def test_the_palm_tree_is_its_points_file():
    assert all(
        np.array_equal(a, b)
        for a, b in zip(
            SHAPES["palm tree"], fit_unit_box(parse_points(PALM_TREE_POINTS)), strict=True
        )
    )
    dots = [s for s in SHAPES["palm tree"] if len(s) == 1]
    assert len(dots) == 2  # the coconuts


# --- points files and connect-the-dots ---------------------------------------------------


def test_points_file_separators_pen_ups_comments_and_header():
    text = "x, y\n# a comment does not lift the pen\n0, 0\n# nor this\n1 0\n1\t1\n"
    text += "\nUP\n5,5\nup\n6, 6\n"
    strokes = parse_points(text)
    assert [s.tolist() for s in strokes] == [[[0, 0], [1, 0], [1, 1]], [[5, 5]], [[6, 6]]]


@pytest.mark.parametrize(
    "text, message",
    [
        ("0, 0\n1, 2, 3\n", "line 2: expected 'x, y' (two numbers), got '1, 2, 3'"),
        ("0, 0\nx, y\n", "line 2: expected 'x, y'"),  # a header only on the first line
        ("0, 0\n1, nan\n", "line 2: the point (1.0, nan) is not finite"),
        ("# nothing\n\nup\n", "the points file has no points"),
    ],
)
def test_a_bad_points_file_says_which_line(text, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_points(text)


coords = st.floats(-100, 100, allow_nan=False).map(lambda v: round(v, 3))
drawings = st.lists(
    st.lists(st.tuples(coords, coords), min_size=1, max_size=6), min_size=1, max_size=5
)


@settings(max_examples=60, deadline=None)
@given(drawings)
def test_a_drawing_survives_a_points_file_round_trip(strokes):
    text = "\nup\n".join("\n".join(f"{x}, {y}" for x, y in s) for s in strokes)
    back = parse_points(text)
    assert [b.tolist() for b in back] == [[list(p) for p in s] for s in strokes]


def test_read_points_reads_a_file(tmp_path):
    path = tmp_path / "tree.txt"
    path.write_text(PALM_TREE_POINTS)
    assert len(read_points(path)) == len(SHAPES["palm tree"])


def test_connect_the_dots_lifts_at_none_and_closes_on_request():
    strokes = connect_the_dots([(0, 0), (1, 0), (1, 1), None, None, (3, 3), None])
    assert [len(s) for s in strokes] == [3, 1]
    closed = connect_the_dots([(0, 0), (1, 0), (1, 1), None, (3, 3)], close=True)
    assert [len(s) for s in closed] == [4, 1]  # a single dot is not "closed" onto itself
    with pytest.raises(ValueError, match="at least one point"):
        connect_the_dots([None])


@pytest.mark.parametrize(
    "bad, message",
    [
        ([], "at least one stroke"),
        ([(0, 0), (1, 1)], "stroke 0 has shape"),
        ([[(0, 0)], [(0, 0, 0)]], r"stroke 1 has shape \(1, 3\)"),
        ([[(0, 0), (1, math.inf)]], "stroke 0, point 1 is not finite"),
        ([[("a", 0)]], "stroke 0 is not a list of"),
        (5, "a drawing is a list of strokes, not int"),
    ],
)
def test_as_strokes_says_what_is_wrong(bad, message):
    with pytest.raises(ValueError, match=message):
        as_strokes(bad)


def test_resample_keeps_every_point_and_bounds_the_spacing():
    stroke = np.array([(0, 0), (1, 0), (1, 0), (1, 0.33), (-2, 4)])
    pts, index = resample(stroke, 0.1)
    assert np.array_equal(pts[index], stroke)
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert gaps.max() <= 0.1 + 1e-12


# --- units and placement ------------------------------------------------------------------


def test_units_of_figure_6_12():
    assert to_inches(25.4, "mm") == 1.0 and to_inches(3, "inches") == 3.0
    assert to_inches(254, "Millimetres") == 10.0
    with pytest.raises(ValueError, match="units must be 'in' or 'mm', not 'cm'"):
        to_inches(1, "cm")


def test_place_scales_centres_and_orients_the_page_as_seen_from_behind_the_arm():
    arrow = [[(0, 0), (0, 2)], [(0, 0), (1, 0)]]  # page up, then page right
    up, right = place(arrow, center=(7, 1), size=4)
    assert up[1] - up[0] == pytest.approx([4, 0])  # page up -> +x, away from the base
    assert right[1] - right[0] == pytest.approx([0, -2])  # page right -> -y
    x0, y0, x1, y1 = bounding_box([up, right])
    assert ((x0 + x1) / 2, (y0 + y1) / 2) == pytest.approx((7, 1))
    # a quarter turn counterclockwise, seen from above, points the page's right at +x
    _, right = place(arrow, center=(7, 1), size=4, rotation=90)
    assert right[1] - right[0] == pytest.approx([2, 0])


def test_place_defaults_and_millimetres_agree_with_inches():
    shape = SHAPES["heart"]
    default = place(shape)
    x0, y0, x1, y1 = bounding_box(default)
    assert max(x1 - x0, y1 - y0) == pytest.approx(DEFAULT_SIZE)
    assert ((x0 + x1) / 2, (y0 + y1) / 2) == pytest.approx(DEFAULT_CENTER)
    in_mm = place(shape, center=(190.5, 25.4), size=76.2, units="mm")
    in_in = place(shape, center=(7.5, 1.0), size=3.0)
    assert all(np.allclose(a, b) for a, b in zip(in_mm, in_in, strict=True))


def test_scale_one_keeps_a_drawing_made_in_millimetres():
    ticks = [[(0, 0), (50.8, 0)], [(0, 25.4)]]
    line, dot = place(ticks, scale=1, units="mm")
    assert np.linalg.norm(line[1] - line[0]) == pytest.approx(2.0)
    assert np.linalg.norm(dot[0] - line[0]) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="give size or scale, not both"):
        place(ticks, size=2, scale=1)
    with pytest.raises(ValueError, match="single point"):
        place([[(1, 1)]], size=2)


@settings(max_examples=50, deadline=None)
@given(st.floats(-180, 180), st.floats(0.5, 4.0))
def test_placing_keeps_the_shape_only_scaling_it(rotation, size):
    page = SHAPES["fish"]  # its unit box is 1 wide
    placed = place(page, size=size, rotation=rotation)
    a, b = np.vstack(page), np.vstack(placed)
    before = np.linalg.norm(a[:, None] - a[None], axis=2)
    after = np.linalg.norm(b[:, None] - b[None], axis=2)
    assert np.allclose(after, size * before)


def test_a_drawing_off_the_sheet_names_its_first_point():
    with pytest.raises(ValueError, match=r"stroke 0, point 1 lands at \(11, 0\) in, off the"):
        place([[(0, 0), (0, 1)]], center=(9.5, 0), size=3)
    assert place([[(0, 0), (0, 1)]], center=(9.5, 0), size=3, sheet=None)[0][1, 0] == 11


@pytest.mark.parametrize(
    ("name", "center", "rotation", "sheet", "units"),
    [
        ("house", (7.5, 0), 0, LETTER, "in"),
        ("fish", (9, 3), 30, LETTER, "in"),
        ("palm tree", (200, -50), 0, A4, "mm"),
    ],
)
def test_the_size_an_off_sheet_error_offers_fits_and_a_little_more_does_not(
    name, center, rotation, sheet, units
):
    with pytest.raises(ValueError, match="the largest size that fits is") as refused:
        place(SHAPES[name], center=center, size=400, rotation=rotation, sheet=sheet, units=units)
    offered = float(str(refused.value).split("fits is ")[1].split()[0])
    place(SHAPES[name], center=center, size=offered, rotation=rotation, sheet=sheet, units=units)
    with pytest.raises(ValueError, match="off the"):
        place(
            SHAPES[name],
            center=center,
            size=offered * 1.01,
            rotation=rotation,
            sheet=sheet,
            units=units,
        )


def test_an_off_sheet_error_rounds_the_sheets_bounds_and_says_when_the_centre_is_off():
    with pytest.raises(ValueError, match=r"\(x 2 to 10.3, y -5.85 to 5.85 in\)"):
        place(SHAPES["house"], size=9, sheet=A4)
    with pytest.raises(ValueError, match="that centre is itself off the sheet"):
        place(SHAPES["house"], center=(7.5, 8), size=1)


@pytest.mark.parametrize("name", MENU)
def test_every_picture_at_the_default_placement_is_on_the_sheet(name):
    for s in place(SHAPES[name]):
        assert LETTER.contains(s, margin=1.0).all()


@pytest.mark.parametrize("sheet", [LETTER, A4], ids=["letter", "A4"])
def test_the_whole_sheet_is_reachable_pen_down_and_lifted(sheet):
    x0, x1 = sheet.x_near, sheet.x_near + sheet.depth
    half = sheet.width / 2
    xs, ys = np.meshgrid(np.linspace(x0, x1, 35), np.linspace(-half, half, 45))
    dots = [[p] for p in np.column_stack([xs.ravel(), ys.ravel()])]
    steps = check_reachable(dots, clearance=0.5)
    assert len(steps) == len(dots)
    # ... and Cal Pt, where the registers are reset, is on it
    assert sheet.contains([arm.CAL_PT[:2]]).all()


# --- reachability --------------------------------------------------------------------------


def test_the_first_unreachable_pen_down_point_is_named_with_cart_cmds_reason():
    strokes = [[(6, 0), (7, 0)], [(8, 0), (13.5, 0), (14, 0)]]
    with pytest.raises(Unreachable) as err:
        check_reachable(strokes)
    text = str(err.value)
    assert text.startswith("stroke 1, point 1 at (13.5, 0) in cannot be drawn: ")
    try:
        cart_cmd([13.5, 0, 0, -90, 0, 0])
    except Unreachable as direct:
        assert str(direct) in text


def test_a_line_through_the_body_is_caught_between_its_points():
    chord = [[(1.0, 3.0), (1.0, -3.0)]]  # both ends reachable, the middle inside the base
    check_reachable(chord)
    with pytest.raises(Unreachable, match="stroke 0, on the line from point 0 to 1, at"):
        check_reachable(chord, spacing=0.1)


def test_travel_between_strokes_across_the_body_is_refused_naming_its_first_point_inside():
    """Both dots are reachable, but the pen's travel between them, 0.5 in up, would pass
    the base 1 in from its axis: refused at the first point of the travel (0.05 in apart)
    where cart_cmd refuses the hand, in cart_cmd's words."""
    with pytest.raises(Unreachable) as caught:
        plan_drawing([[(1.0, -3.0)], [(1.0, 3.0)]])
    where = re.fullmatch(
        r"travel to stroke 1 at \((.*)\) in: pose \[(.*), -90, 0, 0\] runs the hand into the "
        r"body: it would be .* in from the base axis, and below the shoulder .*",
        str(caught.value),
    )
    assert where, caught.value
    point = [float(c) for c in where.group(1).split(", ")]
    assert [float(c) for c in where.group(2).split(", ")] == point
    # the first point of the travel, from above the first dot, that the hand cannot reach
    travel = [(1.0, y, 0.5) for y in np.arange(-3.0, 3.0001, 0.05)]
    refused = []
    for p in travel:
        try:
            cart_cmd([*p, -90, 0, 0])
        except Unreachable:
            refused.append(p)
    assert point == pytest.approx(refused[0], abs=1e-9)


def test_the_lifted_pen_is_checked_too():
    far = [[(13, 0)]]  # reachable on the paper, not with the pen lifted 8 in
    check_reachable(far, clearance=0.5)
    with pytest.raises(Unreachable, match="stroke 0, 8 in above its first point, at .* elbow"):
        check_reachable(far, clearance=8)


def test_the_planner_checks_the_lifted_pen_and_the_lines_between_points_first():
    """Before planning anything, plan_drawing asks check_reachable about the pen lifted
    by the plan's own clearance and along each line at the plan's spacing, so the error
    names the stroke's point or line rather than some waypoint of the planning."""
    with pytest.raises(
        Unreachable, match=r"^stroke 0, 8 in above its first point, at \(13, 0, 8\) in"
    ):
        plan_drawing([[(13, 0)]], clearance=8)
    with pytest.raises(
        Unreachable, match=r"^stroke 0, on the line from point 0 to 1, at \(1, -1\.25\) in cannot"
    ):
        plan_drawing([[(1.0, -3.0), (1.0, 3.0)]])


def test_the_pen_is_not_rolled_unless_asked():
    plan = plan_drawing([[(6.0, -1.0), (7.0, 1.0)]])
    roll = cart_disp(plan.registers[plan.pen_down])[:, 4]
    assert np.abs(roll).max() < 0.25  # rounding to half-steps leaves about 0.1 deg


def test_roll_frames_of_figure_6_13_give_different_wrist_registers():
    stroke = [[(7, 3), (7, 2)]]
    (arm_frame,) = check_reachable(stroke, roll=0, roll_frame="arm")
    (cartesian,) = check_reachable(stroke, roll=0, roll_frame="cartesian")
    assert np.array_equal(arm_frame[:, :3], cartesian[:, :3])
    assert not np.array_equal(arm_frame[:, 3:5], cartesian[:, 3:5])


# --- registers ---------------------------------------------------------------------------

reachable = st.tuples(st.floats(4, 12), st.floats(-50, 50), st.floats(0, 1.5), st.floats(0, 1))


@settings(max_examples=100, deadline=None)
@given(reachable)
def test_nearest_registers_are_never_worse_than_rounding_and_hold_the_grip(p):
    r, angle, z, grip = p
    pose = [r * math.cos(math.radians(angle)), r * math.sin(math.radians(angle)), z, -90, 0, grip]
    rounded, best = cart_cmd(pose), nearest_registers(pose)
    # the grip motor holds the opening exactly: compare with rounding that does too
    rounded[5] = rounded[2] + round(grip * arm.GRIP_STEPS_PER_INCH)
    miss = [np.linalg.norm(cart_disp(s)[:3] - pose[:3]) for s in (rounded, best)]
    assert miss[1] <= miss[0] + 1e-12
    assert miss[1] < arm.RESOLUTION
    assert np.abs(best[:5] - rounded[:5]).max() <= 1
    assert best[5] - best[2] == round(grip * arm.GRIP_STEPS_PER_INCH)
    assert joint_range_problems(best[None]) == []


def test_nearest_registers_of_many_poses_in_one_call():
    poses = pen_poses(np.column_stack([np.linspace(5, 10, 40), np.linspace(-2, 2, 40)]))
    many = nearest_registers(poses)
    assert many.shape == (40, 6) and many.dtype == np.int64
    assert np.array_equal(many[7], nearest_registers(poses[7]))


def _last_bit_noise(f):
    """``f`` with its results moved by up to 2 ulps, the same for the same input (a
    different libm, or SIMD width, rounds differently)."""

    def noisy(x, *args, **kwargs):
        y = np.asarray(f(x, *args, **kwargs), dtype=float)
        bits = np.ascontiguousarray(x, dtype=float).view(np.uint64)
        k = ((bits * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(61)).astype(np.int64) % 5 - 2
        return y * (1.0 + k.reshape(y.shape) * 2.0**-53)

    return noisy


def test_nearest_registers_do_not_depend_on_the_last_bit(monkeypatch):
    # Register vectors that split a wrist move differently between its two motors put the
    # pen at the same point (they only roll the hand): a rule picks between them, so a
    # machine that rounds sin and cos differently picks the same registers.
    points = np.vstack(
        [
            np.column_stack([np.full(21, 6.0), np.linspace(-2, 2, 21)]),
            np.column_stack([np.linspace(4, 9, 21), np.linspace(-3, 4, 21)]),
        ]
    )
    poses = pen_poses(points)
    here = nearest_registers(poses)
    for name in ("sin", "cos"):
        monkeypatch.setattr(np, name, _last_bit_noise(getattr(np, name)))
    assert np.array_equal(nearest_registers(poses), here)
    # and of the vectors at one point, the one whose wrist motors both move from cart_cmd's
    # rounding the same way (or one of them not at all)
    o4, o5 = (here - cart_cmd(poses))[:, 3:5].T
    assert np.array_equal(np.abs(o4) + np.abs(o5), np.abs(o4 + o5))


def test_a_plan_does_not_depend_on_the_last_bit(monkeypatch):
    # notebook 6 prints the house's @STEP arguments: the same on every machine
    house = place(SHAPES["house"], center=(7.5, 0), size=4)
    here = plan_drawing(house).registers
    for name in ("sin", "cos", "arctan2", "arccos"):
        monkeypatch.setattr(np, name, _last_bit_noise(getattr(np, name)))
    assert np.array_equal(plan_drawing(house).registers, here)


def test_interpolate_runs_from_each_row_to_the_next():
    regs = np.array([[0, 0, 0, 0, 0, 0], [10, -20, 30, 4, 4, 30], [10, 0, 0, 0, 0, 0]])
    path = interpolate(regs, samples=5)
    assert path.shape == (2, 5, 6)
    assert np.array_equal(path[:, 0], regs[:-1]) and np.array_equal(path[:, -1], regs[1:])
    with pytest.raises(ValueError, match="registers must be an"):
        interpolate(regs[:1])


def test_deviation_is_two_way_a_shortcut_across_a_spike_is_caught():
    # There and back along a spike: a move that stays put is near the path
    # everywhere (one way) but misses its tip by an inch (the other way).
    pts = np.array([[7.0, 0, 0], [8, 0, 0], [7, 0, 0]])
    regs = nearest_registers(pen_poses(pts))
    assert waypoint_deviations(pts, regs, [0, 2])[0] == pytest.approx(1.0, abs=0.01)
    assert waypoint_deviations(pts, regs, [0, 1, 2]).max() < 0.05


def test_a_long_single_move_bows_away_from_the_line_and_splitting_it_helps():
    pts = np.column_stack([np.full(41, 6.0), np.linspace(-2, 2, 41), np.zeros(41)])
    regs = nearest_registers(pen_poses(pts))
    one = waypoint_deviations(pts, regs, [0, 40])[0]
    four = waypoint_deviations(pts, regs, [0, 10, 20, 30, 40]).max()
    # the pen's curve at mid-move, measured here independently
    mid = pen_path(regs[0], regs[40])[100]
    assert one >= distance_to_polyline(mid[None], pts)[0] > 0.1
    assert four < one / 4
    # measured at the move's two ends only, the bow is not seen: the samples are the curve's
    assert waypoint_deviations(pts, regs, [0, 40], samples=2)[0] < 0.01


# --- plans ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", MENU)
def test_every_shape_plans_within_tolerance_measured_independently(plans, name):
    plan = plans[name]
    assert plan.deviation <= TOL
    for k, stroke in enumerate(plan.strokes):
        flat = np.column_stack([stroke, np.zeros(len(stroke))])
        traced = []
        for start, move in moves_with_starts(plan):
            if move.stroke != k or move.kind == "travel":
                continue
            path = pen_path(start, move.registers)
            if move.kind == "draw":
                traced.append(path)
                line = flat
            else:  # straight down onto, or up off, an end of the stroke
                end = flat[0] if move.kind == "lower" else flat[-1]
                line = np.array([end, end + (0, 0, plan.clearance)])
            assert distance_to_polyline(path, line).max() <= TOL + BETWEEN_SAMPLES, (k, move)
        if len(stroke) > 1:
            # and the other way: every bit of the stroke is near where the pen went
            dense, _ = resample(stroke, 0.005)
            dense = np.column_stack([dense, np.zeros(len(dense))])
            assert distance_to_polyline(dense, np.vstack(traced)).max() <= TOL + BETWEEN_SAMPLES


@pytest.mark.parametrize("name", MENU)
def test_the_joint_path_stays_inside_every_range_and_off_table_and_body(plans, name):
    plan = plans[name]
    for start, move in moves_with_starts(plan):
        s = np.linspace(0, 1, 60)[:, None]
        regs = start + s * (np.array(move.registers) - start)
        assert joint_range_problems(regs) == [], move
        points = kinematics.joint_positions(joints.steps_to_angles(regs))[:, 3:]  # wrist, hand
        assert points[..., 2].min() >= -TOL
        below_shoulder = points[..., 2] < arm.H
        radius = np.hypot(points[..., 0], points[..., 1])
        assert (radius[below_shoulder] >= arm.BODY_RADIUS).all()


@pytest.mark.parametrize("name", MENU)
def test_travel_between_strokes_keeps_the_pen_off_the_paper(plans, name):
    plan = plans[name]
    inner = [(s, m) for s, m in moves_with_starts(plan)[1:-1] if m.kind == "travel"]
    assert {m.stroke for _, m in inner} == set(range(1, len(plan.strokes)))
    for start, move in inner:
        assert pen_path(start, move.registers)[:, 2].min() >= plan.clearance / 2


@pytest.mark.parametrize("name", MENU)
def test_a_plan_is_registers_a_job_can_send(plans, name):
    plan = plans[name]
    regs = plan.registers
    assert regs.dtype == np.int64 and regs.shape == (len(plan), 6)
    assert np.array_equal(np.cumsum(plan.relative_steps(), axis=0) + plan.start, regs)
    # it starts and parks at Cal Pt--, and the pen is held the same all the way
    assert np.array_equal(plan.start, kinematics.named_pose_steps("Cal Pt--"))
    assert np.array_equal(regs[-1], kinematics.named_pose_steps("Cal Pt--"))
    assert set(regs[:, 5] - regs[:, 2]) == {0}
    assert np.array_equal(plan.pen_down, [k == "draw" for k in plan.kinds])


@pytest.mark.parametrize("name", MENU)
def test_each_stroke_is_lowered_drawn_and_lifted_in_order(plans, name):
    plan = plans[name]
    for k, stroke in enumerate(plan.strokes):
        kinds = [m.kind for m in plan.moves if m.stroke == k]
        order = ["travel", "lower", "draw", "lift"]
        assert kinds == sorted(kinds, key=order.index)
        assert kinds[0] == "travel" and "lower" in kinds and kinds[-1] == "lift"
        assert ("draw" in kinds) == (len(stroke) > 1)
        # the pen goes down on the stroke's first point and comes up from its last
        down = [m for m in plan.moves if m.stroke == k and m.kind == "lower"][-1]
        where = cart_disp(down.registers)
        assert np.linalg.norm(where[:2] - stroke[0]) <= TOL and abs(where[2]) <= TOL
        assert where[3] == pytest.approx(-90, abs=0.5)
    assert plan.moves[-1].stroke is None


sheet_points = st.tuples(st.floats(3.0, 10.0), st.floats(-4.5, 4.5))


@settings(max_examples=12, deadline=None)
@given(st.lists(st.lists(sheet_points, min_size=1, max_size=5), min_size=1, max_size=3))
def test_any_drawing_on_the_sheet_plans_within_tolerance(strokes):
    """Each pen-down move, measured here at the plan's own samples, is within the deviation
    the plan reports for it (and that within TOL); measured four times as densely, within
    TOL but for the stated BETWEEN_SAMPLES (once a flaky exact comparison: 0.0100000129
    in between the samples of a move the plan measured at 0.0099990)."""
    plan = plan_drawing(strokes)
    assert plan.deviation <= TOL
    assert plan.counts()["lower"] == len(strokes)
    for start, move in moves_with_starts(plan):
        if move.pen_down:
            stroke = np.asarray(strokes[move.stroke])
            flat = np.column_stack([stroke, np.zeros(len(stroke))])
            at_samples = pen_path(start, move.registers, n=planning._CHECK_SAMPLES)
            assert distance_to_polyline(at_samples, flat).max() <= move.deviation + ROUNDING
            dense = pen_path(start, move.registers, n=4 * planning._CHECK_SAMPLES)
            assert distance_to_polyline(dense, flat).max() <= TOL + BETWEEN_SAMPLES


#: Notebook 6's saved output of its house plan (the cell after "plan = plan_drawing(house)").
NOTEBOOK_6_HOUSE = """\
<Plan: 39 moves (4 travel, 3 lower, 29 draw, 3 lift) for 3 strokes, within 0.0100 in>
   0 travel       0       nan  [393, 555, -130, -1, 0, -130]
   1 lower        0    0.0054  [0, 95, 27, 1, 0, 27]
   2 draw         0    0.0086  [-131, 2, 20, 0, 0, 20]
   3 draw         0    0.0084  [-149, 2, 13, -1, 0, 13]
   4 draw         0    0.0082  [-154, 1, 2, 1, 0, 2]
   5 draw         0    0.0099  [-162, -2, -9, 0, 0, -9]
   6 draw         0    0.0097  [-153, -3, -20, 0, 1, -20]
   7 draw         0    0.0059  [-37, 0, -6, 0, -1, -6]"""


def test_the_house_plan_is_what_notebook_6_shows():
    """Notebook 6 prints the house's plan and its first eight @STEP arguments, and nbval
    holds its saved output to every run: the planner must still give them (a change to
    its choices, even a good one, means re-running the notebook and re-reading its text,
    and updating this copy)."""
    plan = plan_drawing(place(SHAPES["house"], center=(7.5, 0), size=4))
    rows = [
        f"{k:4d} {m.kind:7} {'-' if m.stroke is None else m.stroke:>6} {m.deviation:9.4f}  "
        f"{rel.tolist()}"
        for k, (m, rel) in enumerate(zip(plan.moves[:8], plan.relative_steps()[:8], strict=True))
    ]
    assert "\n".join([repr(plan), *rows]) == NOTEBOOK_6_HOUSE


def test_the_square_at_four_tolerances_is_what_notebook_6_shows():
    """Notebook 6's table of pen-down moves against the tolerance (saved output, as above):
    the search's choices decide these counts, not only whether a plan is within tolerance."""
    square = place(SHAPES["square"], size=4)
    draws = [plan_drawing(square, tolerance=t).counts()["draw"] for t in (0.005, 0.01, 0.02, 0.05)]
    assert draws == [29, 20, 16, 11]


def test_the_margin_between_samples_is_needed_and_enough():
    """The drawing that once failed: dense sampling finds the pen past TOL by ~1e-6 in,
    which BETWEEN_SAMPLES covers ten times over, while the plan's samples stay within."""
    strokes = [[(3.8, 0.0), (10.0, 2.7429973266080863)]]
    plan = plan_drawing(strokes)
    flat = np.column_stack([np.asarray(strokes[0]), np.zeros(2)])
    past = [
        distance_to_polyline(pen_path(start, m.registers, n=2001), flat).max() - TOL
        for start, m in moves_with_starts(plan)
        if m.pen_down
    ]
    assert 0 < max(past) < BETWEEN_SAMPLES / 5


def test_strokes_that_meet_need_no_travel_and_no_move_is_empty():
    placed = place([[(0, 0), (1, 0)], [(1, 0), (1, 1)]], size=2)
    plan = plan_drawing(placed)
    assert [m.kind for m in plan.moves if m.stroke == 1][0] == "lower"
    assert (np.abs(plan.relative_steps()).sum(axis=1) > 0).all()


def test_a_looser_tolerance_takes_fewer_moves_and_each_keeps_its_own():
    placed = place(SHAPES["heart"])
    counts = {}
    for tol in (0.0075, 0.01, 0.02, 0.05):
        plan = plan_drawing(placed, tolerance=tol)
        assert plan.deviation <= tol
        counts[tol] = plan.counts()["draw"]
    assert counts[0.0075] > counts[0.01] > counts[0.02] > counts[0.05]


def test_a_tolerance_finer_than_the_half_steps_says_so():
    with pytest.raises(Unreachable, match="the nearest half-step registers already put the pen"):
        plan_drawing(place(SHAPES["square"]), tolerance=0.0005)


def test_a_plan_says_how_many_moves_of_each_kind_for_how_many_strokes():
    one = plan_drawing([[(6.0, 0.0), (7.0, 0.0)]])
    kinds = [m.kind for m in one.moves]
    counts = ", ".join(f"{kinds.count(k)} {k}" for k in ("travel", "lower", "draw", "lift"))
    worst = max(m.deviation for m in one.moves if m.kind != "travel")
    assert repr(one) == f"<Plan: {len(kinds)} moves ({counts}) for 1 stroke, within {worst:.4f} in>"
    two = plan_drawing([[(6.0, 0.0), (7.0, 0.0)], [(6.0, 1.0)]])
    assert repr(two).startswith(f"<Plan: {len(two.moves)} moves (3 travel, 2 lower, ")
    assert " for 2 strokes, within " in repr(two)


def test_a_tolerance_the_half_steps_cannot_meet_names_the_point_and_the_real_miss():
    """The message names where the move starts, where it fails and how far the nearest
    registers put the pen from that point, measured here with cart_disp."""
    with pytest.raises(Unreachable) as caught:
        plan_drawing([[(6.0, 0.0), (7.0, 0.0)]], tolerance=0.002)
    message = str(caught.value)
    found = re.fullmatch(
        r"lowering onto stroke 0: no move from \((.*)\) in stays within the tolerance 0\.002 "
        r"in: at \((.*)\) the nearest half-step registers already put the pen (\S+) in away "
        rf"\(the arm's resolution is about {arm.RESOLUTION} in\)",
        message,
    )
    assert found, message
    start, there = (np.array([float(c) for c in g.split(", ")]) for g in found.groups()[:2])
    # the pen on its way down onto the stroke's first point, 0.05 in (the spacing) apart
    assert start == pytest.approx([6, 0, 0.05]) and there == pytest.approx([6, 0, 0])
    miss = np.linalg.norm(cart_disp(nearest_registers(pen_poses([there])[0]))[:3] - there)
    assert float(found.group(3)) == pytest.approx(miss, abs=5e-5)
    assert 0.002 < miss < arm.RESOLUTION


@pytest.mark.parametrize("spacing", [0.0, -0.05, math.inf, math.nan])
def test_a_spacing_that_is_not_a_positive_number_of_inches_is_refused(spacing):
    with pytest.raises(
        ValueError, match=rf"^spacing must be a positive number of inches, got {spacing}$"
    ):
        plan_drawing([[(6.0, 0.0), (7.0, 0.0)]], spacing=spacing)
    with pytest.raises(
        ValueError, match=r"^tolerance must be a positive number of inches, got inf$"
    ):
        plan_drawing([[(6.0, 0.0), (7.0, 0.0)]], tolerance=math.inf)


def test_a_coarse_spacing_still_draws_within_the_tolerance():
    # candidates 0.2 in apart instead of 0.05: fewer to choose from, the same tolerance
    plan = plan_drawing([[(6.0, -1.0), (6.0, 1.0)]], spacing=0.2)
    assert plan.deviation <= TOL


@pytest.mark.parametrize(
    "registers, shape",
    [(np.zeros(6), "(6,)"), (np.zeros((3, 5)), "(3, 5)"), (np.zeros((1, 6)), "(1, 6)")],
)
def test_interpolate_refuses_anything_but_two_or_more_rows_of_six(registers, shape):
    with pytest.raises(
        ValueError,
        match=rf"^registers must be an \(n >= 2, 6\) array, got shape {re.escape(shape)}$",
    ):
        interpolate(registers)


def test_interpolate_samples_each_move_evenly():
    path = interpolate([[0, 0, 0, 0, 0, 0], [8, -4, 4, 0, 0, 4]], samples=5)
    assert np.array_equal(path[0, :, 0], [0, 2, 4, 6, 8])
    assert np.array_equal(path[0, :, 1], [0, -1, -2, -3, -4])
    assert interpolate(np.zeros((4, 6))).shape == (3, planning._CHECK_SAMPLES, 6)


def test_waypoint_deviations_takes_the_first_and_last_point_and_refuses_past_them():
    pts = np.column_stack([np.full(5, 6.0), np.linspace(-0.2, 0.2, 5), np.zeros(5)])
    regs = nearest_registers(pen_poses(pts))
    assert waypoint_deviations(pts, regs, [0, 4]).shape == (1,)
    assert waypoint_deviations(pts, regs, [1, 2, 3]).shape == (2,)
    bad = {
        "[-1  4]": [-1, 4],
        "[0 5]": [0, 5],
        "[0 1 5]": [0, 1, 5],  # past the end after a good second one
        "[0 2 2 4]": [0, 2, 2, 4],
        "[0 3 2 4]": [0, 3, 2, 4],
        "[3]": [3],
    }
    for s, w in bad.items():
        with pytest.raises(
            ValueError,
            match=rf"^waypoints must be increasing indices into the points, got {re.escape(s)}$",
        ):
            waypoint_deviations(pts, regs, w)
    for p, r in ((pts[:4], regs), (pts[:, :2], regs), (np.stack([pts] * 3, axis=1), regs)):
        with pytest.raises(
            ValueError, match=r"^points must be \(n, 3\) and registers \(n, 6\), with the same n$"
        ):
            waypoint_deviations(p, r, [0, 3])


def test_segment_distances_to_a_segment_of_no_length_is_to_its_point():
    # a pen curve can pause (two samples at one point): the distance is to that point
    p = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 2.0]])
    a = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    b = np.array([[0.0, 0.0, 0.0], [10.0, 2.0, 0.0]])
    d = planning.segment_distances(p, a, b)
    assert d == pytest.approx(np.array([[5.0, math.hypot(7, 2)], [2.0, math.hypot(10, 2)]]))
    # and in batches: (J, P, 3) points to (J, M, 3) segments
    batch = planning.segment_distances(
        np.stack([p, p + 1]), np.stack([a, a + 1]), np.stack([b, b + 1])
    )
    assert batch == pytest.approx(np.stack([d, d]))


def test_segment_distances_along_inside_and_beyond_a_segment():
    a, b = np.array([[1.0, 1.0, 1.0]]), np.array([[5.0, 1.0, 1.0]])
    p = np.array(
        [[3.0, 1.0, 4.0], [0.0, 1.0, 1.0], [7.0, 1.0, 1.0], [5.0, 4.0, 5.0], [2.0, 1.0, 1.0]]
    )
    expect = [3.0, 1.0, 2.0, 5.0, 0.0]
    assert planning.segment_distances(p, a, b)[:, 0] == pytest.approx(expect, abs=1e-7)
    assert planning.segment_distances(p, b, a)[:, 0] == pytest.approx(expect, abs=1e-7)


def test_a_plan_keeps_the_settings_it_was_planned_with():
    strokes = [[(6.0, 0.0), (7.0, 0.0)], [(6.5, 1.0)]]
    plan = plan_drawing(
        strokes, tolerance=0.02, clearance=0.7, roll=10, roll_frame="cartesian", grip=0.3
    )
    settings = (plan.tolerance, plan.clearance, plan.roll, plan.roll_frame, plan.grip)
    assert settings == (0.02, 0.7, 10.0, "cartesian", 0.3)
    assert all(type(v) is float for v in settings if v != "cartesian")
    assert len(plan.strokes) == 2 and np.array_equal(plan.strokes[0], strokes[0])


def test_bow_floor_holds_the_pen_at_its_grip_up_to_the_fingers_range():
    assert bow_floor((6, 0), (7, 0), grip=3.0) == 1
    with pytest.raises(
        Unreachable, match=r"^stroke 0, point 0 at \(6, 0\) in cannot be drawn: .* grip"
    ):
        bow_floor((6, 0), (7, 0), grip=3.01)


# --- the floor no plan can beat on a straight line --------------------------------------


@pytest.mark.parametrize("name", ["square", "house"])
def test_no_line_of_a_picture_is_planned_in_fewer_moves_than_its_bow_floor(name):
    for stroke in place(SHAPES[name]):
        for a, b in zip(stroke[:-1], stroke[1:], strict=True):
            planned = plan_drawing([[tuple(a), tuple(b)]]).counts()["draw"]
            assert 1 <= bow_floor(a, b) <= planned


def test_the_bow_floor_follows_the_sagitta_of_a_swing_round_the_base():
    # A line across the arm at reach x is nearly an arc of radius x about the base: a
    # move L long bows about L^2 / (8 x), so no piece may be longer than sqrt(16 tol x).
    for x in (5.0, 7.0, 9.0, 11.0):
        estimate = math.ceil(3.0 / math.sqrt(16 * TOL * x))
        assert bow_floor((x, -1.5), (x, 1.5)) in (estimate, estimate + 1)
    assert bow_floor((7, -0.2), (7, 0.2)) == 1
    # ... and pieces grow as the square root of the tolerance
    coarse, fine = (bow_floor((5.5, -2), (5.5, 2), t) for t in (0.04, 0.01))
    assert 1.5 <= fine / coarse <= 2.5


def _greedy_cut(a, b, tolerance, step, grip=0.0, samples=41):
    """bow_floor worked out another way: from each cut, the longest piece whose move (joint
    angles interpolated, ``samples`` points) stays within 2 tolerance of its own chord. Greedy
    is the fewest here because a shorter piece from the same start bows less."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = math.ceil(np.linalg.norm(b - a) / step)
    poses = np.zeros((n + 1, 6))
    poses[:, :2] = a + np.linspace(0, 1, n + 1)[:, None] * (b - a)
    poses[:, 3] = -np.pi / 2
    poses[:, 5] = grip  # the hand's length follows the fingers' opening (Eqn 22)
    q = kinematics.inverse(poses)

    def bow(i, j):
        pen = kinematics.forward(q[i] + np.linspace(0, 1, samples)[:, None] * (q[j] - q[i]))
        d = pen[:, :3] - pen[0, :3]
        chord = d[-1] / np.linalg.norm(d[-1])
        along = np.clip(d @ chord, 0, np.linalg.norm(d[-1]))
        return np.linalg.norm(d - along[:, None] * chord, axis=1).max()

    cut, pieces = 0, 0
    while cut < n:
        end = cut + 1
        while end < n and bow(cut, end + 1) <= 2 * tolerance:
            end += 1
        cut, pieces = end, pieces + 1
    return pieces


@pytest.mark.parametrize(
    "a, b, tolerance",
    [
        ((5.5, -2), (5.5, 2), 0.01),  # across the arm
        ((5.5, 0), (9.5, 0), 0.01),  # straight out
        ((4, -3), (9, 2), 0.01),  # slanted
        ((6, -3), (6, 3), 0.02),
        ((3, -1), (10, 1), 0.005),
        # 1.1 in: one piece bows 0.022 in (> 2 tolerance), the line one step shorter 0.0197
        ((7, -0.55), (7, 0.55), 0.01),
        ((3, 0), (11.5, 0), 0.01),  # out to the edge of the reach: the bows change along it
        ((2.5, -1), (11, 1), 0.01),
    ],
)
def test_the_bow_floor_is_the_fewest_pieces_an_independent_cut_finds(a, b, tolerance):
    # the two ways sum their distances in other orders: a bow within 1e-9 of the limit
    # may fall either side of it, so the cut is made a hair tighter and looser
    tighter, looser = (_greedy_cut(a, b, tolerance * (1 + e), 0.05) for e in (-1e-9, 1e-9))
    assert looser <= bow_floor(a, b, tolerance, step=0.05) <= tighter
    assert tighter - looser <= 1


def test_the_bow_floor_holds_the_pen_at_its_grip():
    # on this line the floor is 9 pieces with the fingers shut and 10 at 1.5 in open
    a, b = (2.5, -1), (11, 1)
    tighter, looser = (_greedy_cut(a, b, 0.01 * (1 + e), 0.05, grip=1.5) for e in (-1e-9, 1e-9))
    assert looser <= bow_floor(a, b, grip=1.5, step=0.05) <= tighter
    assert _greedy_cut(a, b, 0.01, 0.05, grip=1.5) != _greedy_cut(a, b, 0.01, 0.05)


def test_the_bow_floor_of_a_line_one_step_past_a_piece_is_one_more():
    assert bow_floor((7, -0.55), (7, 0.5), step=0.05) == 1  # 1.05 in, 21 steps: one piece
    assert bow_floor((7, -0.55), (7, 0.55), step=0.05) == 2  # 1.1 in, 22 steps: two
    assert bow_floor((7, 0), (7, 0.004)) == 1  # shorter than a step: one piece, from its start


@pytest.mark.parametrize(
    "args, kwargs, error, message",
    [
        (((6, 0, 0), (7, 0)), {}, ValueError, "are \\(x, y\\) points on the paper"),
        (((6, 0), (7, math.nan)), {}, ValueError, "are \\(x, y\\) points on the paper"),
        (((6, 0), (7, 0), 0.0), {}, ValueError, "tolerance must be a positive number"),
        (((6, 0), (7, 0)), {"step": 0}, ValueError, "step must be a positive number .* got 0$"),
        (((6, 0), (15, 0)), {}, Unreachable, "point 1 at \\(15, 0\\) in cannot be drawn"),
        # both ends reachable, the line between them through the arm's body
        (((1, -3), (1, 3)), {}, Unreachable, "on the line from point 0 to 1, at \\(1, -1.28\\) in"),
        # a tolerance no move of one step can keep
        (((5, -2), (5, 2), 1e-5), {"step": 0.5}, ValueError, "no cut of the line into pieces 0.5"),
    ],
)
def test_bow_floor_refuses_what_it_cannot_measure(args, kwargs, error, message):
    with pytest.raises(error, match=message):
        bow_floor(*args, **kwargs)


def test_plan_starts_and_parks_where_it_is_told():
    placed = place(SHAPES["square"], size=1)
    bare = plan_drawing(placed, start=None, park=None)
    assert bare.kinds[0] == "lower" and bare.kinds[-1] == "lift"
    home = plan_drawing(placed, start="Home", park=kinematics.named_pose_steps("Cal Pt"))
    assert home.start == (0, 0, 0, 0, 0, 0)
    assert np.array_equal(home.registers[-1], kinematics.named_pose_steps("Cal Pt"))
    with pytest.raises(ValueError, match="unknown pose 'Nowhere'"):
        plan_drawing(placed, start="Nowhere")
    with pytest.raises(ValueError, match="6 integer registers"):
        plan_drawing(placed, start=[1.5, 0, 0, 0, 0, 0])


#: Pen-down moves each picture of the menu takes at its default placement (the greedy
#: longest step, then the wider search with other register vectors). A change that plans
#: more moves is a regression of the planner's one aim; fewer is welcome (lower these).
MENU_DRAW_MOVES = {
    "circle": 28,
    "square": 20,
    "fish": 37,
    "heart": 32,
    "house": 29,
    "palm tree": 28,
}


@pytest.mark.parametrize("name", MENU)
def test_no_picture_of_the_menu_takes_more_pen_down_moves_than_it_did(plans, name):
    assert plans[name].counts()["draw"] <= MENU_DRAW_MOVES[name]


def test_a_named_start_or_park_holds_the_pen_at_the_plans_grip():
    placed = place(SHAPES["square"], size=1)
    opening = round(0.4 * arm.GRIP_STEPS_PER_INCH)
    plan = plan_drawing(placed, grip=0.4, start="Home", park="Cal Pt")
    assert plan.start == (0, 0, 0, 0, 0, opening)  # Home, with the pen in the hand
    park = plan.registers[-1]
    assert park[5] - park[2] == opening
    assert cart_disp(park)[:3] == pytest.approx(arm.CARTESIAN_POSES["Cal Pt"][:3], abs=0.01)


@pytest.mark.parametrize("what", ["start", "park"])
@pytest.mark.parametrize(
    "pose, shown",
    [([1, 2, 3, 4, 5], "[1, 2, 3, 4, 5]"), (np.zeros(6), "array([0., 0., 0., 0., 0., 0.])")],
)
def test_a_start_or_park_that_is_not_six_integer_registers_is_refused_by_name(what, pose, shown):
    names = re.escape(str(arm.POSE_NAMES))
    with pytest.raises(
        ValueError,
        match=rf"^a {what} pose is a name {names} or 6 integer registers, got {re.escape(shown)}$",
    ):
        plan_drawing([[(6.0, 0.0), (7.0, 0.0)]], **{what: pose})


def test_park_registers_that_would_open_the_hand_on_the_pen_are_refused():
    cal = kinematics.named_pose_steps("Cal Pt")
    message = (
        "the park registers hold the hand 0.000 in open (J6 - J3 = 0), but grip=0.4 in "
        "(148 half-steps): the plan would open or close the hand on the pen; pass the grip it holds"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        plan_drawing([[(6.0, 0.0), (7.0, 0.0)]], grip=0.4, park=cal)
    # one half-step of opening more is still the wrong grip
    with pytest.raises(ValueError, match=r"hold the hand 0\.003 in open \(J6 - J3 = 1\)"):
        plan_drawing([[(6.0, 0.0), (7.0, 0.0)]], park=cal + [0, 0, 0, 0, 0, 1])


def test_a_start_or_park_whose_joint_move_goes_into_the_table_is_refused():
    """From the pen near the base to a stroke far out, the joint move dips 1.26 in into the
    table; the planner refuses it (and the way back to park) rather than plan it."""
    near = cart_cmd([3, 0, 0.1, -90, 0, 0])
    far = [[(12.0, 0.0), (12.3, 0.0)]]
    with pytest.raises(
        Unreachable,
        match=r"^the move from the start to above stroke 0: it would take the hand down to "
        r"z = -1\.\d{3} in, into the table$",
    ):
        plan_drawing(far, start=near)
    with pytest.raises(
        Unreachable,
        match=r"^the move to the park pose: it would take the hand down to z = -1\.\d{3} in",
    ):
        plan_drawing(far, park=near)


def test_an_unreachable_drawing_is_refused_naming_its_first_point():
    far = place(SHAPES["square"], center=(12, 0), size=3, sheet=None)
    with pytest.raises(Unreachable, match=r"^stroke 0, point 2 at \(13.5, -1.5\) in cannot"):
        plan_drawing(far)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"tolerance": 0}, "tolerance must be a positive number of inches, got 0"),
        ({"clearance": -1}, "clearance must be a positive"),
        ({"roll_frame": "tool"}, "roll_frame must be one of"),
    ],
)
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        plan_drawing(place(SHAPES["square"], size=1), **kwargs)


def test_the_pen_is_held_at_the_same_opening_from_start_to_park():
    placed = place(SHAPES["square"], size=1)
    plan = plan_drawing(placed, grip=0.4)
    openings = np.vstack([plan.start, plan.registers])
    assert set(openings[:, 5] - openings[:, 2]) == {round(0.4 * arm.GRIP_STEPS_PER_INCH)}
    # Cal Pt--'s place, with the pen in the hand
    assert cart_disp(plan.start)[:3] == pytest.approx(arm.CAL_PT_MINUS[:3], abs=0.01)
    with pytest.raises(ValueError, match="the start registers hold the hand 0.000 in open"):
        plan_drawing(placed, grip=0.4, start=kinematics.named_pose_steps("Cal Pt"))


def test_roll_and_grip_settings_reach_the_registers():
    placed = place(SHAPES["square"], size=1, center=(7, 2))
    plan = plan_drawing(placed, roll=30, roll_frame="cartesian", grip=0.4)
    assert plan.deviation <= TOL
    poses = cart_disp(plan.registers[plan.pen_down], "cartesian")
    assert poses[:, 4] == pytest.approx(30, abs=0.5)
    assert poses[:, 5] == pytest.approx(0.4, abs=0.002)


# --- plots and imports ----------------------------------------------------------------------


def test_plots_draw_every_stroke_and_every_move(plans):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = plot_strokes(SHAPES["house"])
    assert len(ax.lines) == 3
    plan = plans["palm tree"]
    ax = plot_plan(plan)
    drawn = plan.counts()["draw"] + plan.counts()["travel"]
    assert len(ax.lines) == drawn + 3  # and the sheet's outline, the waypoints, the dots
    assert ax.xaxis_inverted()
    plt.close("all")


def test_the_plan_picture_draws_what_its_docstring_says():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgba

    plan = plan_drawing(place([[(0, 0), (1, 0)], [(0, 1)]], size=0.5))
    ax = plot_plan(plan)
    outline, *moves, waypoints, dots = ax.lines
    # the sheet's outline, closed, in grey
    corners = LETTER.corners()
    assert np.array_equal(outline.get_xydata(), np.vstack([corners, corners[:1]])[:, ::-1])
    assert outline.get_linestyle() == "-" and to_rgba(outline.get_color())[:3] == (0.7,) * 3
    # the pen path solid black and thicker than the dashed travel in the style's first colour
    traced = plan.trace()
    drawn = [k for k, m in enumerate(plan.moves) if m.kind in ("draw", "travel")]
    assert len(moves) == len(drawn)
    for line, k in zip(moves, drawn, strict=True):
        assert np.allclose(line.get_xydata(), traced[k][:, [1, 0]])
        if plan.moves[k].kind == "draw":
            assert (line.get_color(), line.get_linestyle()) == ("k", "-")
            pen_width = line.get_linewidth()
        else:
            assert (line.get_color(), line.get_linestyle()) == ("C0", "--")
            travel_width = line.get_linewidth()
    assert pen_width > travel_width
    # the pen-down waypoints as dots of the second colour, a one-point stroke as a bigger black dot
    down = traced[plan.pen_down][:, -1]
    assert np.allclose(waypoints.get_xydata(), down[:, [1, 0]])
    assert (waypoints.get_marker(), waypoints.get_color(), waypoints.get_linestyle()) == (
        "o",
        "C1",
        "None",
    )
    assert np.allclose(dots.get_xydata(), [plan.strokes[1][0][::-1]])
    assert (dots.get_marker(), dots.get_color(), dots.get_linestyle()) == ("o", "k", "None")
    assert dots.get_markersize() > waypoints.get_markersize()
    # the base, upright as seen from behind the arm
    (base,) = ax.patches
    assert base.center == (0, 0) and base.get_radius() == arm.BODY_RADIUS
    assert ax.get_aspect() == 1.0 and ax.xaxis_inverted() and not ax.yaxis_inverted()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("y (in)", "x (in)")
    assert ax.get_title() == f"1 pen-down moves, {len(plan)} in all"
    plt.close("all")


def test_the_plan_picture_goes_on_the_axes_it_is_given_without_a_sheet_or_dots():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    plan = plan_drawing(place([[(0, 0), (1, 0)]], size=0.5), start=None, park=None)
    assert plot_plan(plan, ax=ax, sheet=None) is ax
    # no outline and no dots: the draw move and its waypoint only
    assert [line.get_color() for line in ax.lines] == ["k", "C1"]
    plt.close("all")


def test_the_plan_picture_keeps_its_line_styles_under_the_course_style():
    """The course's style cycles dashes and colours: on axes that show something already,
    the outline and the pen's path must still be solid, the travel dashed, whatever the
    cycle would give them next."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tmlib.course import figures

    plan = plan_drawing(place([[(0, 0), (1, 0)], [(0, 1)]], size=0.5))
    with figures.style():
        _, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])  # something there already: the cycle has moved on
        plot_plan(plan, ax=ax)
        styles = [(line.get_color(), line.get_linestyle()) for line in ax.lines[1:]]
    kinds = [m.kind for m in plan.moves if m.kind in ("draw", "travel")]
    pen = {"draw": ("k", "-"), "travel": ("C0", "--")}
    assert styles == [("0.7", "-")] + [pen[k] for k in kinds] + [("C1", "None"), ("k", "None")]
    plt.close("all")


def test_import_tmlib_does_not_load_drawing_and_drawing_does_not_load_matplotlib():
    code = (
        "import sys, tmlib; assert 'tmlib.drawing' not in sys.modules; "
        "import tmlib.drawing; assert 'matplotlib' not in sys.modules; print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr
