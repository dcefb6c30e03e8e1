"""The Teachmover model: Tables 4-1/4-2/4-4, Eqns 1-22, cart_cmd and cart_disp."""

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tmlib import Unreachable, arm, cart_cmd, cart_disp, joints, kinematics

DEG = math.pi / 180


# --- Table 4-1 ------------------------------------------------------------------


@pytest.mark.parametrize(
    "motor, per_degree",
    [("base", 19.64), ("shoulder", 19.64), ("elbow", 11.55), ("right wrist", 4.27)],
)
def test_steps_per_revolution_give_the_per_degree_column_of_table_4_1(motor, per_degree):
    assert arm.STEPS_PER_REV[motor] / 360 == pytest.approx(per_degree, abs=0.005)


def test_the_per_radian_column_of_table_4_1_is_rounded_and_wrong_for_the_wrist():
    # Base, shoulder and elbow agree with their per-revolution figures to rounding...
    for motor, per_radian in [("base", 1125), ("shoulder", 1125), ("elbow", 661.2)]:
        assert arm.STEPS_PER_RAD[motor] == pytest.approx(per_radian, abs=0.6)
    # ...but the wrist's 241 is 4.21 per degree, not the 4.27 of the same row: 1536
    # per revolution (and the thesis' own Table A-2) say 244.5 per radian.
    assert arm.STEPS_PER_RAD["right wrist"] == pytest.approx(244.46, abs=0.01)
    assert arm.STEPS_PER_RAD["left wrist"] == arm.STEPS_PER_RAD["right wrist"]


def test_hand_length_is_table_4_2_at_parallel_fingers_and_grows_as_it_closes():
    # Eqn 22 with Table 4-4: LL is 3.80 in with the fingers ~1.5 in apart (Table 4-2).
    assert kinematics.hand_length(arm.G0) == pytest.approx(arm.LL, abs=0.005)
    g = np.linspace(0, 3, 31)
    ll = kinematics.hand_length(g)
    assert ll.argmin() == np.abs(g - arm.G0).argmin()
    assert ll.max() - ll.min() < 0.2  # "the variation is small" (Figure 4-13)


# --- Eqns 1-5 and the hand coupling ------------------------------------------------

angles = st.tuples(
    st.floats(-1.5, 1.5),
    st.floats(-0.6, 2.5),
    st.floats(-2.6, 0.0),
    st.floats(-3.0, 1.5),
    st.floats(-6.0, 6.0),
    st.floats(0.0, 3.0),
)


@settings(max_examples=500, deadline=None)
@given(angles)
def test_angles_and_steps_round_trip(q):
    back = joints.steps_to_angles(joints.angles_to_steps(q))
    np.testing.assert_allclose(back, q, atol=1e-12)


def test_eqns_4_and_5_pitch_and_roll_from_the_wrist_motors():
    # P = -0.5 (theta5 + theta4), R = 0.5 (theta5 - theta4), each theta in wrist-motor steps.
    k = arm.STEPS_PER_RAD["right wrist"]
    j4, j5 = 455.0, 312.0
    q = joints.steps_to_angles([0, 0, 0, j4, j5, 0])
    assert q[3] == pytest.approx(-0.5 * (j5 + j4) / k)
    assert q[4] == pytest.approx(0.5 * (j5 - j4) / k)


def test_the_hand_motor_follows_the_elbow_motor():
    # Moving only the elbow motor changes the opening; moving both alike keeps it.
    g0 = joints.steps_to_angles([0, 0, 100, 0, 0, 100 + 371])[5]
    assert g0 == pytest.approx(1.0)
    assert joints.steps_to_angles([0, 0, 400, 0, 0, 100 + 371])[5] == pytest.approx(1.0 - 300 / 371)
    assert joints.steps_to_angles([0, 0, 400, 0, 0, 400 + 371])[5] == pytest.approx(1.0)


def test_a_vector_of_the_wrong_length_is_named():
    with pytest.raises(ValueError, match=r"^joint angles must be 6 numbers .* got shape \(3,\)"):
        joints.angles_to_steps([0.0, 0.1, 0.2])
    with pytest.raises(ValueError, match=r"^motor steps must be 6 numbers .* got shape \(7,\)"):
        joints.steps_to_angles(np.zeros(7))


def test_the_shoulder_motor_alone_keeps_the_forearm_angle():
    # The cables make the elbow motor set the forearm's absolute angle (Eqn 3).
    a = joints.steps_to_angles([0, -300, 800, 0, 0, 800])
    b = joints.steps_to_angles([0, -900, 800, 0, 0, 800])
    assert a[2] == b[2] and a[1] != b[1]


# --- named poses ---------------------------------------------------------------------


def test_home_is_every_register_zero_and_the_arm_stretched_out():
    assert kinematics.named_pose_steps("Home").tolist() == [0] * 6
    x, y, z, pitch, roll, grip = cart_disp([0] * 6)
    assert x == pytest.approx(2 * arm.L + kinematics.hand_length(0.0))
    assert (y, z, pitch, roll, grip) == (0, arm.H, 0, 0, 0)


def test_home_is_accepted_although_its_wrist_is_exactly_at_full_reach():
    home = cart_disp([0] * 6)
    assert cart_cmd(home).tolist() == [0] * 6


@pytest.mark.parametrize("name", ["Cal Pt", "Cal Pt--"])
def test_cartesian_named_poses_are_valid_and_round_trip(name):
    steps = kinematics.named_pose_steps(name)
    pose = cart_disp(steps)
    np.testing.assert_allclose(pose[:3], arm.CARTESIAN_POSES[name][:3], atol=arm.RESOLUTION)
    np.testing.assert_allclose(pose[3:5], arm.CARTESIAN_POSES[name][3:5], atol=0.3)


def test_unknown_pose_name_lists_the_named_poses():
    with pytest.raises(ValueError, match="Cal Pt--"):
        kinematics.named_pose_steps("Park")


# --- Eqns 6-21: FK and IK are inverses ---------------------------------------------


def _joint_vector_in_range(draw_fractions):
    """A joint vector inside every range in arm.JOINT_LIMITS, from six fractions."""
    f1, f2, f3, f4, f5, f6 = draw_fractions
    lim = arm.JOINT_LIMITS
    t1 = np.interp(f1, [0, 1], lim["base"][:2])
    t2 = np.interp(f2, [0, 1], lim["shoulder"][:2])
    lo3 = max(lim["elbow"][0], t2 + lim["elbow bend"][0])
    hi3 = min(lim["elbow"][1], t2 + lim["elbow bend"][1])
    t3 = np.interp(f3, [0, 1], [lo3, hi3])
    p = t3 + np.interp(f4, [0, 1], lim["pitch"][:2])
    r = np.interp(f5, [0, 1], lim["roll"][:2])
    g = np.interp(f6, [0, 1], lim["grip"][:2])
    return np.array([t1, t2, t3, p, r, g])


fractions = st.tuples(*[st.floats(0.001, 0.999)] * 6)


@settings(max_examples=3000, deadline=None)
@given(fractions)
def test_ik_of_fk_returns_the_joint_angles_within_their_ranges(f):
    q = _joint_vector_in_range(f)
    pose = kinematics.forward(q)
    pose_deg = np.concatenate([pose[:3], np.degrees(pose[3:5]), pose[5:]])
    try:
        steps = cart_cmd(pose_deg)
    except Unreachable as e:
        # In range but in the table or the body: the only reasons left.
        assert "table" in str(e) or "body" in str(e), str(e)
        return
    back = kinematics.inverse(pose)
    np.testing.assert_allclose(back, q, atol=1e-7)
    np.testing.assert_array_equal(steps, np.rint(joints.angles_to_steps(q)))


@settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    st.floats(-6, 18),
    st.floats(-12, 12),
    st.floats(-0.1, 16),
    st.floats(-180, 90),
    st.floats(-360, 360),
    st.floats(0, 3),
)
def test_fk_of_ik_is_the_identity_wherever_cart_cmd_accepts_the_pose(x, y, z, p, r, g):
    pose = [x, y, z, p, r, g]
    try:
        steps = cart_cmd(pose)
    except Unreachable:
        assume(False)
    rad = np.array([x, y, z, p * DEG, r * DEG, g])
    np.testing.assert_allclose(kinematics.forward(kinematics.inverse(rad)), rad, atol=1e-9)
    # Through the integer registers it comes back within half a step of every
    # motor: at most ~0.018 in at full stretch (elbow 0.005, wrist pitch 0.008, ...).
    back = cart_disp(steps)
    assert np.linalg.norm(back[:3] - pose[:3]) < 0.02
    # The opening is a difference of two rounded registers (K6 - K3): one step.
    assert abs(back[5] - g) <= 1 / arm.GRIP_STEPS_PER_INCH + 1e-9


def test_both_elbow_branches_reach_the_same_point():
    pose = np.array([9.0, 2.0, 1.0, -80 * DEG, 0.2, 0.5])
    up = kinematics.inverse(pose, elbow="up")
    down = kinematics.inverse(pose, elbow="down")
    assert up[2] - up[1] < 0 < down[2] - down[1]  # the bend has opposite signs
    for q in (up, down):
        np.testing.assert_allclose(kinematics.forward(q), pose, atol=1e-12)


def test_elbow_down_is_past_the_elbow_bend_range():
    with pytest.raises(Unreachable, match="elbow bend at 115.0 deg, past its range of -180 to 0"):
        cart_cmd([8, 0, 14, 0, 0, 0], elbow="down")
    cart_cmd([8, 0, 14, 0, 0, 0], elbow="up")  # the same point, elbow up


def test_a_point_behind_the_base_is_reached_over_the_top():
    # The base turns only +-90 deg: for x < 0 it stays near 0 and the hand
    # reaches back past the base axis (pitch below -90 deg points it backwards).
    pose = [-1.7, 0.3, 5, -150, 0, 0]
    steps = cart_cmd(pose)
    q = joints.steps_to_angles(steps)
    assert abs(q[0]) < 0.2
    assert kinematics.joint_positions(q)[3, 0] > 0 > kinematics.joint_positions(q)[4, 0]
    np.testing.assert_allclose(cart_disp(steps)[:3], pose[:3], atol=arm.RESOLUTION)


def test_roll_frames_eqn_10():
    # With R1 = 1 the roll is measured from the x axis: arm roll = roll - theta1.
    pose = [6, 3, 1, -90, 10, 0]
    theta1 = math.degrees(math.atan2(3, 6))
    cart = cart_cmd(pose, roll_frame="cartesian")
    armf = cart_cmd([6, 3, 1, -90, 10 - theta1, 0], roll_frame="arm")
    np.testing.assert_array_equal(cart, armf)
    np.testing.assert_allclose(cart_disp(cart, roll_frame="cartesian")[4], 10, atol=0.3)
    with pytest.raises(ValueError, match="roll_frame"):
        cart_cmd(pose, roll_frame="world")


def test_a_whole_array_in_one_call_equals_row_by_row():
    rng = np.random.default_rng(7)
    n = 10_000  # more than one block of the vectorised solver
    poses = np.column_stack(
        [
            rng.uniform(4, 12, n),
            rng.uniform(-4, 4, n),
            rng.uniform(0, 3, n),
            np.full(n, -90.0),
            rng.uniform(-30, 30, n),
            rng.uniform(0, 1, n),
        ]
    )
    steps = cart_cmd(poses)
    assert steps.shape == (n, 6) and steps.dtype == np.int64
    for i in rng.integers(0, n, 50):
        np.testing.assert_array_equal(steps[i], cart_cmd(poses[i]))
    np.testing.assert_allclose(cart_disp(steps)[:, :3], poses[:, :3], atol=arm.RESOLUTION)


# --- the fast solver against Eqns 10-22 written out plainly -----------------------------


def _reference_solve(poses_deg, roll_frame="arm", elbow="up", hand_length=None):
    """Joint angles and what the checks need, the straightforward way (Eqns 10-22):
    atan2 for the base with a half turn for a point behind it, cos P and sin P,
    atan2 and arccos for the triangle. The library reaches the same angles with
    fewer transcendental calls; this is what it must agree with."""
    x, y, z, pitch, roll, g = np.asarray(poses_deg, dtype=float).T
    p, r = np.radians(pitch), np.radians(roll)
    ll = kinematics.hand_length(g) if hand_length is None else hand_length  # Eqn 22
    rr = np.sqrt(x**2 + y**2)  # Eqn 11
    t1 = np.arctan2(y, x)  # Eqn 12
    behind = np.abs(t1) > np.pi / 2  # the base turns +-90 deg: reach over the top
    t1 = np.where(behind, t1 - np.copysign(np.pi, t1), t1)
    rr = np.where(behind, -rr, rr)
    r0 = rr - ll * np.cos(p)  # Eqn 15
    zw = z - ll * np.sin(p)  # Eqn 16
    z0 = zw - arm.H
    half = np.sqrt(r0**2 + z0**2) / 2  # Eqn 17
    beta = np.arctan2(z0, r0)  # Eqn 18
    alpha = np.arccos(np.minimum(half / arm.L, 1.0))  # Eqn 19
    up = 1.0 if elbow == "up" else -1.0
    t2, t3 = beta + up * alpha, beta - up * alpha  # Eqns 20-21
    if roll_frame == "cartesian":
        r = r - t1  # Eqn 10
    q = np.column_stack([t1, t2, t3, p, r, g])
    return q, {"z": z, "zw": zw, "rr": rr, "r0": r0, "half": half}


def _reference_verdict(q, parts, margin=1e-6):
    """Per pose: +1 accepted, -1 refused, 0 within ``margin`` of a boundary (inches
    or radians), where a rounding error may tip it either way and nothing is
    compared. The workspace and the ranges as the thesis states them."""
    z, zw, rr, r0, half = (parts[k] for k in ("z", "zw", "rr", "r0", "half"))

    def clear(value, lo, hi):
        """+1 inside [lo, hi] by the margin, -1 outside it by the margin, else 0."""
        inside = (value > lo + margin) & (value < hi - margin)
        outside = (value < lo - margin) | (value > hi + margin)
        return np.where(inside, 1, np.where(outside, -1, 0))

    t1, t2, t3, p, r, g = q.T
    ranges = {"base": t1, "shoulder": t2, "elbow bend": t3 - t2, "elbow": t3}
    ranges |= {"pitch": p - t3, "roll": r, "grip": g}
    checks = [clear(v, *arm.JOINT_LIMITS[name][:2]) for name, v in ranges.items()]
    checks += [clear(half, -1.0, arm.L), clear(z, 0, np.inf), clear(zw, 0, np.inf)]
    rb, h = arm.BODY_RADIUS, arm.H
    for radius, height in [(rr, z), (r0, zw)]:
        # In the body: nearer the base axis than its radius and below the shoulder.
        away, above = clear(np.abs(radius), rb, np.inf), clear(height, h, np.inf)
        checks.append(np.maximum(away, above))
    checks = np.array(checks)
    return np.where((checks == -1).any(axis=0), -1, checks.min(axis=0))


def _poses_to_compare(n, seed):
    """Poses all over and around the workspace, and the awkward ones by hand."""
    rng = np.random.default_rng(seed)
    wide = np.column_stack(
        [
            rng.uniform(-8, 18, n),
            rng.uniform(-14, 14, n),
            rng.uniform(-1, 17, n),
            rng.uniform(-240, 100, n),
            rng.uniform(-400, 400, n),
            rng.uniform(-0.2, 3.2, n),
        ]
    )
    # From joint angles inside their ranges, so that most are accepted.
    q = np.array([_joint_vector_in_range(f) for f in rng.uniform(0.001, 0.999, (n, 6))])
    inner = kinematics.forward(q)
    inner[:, 3:5] = np.degrees(inner[:, 3:5])
    by_hand = [
        [-0.0, 5, 3, -90, 0, 0],  # x = -0: not behind the base, theta1 = +90 deg
        [-0.0, -5, 3, -90, 0, 0],
        [0, 0, 12, -90, 0, 1],  # on the base axis, above the shoulder
        [-0.0, 0, 12, -90, 0, 1],
        [-6, 0, 3, -150, 0, 0],  # behind the base on the x axis
        [-6, -0.0, 3, -150, 0, 0],
        [-2, 1e-12, 9, -180, 0, 0],
        [8, 0, 3, -180, 0, 0],  # pitch at +-180 deg: tan(P / 2) is huge
        [8, 0, 3, 180, 0, 0],
        [8, 0, 3, 90, 0, 0],
        [5, 0, 0, -90, 0, 0],  # Cal Pt
    ]
    return np.concatenate([wide, inner, by_hand])


@pytest.mark.parametrize(
    "roll_frame, elbow, hand_length",
    [("arm", "up", None), ("cartesian", "up", None), ("arm", "up", 3.655), ("arm", "down", None)],
)
def test_cart_cmd_agrees_with_the_equations_written_out(roll_frame, elbow, hand_length):
    poses = _poses_to_compare(20_000, seed=11)
    q_ref, parts = _reference_solve(poses, roll_frame, elbow, hand_length)
    verdict = _reference_verdict(q_ref, parts)
    rad = poses.copy()
    rad[:, 3:5] = np.radians(rad[:, 3:5])

    # The angles, wherever the arm reaches. Near full stretch alpha = arccos(b/L)
    # is ill-conditioned (an error e in b/L moves alpha by e / sin alpha), so the
    # last micro-inch before 2L is left to the test of Home below.
    reach = parts["half"] < arm.L * (1 - 1e-6)
    q = kinematics.inverse(rad[reach], elbow=elbow, hand_length=hand_length)
    if roll_frame == "cartesian":
        q[:, 4] -= q[:, 0]  # Eqn 10, as cart_cmd applies it
    np.testing.assert_allclose(q, q_ref[reach], rtol=0, atol=1e-12)

    # The steps of every accepted pose, in one call over several blocks: equal,
    # except where the reference's unrounded step lies within 1e-9 of a half
    # step. Rounding there is a knife edge that an ulp of difference can tip.
    ok = verdict == 1
    if elbow == "down":
        assert not ok.any()  # the elbow cannot bend backwards: nothing to send
    else:
        assert ok.sum() > 9000
    unrounded = joints.angles_to_steps(q_ref[ok])
    knife_edge = (np.abs(unrounded - np.floor(unrounded) - 0.5) < 1e-9).any(axis=1)
    steps = cart_cmd(poses[ok], roll_frame, elbow=elbow, hand_length=hand_length)
    np.testing.assert_array_equal(steps[~knife_edge], np.rint(unrounded[~knife_edge]))

    # Every clearly refused pose is refused, alone and as the first bad row of a batch.
    bad = np.flatnonzero(verdict == -1)
    assert len(bad) > 1000
    for i in bad[:: len(bad) // 200]:
        with pytest.raises(Unreachable):
            cart_cmd(poses[i], roll_frame, elbow=elbow, hand_length=hand_length)
    if ok.any():
        batch = np.concatenate([poses[ok][:9000], poses[bad[:1]], poses[ok][:10]])
        with pytest.raises(Unreachable, match=r"^row 9000: "):
            cart_cmd(batch, roll_frame, elbow=elbow, hand_length=hand_length)


def test_at_full_stretch_the_angles_still_agree_to_rounding():
    # Home puts the wrist exactly 2L from the shoulder, where alpha = arccos(b/L)
    # has an infinite slope: both ways round to the same steps, and the angles
    # agree as far as a rounding error in b/L lets them (sqrt(2e-16) ~ 1.5e-8).
    home = cart_disp([0] * 6)
    near = home + np.array([[0, 0, 0, 0, 0, 0], [-1e-7, 0, 0, 0, 0, 0], [-1e-4, 0, 1e-4, 0, 0, 0]])
    q_ref, _ = _reference_solve(near)
    rad = near.copy()
    rad[:, 3:5] = np.radians(rad[:, 3:5])
    np.testing.assert_allclose(kinematics.inverse(rad), q_ref, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(cart_cmd(near), np.rint(joints.angles_to_steps(q_ref)))


# --- Table A-2 ---------------------------------------------------------------------------

TABLE_A2 = [
    # x, y, z, pitch, roll, grip -> base, shoulder, elbow, R wrist, L wrist, grip
    ([5, 1.5, 0, -90, 0, 0], [327, -477, 1149, 455, 312, 1149]),
    ([5, 2, 0, -90, 0, 0], [428, -482, 1132, 477, 291, 1132]),
    ([5.5, -2, 0, -90, 0, 0], [-393, -491, 1086, 298, 469, 1086]),
]


def test_table_a2_how_close_cart_cmd_comes():
    """The thesis' training rows against cart_cmd, column by column.

    What the gaps say about how the thesis made its table:
    * The wrist columns differ by 2 theta1: the roll was measured in the
      Cartesian frame (R1 = 1), so that frame is used here.
    * The thesis multiplied degrees by Table 4-1's per-degree column (19.64,
      11.55, 4.27) and rounded *down*; cart_cmd uses steps per revolution and
      rounds to the nearest step, hence differences of one step.
    * Shoulder and elbow: all three rows put the wrist 3.655 in above the table,
      where Table 4-2's LL = 3.80 in (or Eqn 22's 3.93 in for a closed hand)
      puts it higher. The hand length the thesis used for this table is not
      stated; with 3.655 in every column agrees within one step, with the
      library's Eqn 22 the shoulder is ~53 steps (2.7 deg) off.
    """
    poses = np.array([p for p, _ in TABLE_A2], dtype=float)
    thesis = np.array([s for _, s in TABLE_A2])

    # The thesis' arithmetic: Table 4-1's per-degree column, rounded down.
    t1, t2, t3, p, r, _ = np.degrees(_angles(poses, "cartesian", hand_length=3.655)).T
    per_degree = np.array([19.64, 19.64, 11.55, 4.27, 4.27])
    motor_angles = np.column_stack([t1, -t2, -t3, -p - r, -p + r])
    thesis_way = np.floor(motor_angles * per_degree)
    np.testing.assert_array_equal(thesis_way, thesis[:, :5])
    np.testing.assert_array_equal(thesis[:, 5], thesis[:, 2])  # grip 0: the hand follows
    fitted = cart_cmd(poses, "cartesian", hand_length=3.655)
    assert np.abs(fitted - thesis).max() <= 1

    ours = cart_cmd(poses, "cartesian")
    gap = ours - thesis
    assert np.abs(gap[:, [0, 3, 4]]).max() <= 1  # base and wrists: rounding only
    assert np.all((-56 <= gap[:, 1]) & (gap[:, 1] <= -50))  # shoulder: the hand length
    assert np.abs(gap[:, [2, 5]]).max() <= 14  # elbow and the grip that follows it


def _angles(poses_deg, roll_frame, hand_length):
    rad = poses_deg.copy()
    rad[:, 3:5] = np.radians(rad[:, 3:5])
    q = kinematics.inverse(rad, hand_length=hand_length)
    if roll_frame == "cartesian":
        q[:, 4] -= q[:, 0]
    return q


# --- Unreachable: never clip ------------------------------------------------------------


@pytest.mark.parametrize(
    "pose, words",
    [
        # the wrist LL(0) = 3.928 in above (20, 0, 0), the shoulder at z = H = 7.68:
        # hypot(20, 3.928 - 7.68) = 20.349 in apart
        (
            [20, 0, 0, -90, 0, 0],
            ["[20, 0, 0, -90, 0, 0]", "out of reach", "be 20.349 in from", "reaches 14 in (2L)"],
        ),
        ([5, 0, -0.5, -90, 0, 0], ["in the table", "z = -0.500"]),
        ([1.0, 0.2, 2, -90, 0, 0], ["into the body", "1.625 in"]),
        ([-5, 0.1, 0, -90, 0, 0], ["shoulder at -79.6 deg", "-35 to 144 deg"]),
        ([2, 0, 17, 0, 0, 0], ["shoulder at 148.9 deg", "-35 to 144 deg"]),
        ([5, 0, 14, 0, 0, 0], ["elbow at 17.6 deg", "-149 to 0 deg", "forearm"]),
        ([12, 0, 6, 60, 0, 0], ["pitch at 123.4 deg", "-90 to 90 deg", "relative to the forearm"]),
        ([8, 0, 1, -150, 0, 0], ["pitch at -99.3 deg"]),
        ([5, 0, 0, -90, 400, 0], ["roll at 400.0 deg", "-360 to 360 deg"]),
        ([5, 0, 0, -90, 0, 3.5], ["grip at 3.5 in", "0 to 3 in"]),
        ([5, 0, 0, -90, 0, -0.1], ["grip at -0.1 in"]),
        ([5.123456, 0.25, -0.5, -90, 0, 0], ["pose [5.1235, 0.25, -0.5, -90, 0, 0] puts"]),
        ([5, float("nan"), 0, -90, 0, 0], ["[5, nan, 0, -90, 0, 0]", "not a finite number"]),
        ([5, 0, float("inf"), -90, 0, 0], ["inf", "not a finite number"]),
    ],
)
def test_unreachable_names_the_point_the_joint_and_the_limit(pose, words):
    with pytest.raises(Unreachable) as err:
        cart_cmd(pose)
    for word in words:
        assert word in str(err.value)
    assert isinstance(err.value, ValueError)


def test_an_array_names_its_first_offending_row():
    # cart_cmd works in blocks of 8192 rows: the row is named, and shown, from the second
    poses = np.tile([8.0, 0, 0, -90, 0, 0], (12000, 1))
    poses[9003] = [5.25, 0, -2, -90, 0, 0]  # in the table, in the second block
    poses[9100] = [30, 0, 0, -90, 0, 0]  # out of reach, later
    with pytest.raises(Unreachable, match=r"^row 9003: pose \[5.25, 0, -2, -90, 0, 0\] puts"):
        cart_cmd(poses)
    poses[17] = [5, 0, 0, -90, 0, 9]
    with pytest.raises(Unreachable, match="^row 17: .*grip"):
        cart_cmd(poses)


def test_wrong_shapes_are_a_clear_error():
    with pytest.raises(ValueError, match=r"6 numbers \[x, y, z, pitch, roll, grip\]"):
        cart_cmd([5, 0, 0])
    with pytest.raises(ValueError, match=r"motor steps must be 6 numbers .*got shape \(3,\)"):
        cart_disp([0, 0, 0])
    with pytest.raises(TypeError, match="motor steps must be numbers"):
        cart_disp(["a", 0, 0, 0, 0, 0])


def test_inverse_refuses_beyond_reach_and_nan():
    with pytest.raises(Unreachable, match="out of reach"):
        kinematics.inverse([30, 0, 0, 0, 0, 0])
    with pytest.raises(Unreachable, match="not a finite number"):
        kinematics.inverse([np.nan, 0, 0, 0, 0, 0])


# --- the arm drawn as points ---------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(fractions)
def test_joint_positions_end_at_forward_kinematics_and_keep_link_lengths(f):
    q = _joint_vector_in_range(f)
    pts = kinematics.joint_positions(q)
    np.testing.assert_allclose(pts[-1], kinematics.forward(q)[:3], atol=1e-12)
    links = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    np.testing.assert_allclose(
        links, [arm.H, arm.L, arm.L, kinematics.hand_length(q[5])], atol=1e-12
    )


# --- import tmlib stays light ---------------------------------------------------------------


def test_import_tmlib_loads_no_heavy_module():
    code = (
        "import sys, tmlib; heavy = {'sympy', 'meshcat', 'ipywidgets', 'skfuzzy', 'serial',"
        " 'matplotlib'}; print(sorted(heavy & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# --- what the smaller arguments do (each once survived a mutation) -------------------------


def test_cart_disp_and_joint_positions_follow_a_fixed_hand_length():
    cal = kinematics.cart_cmd([5, 0, 0, -90, 0, 0])
    # the hand points down: a hand 0.8 in longer than the closed one's puts the finger lower
    longer = kinematics.cart_disp(cal, hand_length=float(kinematics.hand_length(0.0)) + 0.8)
    assert longer[2] == pytest.approx(kinematics.cart_disp(cal)[2] - 0.8, abs=0.005)
    q = joints.steps_to_angles(cal)
    points = kinematics.joint_positions(q, hand_length=5.0)
    assert np.linalg.norm(points[4] - points[3]) == pytest.approx(5.0)  # wrist to finger centre


def test_joint_positions_keeps_a_batch_apart():
    q = np.array([[0, 0, 0, 0, 0, 1.52], [0.5, 0.4, -1.7, -1.57, 0, 0]])
    points = kinematics.joint_positions(q)
    assert points.shape == (2, 5, 3)
    for k in range(2):
        assert np.array_equal(points[k], kinematics.joint_positions(q[k]))


def test_cart_disp_prints_no_negative_zero():
    home = kinematics.cart_disp([0, 0, 0, 0, 0, 0])  # the pitch is -0.5 * 0 / K = -0.0 raw
    assert not np.signbit(home[home == 0]).any()


def test_inverse_names_what_is_wrong_with_the_pose_in_degrees():
    with pytest.raises(Unreachable, match=r"^pose \[20, 0, 0, -90, 30, 0\] is out of reach"):
        kinematics.inverse([20.0, 0, 0, -np.pi / 2, np.pi / 6, 0])
    with pytest.raises(Unreachable, match=r"^pose \[nan, 0, 0, 0, 0, 0\] is not a finite number"):
        kinematics.inverse([np.nan, 0, 0, 0, 0, 0])


def test_named_poses_are_whole_steps_and_take_cart_cmds_options():
    assert kinematics.named_pose_steps("Home").dtype == np.int64
    cal = kinematics.named_pose_steps("Cal Pt")
    assert cal.dtype == np.int64 and np.array_equal(cal, kinematics.cart_cmd([5, 0, 0, -90, 0, 0]))
    shorter = kinematics.named_pose_steps("Cal Pt", hand_length=3.0)
    assert not np.array_equal(shorter, cal)


# --- check_steps: the registers as given ----------------------------------------------------


def test_check_steps_names_registers_of_the_wrong_length():
    with pytest.raises(ValueError, match=r"^motor steps must be 6 numbers .*got shape \(3,\)"):
        kinematics.check_steps([0, 0, 0])


def test_check_steps_names_a_register_that_is_not_a_number_as_it_was_given():
    """The registers are shown as given: the pose they would make is all NaN, which tells
    the student nothing about which register it was."""
    with pytest.raises(Unreachable, match=r"^motor steps \[0, nan, 0, 0, 0, 0\] is not a finite"):
        kinematics.check_steps([0, float("nan"), 0, 0, 0, 0])
    rows = np.zeros((3, 6))
    rows[2, 4] = np.inf
    with pytest.raises(Unreachable, match=r"^row 2: motor steps \[0, 0, 0, 0, inf, 0\] is not"):
        kinematics.check_steps(rows)


def test_check_steps_passes_what_cart_cmd_rounds_on_the_table_top_and_the_bodys_edge():
    """cart_cmd rounds to the nearest step, which can put the finger a few thousandths of
    an inch into the table or the body; check_steps must pass its answers (a check
    without its slack of the arm's resolution refuses some of these)."""
    x = np.linspace(4.0, 12.0, 81)
    on_table = np.column_stack([x, 0.3 * x, 0 * x, np.full_like(x, -90), 0 * x, 0 * x])
    r = arm.BODY_RADIUS + 1e-6  # a micro-inch outside: cart_cmd's own check is exact
    angle = np.linspace(-80, 80, 81) * DEG
    at_body = np.column_stack(
        [
            r * np.cos(angle),
            r * np.sin(angle),
            np.full_like(x, 2),
            np.full_like(x, -90),
            0 * x,
            0 * x,
        ]
    )
    for poses in (on_table, at_body):
        steps = cart_cmd(poses)
        assert (cart_disp(steps)[:, :3] != poses[:, :3]).any()  # the rounding moved some
        kinematics.check_steps(steps)


def test_cart_cmd_names_a_pose_that_is_not_a_number():
    with pytest.raises(Unreachable, match=r"^pose \[5, nan, 0, -90, 0, 0\] is not a finite number"):
        cart_cmd([5, float("nan"), 0, -90, 0, 0])
    poses = np.tile([6.0, 0, 1, -90, 0, 0], (4, 1))
    poses[3, 5] = -np.inf
    with pytest.raises(Unreachable, match=r"^row 3: pose \[6, 0, 1, -90, 0, -inf\] is not"):
        cart_cmd(poses)


def test_the_table_edge_is_the_same_whether_or_not_a_block_is_clearly_fine():
    """cart_cmd's quick look at a block's extremes and its full per-row checks must put the
    table top at the same z (-TABLE_TOLERANCE, inclusive), for the finger centre and for
    the wrist (a level hand: the same z). A row behind the base makes a block's radii
    straddle the body, which sends it through the full checks."""
    behind = [-1.7, 0.3, 5, -150, 0, 0]  # reached over the top, accepted
    for z, ok in [(-arm.TABLE_TOLERANCE, True), (-2 * arm.TABLE_TOLERANCE, False)]:
        for pose in ([6, 0, z, -90, 0, 0], [14, 0, z, 0, 0, 0]):  # hand down, hand level
            for rows in ([pose], [pose, behind]):
                if ok:
                    cart_cmd(rows)
                else:
                    with pytest.raises(Unreachable, match="^row 0: .* in the table"):
                        cart_cmd(rows)


BEHIND = [-1.7, 0.3, 5, -150, 0, 0]  #: reached over the top, accepted
BEHIND_SHORT = [-1.7, 0.3, 7, -165, 0, 0]  #: the same, for a 3 in hand


@pytest.mark.parametrize(
    "edge, inside, hand, behind",
    [
        # the finger centre on the body's surface, the hand pointing in at it
        (
            [1.625, 0, 2, -180, 0, 0],
            [1.625 - 1e-9, 0, 2, -180, 0, 0],
            None,
            BEHIND,
        ),
        # the finger centre at the shoulder's height, nearer the axis than the body's surface
        (
            [1.5, 0, arm.H, -90, 0, 0],
            [1.5, 0, arm.H - 1e-9, -90, 0, 0],
            None,
            BEHIND,
        ),
        # the wrist at the shoulder's height, 1 in from the axis: a level 3 in hand
        ([4.0, 0, arm.H, 0, 0, 0], [4.0, 0, arm.H - 1e-9, 0, 0, 0], 3.0, BEHIND_SHORT),
        # the wrist on the body's surface: a level 3 in hand, its finger 4.625 in out
        (
            [4.625, 0, 7.6, 0, 0, 0],
            [4.625 - 1e-9, 0, 7.6, 0, 0, 0],
            3.0,
            BEHIND_SHORT,
        ),
    ],
)
def test_the_bodys_surface_and_the_shoulders_height_are_outside_the_body_in_both_checks(
    edge, inside, hand, behind
):
    """The body is |r| < BODY_RADIUS below the shoulder (z < H), for the finger centre and
    the wrist: its surface and the shoulder's height are outside, and a nanometre in is
    refused, both in cart_cmd's quick look at a block and in its full per-row checks."""
    assert arm.BODY_RADIUS == 1.625
    for rows in ([edge], [edge, behind]):
        cart_cmd(rows, hand_length=hand)
    for rows in ([inside], [inside, behind]):
        with pytest.raises(Unreachable, match="^row 0: .* into the body"):
            cart_cmd(rows, hand_length=hand)


def test_a_joint_range_forgives_a_nanoradian_of_rounding_and_no_more():
    """within_ranges (and cart_cmd) let a range's end be passed by 1e-9 rad (or in, for the
    grip), for rounding only: exactly that is inside, twice that is outside."""
    q = np.array([0.0, 45 * DEG, -73 * DEG, -163 * DEG, 0.0, 0.5])  # far inside all ranges
    for index, name in [(0, "base"), (4, "roll"), (5, "grip")]:  # ranges of one joint each
        lo, hi, _ = arm.JOINT_LIMITS[name]
        for value, ok in [
            (hi + 1e-9, True),
            (hi + 2e-9, False),
            (lo - 1e-9, True),
            (lo - 2e-9, False),
        ]:
            edge = q.copy()
            edge[index] = value
            assert kinematics.within_ranges(edge) == ok, (name, value)


def test_the_reach_ends_at_2l_and_its_tolerance_inclusive_in_both_checks():
    """A level 3 in hand at the shoulder's height puts the wrist x - 3 in straight out from
    the shoulder: at 2L + REACH_TOLERANCE (the arm straight, every joint at 0) it is
    accepted, the next float out is refused, in a block the quick look vouches for and in
    one it sends through the full checks (a row behind the base)."""
    edge = 2 * arm.L + arm.REACH_TOLERANCE + 3.0
    assert edge - 3.0 == 2 * (arm.L + 0.5 * arm.REACH_TOLERANCE)  # no rounding on the way
    past = np.nextafter(edge, np.inf)
    for rows in ([[edge, 0, arm.H, 0, 0, 0]], [[edge, 0, arm.H, 0, 0, 0], BEHIND_SHORT]):
        assert cart_cmd(rows, hand_length=3.0)[0].tolist() == [0] * 6
    for rows in ([[past, 0, arm.H, 0, 0, 0]], [[past, 0, arm.H, 0, 0, 0], BEHIND_SHORT]):
        with pytest.raises(Unreachable, match="^row 0: .* is out of reach"):
            cart_cmd(rows, hand_length=3.0)


def test_an_elbow_branch_other_than_up_or_down_is_named():
    for call in (kinematics.inverse, cart_cmd):
        with pytest.raises(ValueError, match=r"^elbow must be 'up' or 'down', not 'sideways'$"):
            call([8, 0, 3, -90, 0, 0], elbow="sideways")


def test_a_pose_of_the_wrong_shape_is_named_with_what_is_allowed():
    """One pose or an (N, 6) array: a 3-D stack of poses is refused, not flattened."""
    allowed = r"a pose must be 6 numbers \[x, y, z, pitch, roll, grip\] \(or an \(N, 6\) array\)"
    for call in (cart_cmd, kinematics.inverse):
        with pytest.raises(ValueError, match=rf"^{allowed}, got shape \(3,\)$"):
            call([5, 0, 0])
        with pytest.raises(ValueError, match=rf"^{allowed}, got shape \(2, 2, 6\)$"):
            call(np.tile([8.0, 0, 3, -90, 0, 0], (2, 2, 1)))
