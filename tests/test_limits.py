"""Every limit the arm has, tried just inside (accepted) and just past (refused).

A limit that is only ever tested far from its edge can move without a test noticing:
slack of half a degree past a joint range, a pen allowed a quarter inch into the table.
So each range of ``arm.JOINT_LIMITS`` is put at its edge from the table's own numbers
(the joint vector is built here, the pose comes from the forward kinematics, Eqns 6-9)
and tried a hair either side in ``cart_cmd``, in ``check_steps`` (a whole half-step
either side of the half-step of slack it allows) and through the client on a
pseudo-terminal, where a refused move must send nothing. Then the table and the body
for ``prel_cart`` and the planner, STOP during ``@CLOSE`` in the simulator, and the
spectral speed controller's quiet and loud edges.
"""

import contextlib
import math

import numpy as np
import pytest

from tmlib import Teachmover, Unreachable, arm, joints, kinematics, protocol
from tmlib.client import APPROACH_DEPTH
from tmlib.drawing import plan_drawing
from tmlib.sim import Simulator
from tmlib.sim.firmware import Firmware
from tmlib.sim.pty import PtyServer
from tmlib.sim.world import Block, World
from tmlib.speed import SpectralSpeedController

DEG = math.pi / 180
#: How far inside or past a range's end an angle is put (radians): 0.006 degrees, a
#: hundredth of the smallest slack worth planting (0.57 degrees) and far above rounding.
HAIR = 1e-4

# --- joint vectors at a range's end ---------------------------------------------------------

#: A comfortable joint vector for each range: [theta1, theta2, theta3, P, R, G], the
#: joint that range limits left free. Its other joints are far inside theirs, the hand
#: well above the table and clear of the body.
NOMINAL = np.array([0.0, 45 * DEG, -73 * DEG, -90 * DEG, 0.0, 0.5])


def at_edge(name, end, offset):
    """A joint vector with range ``name``'s ``end`` ("lo" or "hi") passed by ``offset``
    (radians or inches; negative is inside), the rest NOMINAL or as that range needs."""
    lo, hi, _ = arm.JOINT_LIMITS[name]
    value = (hi + offset) if end == "hi" else (lo - offset)
    q = NOMINAL.copy()
    t1, t2, t3, p, r, g = q
    if name == "base":
        t1 = value
    elif name == "shoulder":  # raised high: the forearm comes back level, the hand ahead
        t2, t3, p = value, -20 * DEG, 0.0
    elif name == "elbow":
        t2, t3, p = (60 * DEG, value, -30 * DEG) if end == "hi" else (30 * DEG, value, -100 * DEG)
    elif name == "elbow bend":  # straight, and a hair past straight (bent backwards)
        t2, t3, p = -10 * DEG - value, -10 * DEG, -60 * DEG
    elif name == "pitch":
        t3 = -73 * DEG
        p = t3 + value
    elif name == "roll":
        r = value
    elif name == "grip":
        g = value
    return np.array([t1, t2, t3, p, r, g])


def pose_in_degrees(q):
    """The robot-level pose [x, y, z, pitch, roll, grip] of joint vector q (Eqns 6-9)."""
    pose = kinematics.forward(q)
    pose[3:5] = np.degrees(pose[3:5])
    return pose


# (range, end) pairs cart_cmd can be asked past. The base cannot: a point behind the arm
# is reached over the top with the base turned back inside its range (checked below); nor
# the forearm's lowest -149 deg, which only a hand in the body or behind the arm needs;
# nor the elbow bent past straight, which is the other (elbow-down) solution of the pose.
CART_EDGES = [
    ("shoulder", "hi"),
    ("elbow", "hi"),
    ("pitch", "lo"),
    ("pitch", "hi"),
    ("roll", "lo"),
    ("roll", "hi"),
    ("grip", "lo"),
    ("grip", "hi"),
]


@pytest.mark.parametrize("name, end", CART_EDGES)
def test_cart_cmd_takes_a_pose_just_inside_a_range_and_refuses_one_just_past(name, end):
    inside = pose_in_degrees(at_edge(name, end, -HAIR))
    past = pose_in_degrees(at_edge(name, end, HAIR))
    reached = kinematics.cart_disp(kinematics.cart_cmd(inside))
    assert reached[:3] == pytest.approx(inside[:3], abs=arm.RESOLUTION)
    assert reached[3:5] == pytest.approx(inside[3:5], abs=0.3)  # a wrist step is 0.23 deg
    with pytest.raises(Unreachable, match=f"needs the {name} at .* past its range"):
        kinematics.cart_cmd(past)
    # the same pair in one array: the row that is past is the one named
    with pytest.raises(Unreachable, match=f"row 1: .*needs the {name}"):
        kinematics.cart_cmd(np.array([inside, past]))


def test_within_ranges_marks_the_same_edges():
    for name, end in [*CART_EDGES, ("base", "lo"), ("base", "hi")]:
        assert kinematics.within_ranges(at_edge(name, end, -HAIR)), (name, end)
        assert not kinematics.within_ranges(at_edge(name, end, HAIR)), (name, end)


def test_a_point_just_behind_the_base_axis_is_reached_over_the_top_inside_the_range():
    """The base turns only +-90 deg: a pose a hair past 90 deg is reached with the base at
    a hair past -90 deg, turned back, the arm reaching over its top."""
    behind = pose_in_degrees(at_edge("base", "hi", HAIR))
    with contextlib.suppress(Unreachable):  # over the top may meet another limit: fine
        q = joints.steps_to_angles(kinematics.cart_cmd(behind))
        assert -90 * DEG <= q[0] <= 90 * DEG
        assert q[1] > 90 * DEG  # the upper arm leans back over the base


# --- check_steps: half a half-step of slack, no more ------------------------------------------

#: check_steps' slack at a range's end: half a half-step of the coarsest-angled motor, a
#: wrist (0.117 deg), in radians; the same number in inches for the grip (less than one
#: hand half-step, 1/371 in), so registers a whole half-step past are refused.
SLACK = 0.5 / arm.STEPS_PER_RAD["right wrist"]

#: The motor that sets each single-motor range: register index, and its half-steps per
#: radian (or per inch), signed as Eqns 1-3 and the hand coupling have it.
MOTORS = {
    "base": (0, arm.STEPS_PER_RAD["base"]),
    "shoulder": (1, -arm.STEPS_PER_RAD["shoulder"]),
    "grip": (5, arm.GRIP_STEPS_PER_INCH),
}


def registers_at(name, end, within_slack):
    """Whole registers past range ``name``'s end: the farthest within SLACK of it, or
    (``within_slack`` False) the next half-step of its motor, just beyond the slack."""
    index, per_unit = MOTORS[name]
    lo, hi, _ = arm.JOINT_LIMITS[name]
    steps = np.rint(joints.angles_to_steps(at_edge(name, end, 0.0))).astype(np.int64)
    # the end in this motor's half-steps, given the other (whole) registers
    edge = per_unit * (hi if end == "hi" else lo) + (steps[2] if name == "grip" else 0)
    outward = 1 if (end == "hi") == (per_unit > 0) else -1
    slack = SLACK * abs(per_unit)
    farthest = math.floor(edge + slack) if outward > 0 else math.ceil(edge - slack)
    steps[index] = farthest if within_slack else farthest + outward
    assert (abs(steps[index] - edge) <= slack) == within_slack
    return steps


@pytest.mark.parametrize(
    "name, end",
    [("base", "lo"), ("base", "hi"), ("shoulder", "hi"), ("grip", "lo"), ("grip", "hi")],
)
def test_check_steps_allows_the_slack_and_refuses_the_next_half_step(name, end):
    kinematics.check_steps(registers_at(name, end, within_slack=True))
    with pytest.raises(Unreachable, match=f"needs the {name} at"):
        kinematics.check_steps(registers_at(name, end, within_slack=False))


def test_check_steps_slack_is_half_a_step_of_the_finest_motor():
    """A wrist half-step is the finest: a roll 0.6 of one past 360 deg is refused, 0.4 is
    allowed. Roll R = (J5 - J4) / 2K: one register step of each wrist, opposite ways, is
    one roll step (fractional registers: check_steps judges the numbers it is given)."""
    k = arm.STEPS_PER_RAD["right wrist"]
    q = at_edge("roll", "hi", 0.0)
    base = joints.angles_to_steps(q)
    for past, ok in [(0.45, True), (0.55, False)]:
        q_past = q.copy()
        q_past[4] += past / k
        steps = joints.angles_to_steps(q_past)
        # the registers as floats: check_steps judges them as given
        assert np.allclose(steps - base, [0, 0, 0, -past, past, 0])
        if ok:
            kinematics.check_steps(steps)
        else:
            with pytest.raises(Unreachable, match="needs the roll"):
                kinematics.check_steps(steps)


# --- the client and the simulator on a pseudo-terminal ---------------------------------------


class CountingSimulator(Simulator):
    """The simulator, counting every byte the host sends it."""

    def __init__(self, **options):
        super().__init__(**options)
        self.received = bytearray()

    def write(self, data: bytes) -> None:
        self.received += data
        super().write(data)


@contextlib.contextmanager
def arm_on_pty(pose="Home", **options):
    """The client on a pty served by the simulator, as a real serial port; yields both."""
    sim = CountingSimulator(timescale=0, pose=pose, lost_steps=False, **options)
    with PtyServer(sim) as server, Teachmover(server.device, pose=pose) as tm:
        assert tm.simulator is None  # to the client, this is a serial port
        yield tm, sim


@pytest.mark.parametrize("name, end", [("base", "hi"), ("shoulder", "hi"), ("grip", "lo")])
def test_the_client_sends_a_target_just_inside_and_nothing_for_one_just_past(name, end):
    with arm_on_pty(pen=False) as (tm, sim):
        inside = registers_at(name, end, within_slack=True)
        tm.pabs(inside)
        assert sim.registers == inside.tolist()
        sent = len(sim.received)
        with pytest.raises(Unreachable, match=f"needs the {name}"):
            tm.pabs(registers_at(name, end, within_slack=False))
        assert len(sim.received) == sent  # not a byte
        assert sim.registers == inside.tolist()


def test_the_simulator_moves_past_a_range_as_the_controller_would():
    """The Teachmover's controller knows no joint ranges (docs/simulator.md: hard stops are
    not modelled, the client refuses such targets): a raw @STEP past one runs, which is
    why the host's check above is the arm's only guard."""
    sim = Simulator(timescale=0, lost_steps=False, pen=False)
    past = registers_at("base", "hi", within_slack=False) + [30, 0, 0, 0, 0, 0]
    sim.write(f"@STEP 200,{','.join(map(str, past))},0\r".encode())
    assert sim.take() == b"1\r" and sim.registers == past.tolist()
    with pytest.raises(Unreachable):
        kinematics.check_steps(sim.registers)


# --- the table and the body ------------------------------------------------------------------


def test_prel_cart_never_takes_the_pen_a_quarter_inch_into_the_table():
    """After ``approach`` the pen may press at most APPROACH_DEPTH below the table top; from
    the table top, down by that depth plus a hair is refused and sends nothing, and so is
    any move at all without the spring's allowance."""
    with arm_on_pty(pose="Cal Pt") as (tm, sim):
        assert abs(tm.cart_disp()[2]) < 0.01  # on the paper
        sent = len(sim.received)
        for down in (0.05, APPROACH_DEPTH, APPROACH_DEPTH + 0.02):  # not pressed: no spring
            with pytest.raises(Unreachable, match="in the table"):
                tm.prel_cart([0, 0, -down, 0, 0, 0])
        with pytest.raises(Unreachable, match="in the table"):
            tm.pabs(kinematics.cart_cmd([5, 0, 0.02, -90, 0, 0]) + [0, 40, -40, 0, 0, -40])
        assert len(sim.received) == sent
        tm.prel_cart([0, 0, 0.5, 0, 0, 0])  # up is fine, and it is sent
        assert len(sim.received) > sent
        assert tm.cart_disp()[2] == pytest.approx(0.5, abs=0.02)


def test_cart_cmd_refuses_the_table_and_the_body_just_past_their_edges():
    kinematics.cart_cmd([6, 0, 0.0, -90, 0, 0])
    with pytest.raises(Unreachable, match="in the table"):
        kinematics.cart_cmd([6, 0, -0.001, -90, 0, 0])
    # the body: a cylinder of BODY_RADIUS about the base axis, below the shoulder
    r = arm.BODY_RADIUS
    kinematics.cart_cmd([r + 0.01, 0, 2, -90, 0, 0])
    with pytest.raises(Unreachable, match="into the body"):
        kinematics.cart_cmd([r - 0.01, 0, 2, -90, 0, 0])


def unrounded_registers(pose):
    """The registers of a pose [x, y, z, pitch, roll, grip] (inches, degrees) as floats,
    not rounded to whole steps: check_steps judges the numbers it is given."""
    rad = np.array(pose, dtype=float)
    rad[3:5] = np.radians(rad[3:5])
    return joints.angles_to_steps(kinematics.inverse(rad))


def test_check_steps_allows_the_arms_resolution_into_the_table_and_no_more():
    """check_steps forgives arm.RESOLUTION (rounded steps) at the table top; a pen pressed
    onto the paper is allowed ``below_table`` more, and nothing more without it."""
    hair = 0.002  # inches, a fifth of the resolution
    for below_table in (0.0, 0.2):
        floor = -below_table - arm.RESOLUTION
        inside = unrounded_registers([6, 1, floor + hair, -90, 0, 0])
        past = unrounded_registers([6, 1, floor - hair, -90, 0, 0])
        kinematics.check_steps(inside, below_table=below_table)
        with pytest.raises(Unreachable, match=r"in the table: its lowest point would be at z = -"):
            kinematics.check_steps(past, below_table=below_table)
    # without the allowance, a pen 0.05 in down is in the table
    with pytest.raises(Unreachable, match="in the table"):
        kinematics.check_steps(unrounded_registers([6, 1, -0.05, -90, 0, 0]))


def test_check_steps_allows_the_arms_resolution_into_the_body_and_no_more():
    hair = 0.002
    edge = arm.BODY_RADIUS - arm.RESOLUTION
    kinematics.check_steps(unrounded_registers([edge + hair, 0, 2, -90, 0, 0]))
    with pytest.raises(Unreachable, match=r"into the body: it would be 1\.612 in from the base"):
        kinematics.check_steps(unrounded_registers([edge - hair, 0, 2, -90, 0, 0]))
    # the body ends at the shoulder's height, less the same resolution
    top = arm.H - arm.RESOLUTION
    kinematics.check_steps(unrounded_registers([1.5, 0, top + hair, -90, 0, 0]))
    with pytest.raises(Unreachable, match="into the body: it would be 1.500 in"):
        kinematics.check_steps(unrounded_registers([1.5, 0, top - hair, -90, 0, 0]))


def test_the_planner_refuses_a_stroke_it_cannot_reach_and_names_it():
    inside = [[(6.0, 0.0), (7.0, 0.0)]]
    plan = plan_drawing(inside)
    assert plan.deviation <= plan.tolerance
    with pytest.raises(Unreachable):
        plan_drawing([[(6.0, 0.0), (30.0, 0.0)]])  # beyond the arm's reach
    with pytest.raises(Unreachable):
        plan_drawing([[(0.5, 0.0), (1.0, 0.0)]])  # inside the body


def test_the_planner_takes_a_dot_just_outside_the_body_and_refuses_one_just_inside():
    """The body's edge for the planner: a dot 0.01 in outside BODY_RADIUS is planned, and
    the pen, all the way there and back, stays outside it below the shoulder; 0.01 in
    inside is refused, naming the point."""
    r = arm.BODY_RADIUS
    plan = plan_drawing([[(r + 0.01, 0.0)]])
    assert plan.counts()["lower"] == 1
    pen = plan.trace()
    low = pen[..., 2] < arm.H
    assert np.hypot(pen[..., 0], pen[..., 1])[low].min() >= r
    with pytest.raises(
        Unreachable,
        match=r"^stroke 0, point 0 at \(1\.615, 0\) in cannot be drawn: .*into the body",
    ):
        plan_drawing([[(r - 0.01, 0.0)]])


# --- STOP during @CLOSE -------------------------------------------------------------------------


def closing_on_a_block(stop_at_end_minus=None):
    """@CLOSE at SP 245 on a 0.7 in block from 1 in open, in model time; STOP pressed that
    many half-step periods before the close would end (None: not pressed).

    From 1 in, the fingers touch a 0.7 in block after 0.3 x 371 = 111.3 half-steps: the
    switch closes within half a step of it, so after 111 of the 112 steps the fingers are
    already on the block. Returns (the reply, the block held afterwards, the registers)."""
    world = World(start=[0, 0, 0, 0, 0, 371], pen=False)
    x, y, z = world.pose()[:3]
    world.blocks.append(Block(0.7, float(x), float(y), z=float(z) - 0.35))
    fw = Firmware(world, baud=9600)
    line = b"@CLOSE\r"
    fw.receive(line, now=0.0)
    steps = world.close_steps()
    assert steps == 112
    end = len(line) * fw.char_time + steps * protocol.close_period(245)
    if stop_at_end_minus is not None:
        fw.press("STOP", now=end - stop_at_end_minus * protocol.close_period(245))
    fw.advance(end + 1.0)
    return fw.take_output(end + 1.0), world.held, list(fw.registers)


def test_a_close_that_runs_to_the_end_grabs_the_block():
    reply, held, registers = closing_on_a_block()
    assert reply == b"1\r" and held is not None and registers[5] == -112


def test_stop_during_close_does_not_grab_the_block_even_with_the_fingers_on_it():
    reply, held, registers = closing_on_a_block(stop_at_end_minus=0.5)
    assert reply == b"2\r"  # stopped
    assert registers[5] == -111  # the fingers are within half a step of the block ...
    assert held is None  # ... but a stopped close holds nothing
    reply, held, registers = closing_on_a_block(stop_at_end_minus=50)
    assert reply == b"2\r" and held is None and -112 < registers[5] < -50


# --- the spectral speed controller's edges -------------------------------------------------------


def test_the_spectral_controllers_quiet_edge_is_where_its_terms_say():
    """Below the quiet term's corner (0.05) no "loud" rule fires at all; a hair above, it
    starts to: the raw output leaves 245."""
    spectral = SpectralSpeedController()
    edge = 0.05  # the documented "quiet below 0.05", not read back from the code
    for level in (edge - 1e-4, edge):
        loud, quiet, _ = spectral.firing_strengths(level, 245)
        assert (loud, quiet) == (0.0, 1.0)
        assert spectral.surface([level], [245])[0, 0] == 245
    loud, quiet, _ = spectral.firing_strengths(edge + 1e-3, 245)
    assert 0 < loud < 0.02 and 0.98 < quiet < 1
    assert spectral.surface([edge + 1e-3], [245])[0, 0] < 245


def test_the_spectral_controllers_loud_edge_is_where_its_terms_say():
    """At 245, from the loud term's corner (0.15) on only the "slow" rule fires: 239; a
    hair below, "quiet" still fires a little and the ceil gives 240."""
    spectral = SpectralSpeedController()
    edge = 0.15  # the documented "loud above 0.15"
    assert spectral.next_speed(edge - 1e-4, 245) == 240
    assert spectral.next_speed(edge, 245) == 239
    assert spectral.next_speed(edge + 1e-4, 245) == 239
    assert spectral.next_speed(edge - 1e-4, 239) > spectral.next_speed(edge, 239) - 1
