"""The client against the simulated arm through a real pseudo-terminal and real pyserial."""

import contextlib
import math
import os
import re
import subprocess
import sys
import threading
import time
import tty

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmlib import Teachmover, kinematics, protocol
from tmlib.client import (
    ApproachFailed,
    BadReply,
    PortError,
    ReplyTimeout,
    Stopped,
    TeachmoverError,
    Unreachable,
)
from tmlib.sim import Simulator
from tmlib.sim.pty import PtyServer
from tmlib.sim.world import PEN_SWITCH_TRAVEL, TOUCH_INPUT

CHAR = 10 / 9600


@contextlib.contextmanager
def arm_on_pty(pose="Home", timescale=0.0, **options):
    """A Teachmover client on the device of a pty served by a simulator; yields both."""
    sim = Simulator(timescale=timescale, pose=pose, **options)
    with PtyServer(sim) as server, Teachmover(server.device, pose=pose) as arm:
        assert arm.simulator is None  # to the client, a pty is a real serial port
        yield arm, sim


def bytes_received(sim):
    return sim.firmware._rx_free  # when the last character from the host arrived


# --- every command ---------------------------------------------------------------------


def test_every_command_and_reply():
    with arm_on_pty(pen=False, lost_steps=False) as (arm, sim):
        assert arm.read().registers == (0,) * 6
        arm.step([10, -20, 30, 0, 0, 40], speed=200, out=3)
        assert arm.registers == (10, -20, 30, 0, 0, 40) == tuple(sim.registers)
        assert sim.firmware.outputs == 3
        arm.step([-10, 20, -30, 0, 0, 331])
        assert arm.read().registers == (0, 0, 0, 0, 0, 371)
        arm.prel([0, 0, 100, 0, 0, 0])  # the elbow key: the hand motor follows (Eqn 5)
        assert arm.read().registers == (0, 0, 100, 0, 0, 471)
        assert arm.cart_disp()[5] == pytest.approx(1.0)  # the opening stays
        arm.prel([0, 0, -100, 10, -10, 0])  # back; pitch 10 and roll -10 key half-steps
        assert arm.read().registers == (0, 0, 0, 0, 20, 371)
        arm.step([0, 0, 0, 0, -20, 0])
        assert arm.cart_disp()[5] == pytest.approx(1.0)
        arm.close_hand()
        assert arm.registers == (0,) * 6 and arm.read().inputs.closed(0)
        arm.pabs(kinematics.cart_cmd([5, 0, 0, -90, 0, 0]))
        assert arm.cart_disp() == pytest.approx([5, 0, 0, -90, 0, 0], abs=0.01)
        arm.prel_cart([1, 2, 3, 0, 0, 0.5])
        assert arm.cart_disp() == pytest.approx([6, 2, 3, -90, 0, 0.5], abs=0.01)
        arm.reset("Cal Pt--")  # says: the arm stands at Cal Pt-- (it does not: it is where it is)
        assert arm.read().registers == (0,) * 6 and arm.pose == "Cal Pt--"
        assert arm.cart_disp() == pytest.approx([2, 0, 3, -90, 0, 0], abs=0.01)
        arm.reset("Home")
        arm.delay(2)
        assert sim.firmware.delay == 2
        arm.delay(0)
        arm.set_recognition("Q")
        assert arm.read().registers == (0,) * 6 and sim.firmware.rc == b"Q"
        assert arm.recognition_char == "Q" and arm.rc == "Q"  # rc: the old name, one release
        arm.set_recognition("@")


def test_set_pendant_returns_when_rec_is_pressed():
    with arm_on_pty(pen=False) as (arm, sim):

        def teach():
            while not sim.firmware.pendant:
                time.sleep(0.01)
            sim.jog(1, -100)
            sim.press("REC")

        helper = threading.Thread(target=teach)
        helper.start()
        arm.set_pendant(speed=100, timeout=10)
        helper.join()
        assert arm.registers == (0, -100, 0, 0, 0, 0)


def test_stored_program():
    with arm_on_pty(pen=False, lost_steps=False) as (arm, sim):
        a = kinematics.cart_cmd([5, 0, 2, -90, 0, 1])
        b = kinematics.cart_cmd([6, 1, 1, -90, 0, 1])
        arm.qwrite(0, a, speed=220)
        arm.qwrite(1, b, speed=200)
        assert arm.qdump() == [(0, 1, 220, list(a)), (1, 1, 200, list(b))]
        assert arm.steps.tolist() == [0] * 6  # writing a program moves nothing
        arm.run_program()
        assert np.array_equal(arm.steps, b) and sim.registers == list(b)
        with pytest.raises(Unreachable, match="base"):
            arm.qwrite(2, [3000, 0, 0, 0, 0, 0])


def test_default_port_is_the_simulator():
    with Teachmover() as arm:
        assert arm.port_name == "teachmover://sim"
        assert isinstance(arm.simulator, Simulator) and arm.simulator.timescale == 1
        assert arm.read().registers == (0,) * 6
        port = arm._port
    assert not port.is_open  # the context manager closed it


# --- timing ----------------------------------------------------------------------------


def test_read_round_trip_takes_the_wire_time():
    with arm_on_pty(timescale=1.0) as (arm, sim):
        wire = protocol.wire_time(6 + 2 + len("0,0,0,0,0,0,254\r"))
        for _ in range(5):
            t = time.perf_counter()
            arm.read()
            elapsed = time.perf_counter() - t
            # the simulator's clock: the reply's last byte arrived one wire time after the
            # line's first character went out; the client cannot have had it sooner
            sent = bytes_received(sim) - 6 * CHAR
            assert sim.firmware.quiet_time() - sent == pytest.approx(wire, abs=CHAR / 10)
            assert elapsed >= wire * 0.999


def test_move_takes_the_speed_models_time():
    with arm_on_pty(timescale=1.0, pen=False) as (arm, sim):
        line = protocol.step_cmd(200, [150, 0, 0, 0, 0, 60])
        expected = protocol.wire_time(len(line) + 2) + protocol.move_time(200, [150])
        t = time.perf_counter()
        arm.step([150, 0, 0, 0, 0, 60], speed=200)
        elapsed = time.perf_counter() - t
        sent = bytes_received(sim) - len(line) * CHAR  # the line's first character went out
        assert sim.firmware.quiet_time() - sent == pytest.approx(expected, abs=CHAR / 10)
        assert elapsed >= expected * 0.999


def test_stop_in_the_middle_of_a_move():
    with arm_on_pty(timescale=1.0, pen=False) as (arm, sim):
        end = []

        def press_stop_once_moving():
            while not sim.busy:  # the event: the move has begun
                time.sleep(0.005)
            end.append(sim.firmware._job.motion.end)
            sim.press("STOP")

        helper = threading.Thread(target=press_stop_once_moving)
        helper.start()
        with pytest.raises(Stopped, match=r"'@STEP 200,600,-300,0,0,0,0' was stopped") as stop:
            arm.step([600, -300, 0, 0, 0, 0], speed=200)  # 2.55 s
        helper.join()
        k = stop.value.registers
        assert k == arm.registers == tuple(sim.registers)  # re-read: the client agrees
        assert 0 <= k[0] < 600  # it ended where STOP caught it, not at the target
        assert sim.model_time < end[0]  # the reply came before the move would have ended
        assert abs(2 * k[1] + k[0]) <= 2  # coordinated: the shoulder is as far along as the base
        assert arm.read().inputs.key_name == "STOP"
        arm.step([-k[0], -k[1], 0, 0, 0, 0])  # and it can carry on from there
        assert arm.registers == (0,) * 6


# --- the thesis' functions in the physical world -------------------------------------------


def test_grip_measures_a_block():
    with arm_on_pty(pose="Cal Pt", pen=False, lost_steps=False) as (arm, sim):
        arm.prel_cart([0, 0, 0.5, 0, 0, 2.5])
        block = sim.place_block(1.125, 5, 0)
        width = arm.grip()
        assert width == pytest.approx(1.125, abs=1 / 371)
        assert sim.world.held is block
        assert arm.registers[5] - arm.registers[2] == round(width * 371) - 32  # squeezed
        assert arm.cart_disp()[5] == pytest.approx(width)  # the squeeze is not a position
        arm.prel_cart([0, 3, 1, 0, 0, 0])  # carry it, still squeezed
        assert block.y == pytest.approx(3, abs=0.01) and sim.world.held is block
        arm.prel_cart([0, 0, -1, 0, 0, 0.5])  # put it down and let go
        assert sim.world.held is None and block.z == 0.0


def test_grip_with_nothing_in_the_hand():
    with arm_on_pty(pose="Cal Pt", pen=False) as (arm, sim):
        arm.prel_cart([0, 0, 1, 0, 0, 1])
        assert arm.grip() == pytest.approx(0.0, abs=1 / 371)
        arm.prel_cart([0, 0, 1, 0, 0, 0])  # the squeezed hand still moves
        arm.prel_cart([0, 0, 0, 0, 0, 1])  # and opens an inch from where the fingers touch
        assert arm.cart_disp()[5] == pytest.approx(1.0)
        assert sim.world.motor_opening() == pytest.approx(1.0)


def test_approach_finds_the_table():
    with arm_on_pty(pose="Cal Pt", lost_steps=False) as (arm, sim):
        arm.prel_cart([0.5, 0.5, 0.6, 0, 0, 0])
        assert not sim.world.touching()
        pose = arm.approach()
        z = sim.world.pen_z()
        assert -PEN_SWITCH_TRAVEL < z <= 0.011  # the tip on the paper, switch just open
        assert pose[2] == pytest.approx(z, abs=0.005)
        assert not arm.read().inputs.closed(TOUCH_INPUT)
        # start pressed into the paper: it rises first, then finds it again
        arm.prel_cart([0.5, 0, 0, 0, 0, 0])
        arm._cart_move([0, 0, -0.15, 0, 0, 0], below_table=0.25)
        assert arm.touching()
        arm.approach(step=0.03)
        assert -PEN_SWITCH_TRAVEL < sim.world.pen_z() <= 0.011
        assert len(sim.ink) >= 1  # and it drew on the way


def test_approach_without_a_pen_fails_clearly():
    with arm_on_pty(pose="Cal Pt", pen=False) as (arm, sim):
        arm.prel_cart([0, 0, 0.2, 0, 0, 0])
        with pytest.raises(ApproachFailed, match="without closing its touch sensor"):
            arm.approach(step=0.05)
        assert arm.cart_disp()[2] >= -0.26


def test_lost_steps_at_too_high_a_speed():
    for speed, drifts in ((240, False), (245, True)):
        with arm_on_pty(pose="Cal Pt--", pen=False, seed=11) as (arm, sim):
            arm.speed = speed
            for _ in range(3):
                arm.prel_cart([4, 3, 0, 0, 0, 0])
                arm.prel_cart([-4, -3, 0, 0, 0, 0])
            assert arm.cart_disp() == pytest.approx([2, 0, 3, -90, 0, 0], abs=0.02)
            truth = sim.world.pose()
            drift = np.abs(truth[:3] - arm.cart_disp()[:3]).max()
            assert (drift > 0.02) == drifts, drift
            assert np.any(sim.true_steps != arm.steps) == drifts


# --- errors ------------------------------------------------------------------------------


def test_a_readdressed_arm_stays_silent_and_the_client_says_so():
    with arm_on_pty() as (arm, sim):
        arm.timeout = 0.3
        sim.firmware.rc = b"B"  # the arm was re-addressed behind the client's back
        with pytest.raises(ReplyTimeout, match=r"no reply to '@READ' on /dev/") as e:
            arm.read()  # a chained arm does not answer another arm's lines
        assert e.value.command == "@READ" and isinstance(e.value, TeachmoverError)
        assert not arm.position_known
        arm.recognition_char = "B"
        arm.step([10, 0, 0, 0, 0, 0])  # re-reads first, then moves
        assert arm.position_known and tuple(sim.registers) == arm.registers == (10, 0, 0, 0, 0, 0)


def test_silent_port_times_out_naming_command_and_port():
    master, slave = os.openpty()
    try:
        device = os.ttyname(slave)
        t = time.perf_counter()
        with pytest.raises(ReplyTimeout, match=re.escape(f"no reply to '@READ' on {device}")):
            Teachmover(device, timeout=0.3)
        assert 0.3 <= time.perf_counter() - t < 2
    finally:
        os.close(master)
        os.close(slave)


def test_missing_port_is_a_clear_error():
    with pytest.raises(PortError, match="cannot open /dev/ttyTEACHMOVER9: .*list_ports"):
        Teachmover("/dev/ttyTEACHMOVER9")
    with pytest.raises(PortError, match="unknown option 'speed'"):
        Teachmover("teachmover://sim?speed=3")


def test_tmlib_and_protocol_import_without_pyserial():
    code = "import sys, tmlib, tmlib.protocol; print('serial' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_garbled_reply():
    master, slave = os.openpty()
    tty.setraw(slave)

    def answer():
        os.read(master, 100)
        os.write(master, b"OK\r")

    helper = threading.Thread(target=answer)
    helper.start()
    try:
        with pytest.raises(BadReply, match=r"a status reply is 0, 1 or 2, got 'OK'.*'@READ'"):
            Teachmover(os.ttyname(slave), timeout=1)
    finally:
        helper.join()
        os.close(master)
        os.close(slave)


def test_bad_targets_are_refused_before_any_byte_is_sent():
    with arm_on_pty(pose="Cal Pt") as (arm, sim):
        sent = bytes_received(sim)
        with pytest.raises(Unreachable, match="needs the base at 101.8 deg, past its range"):
            arm.prel([2000, 0, 0, 0, 0, 0])
        with pytest.raises(Unreachable, match="puts the hand in the table"):
            arm.prel_cart([0, 0, -1, 0, 0, 0])
        with pytest.raises(Unreachable, match="out of reach"):
            arm.prel_cart([20, 0, 0, 0, 0, 0])
        with pytest.raises(Unreachable, match="grip"):
            arm.pabs(kinematics.named_pose_steps("Cal Pt--") + [0, 0, 0, 0, 0, -50])
        with pytest.raises(protocol.ProtocolError, match="must be an integer"):
            arm.prel([0.5, 0, 0, 0, 0, 0])
        with pytest.raises(protocol.ProtocolError, match="between 0 and 245"):
            arm.step([1, 0, 0, 0, 0, 0], speed=250)
        with pytest.raises(protocol.ProtocolError, match="between 0 and 245, got 246"):
            arm.step([1, 0, 0, 0, 0, 0], speed=246)  # just past the fastest speed
        with pytest.raises(protocol.ProtocolError, match=r"p\[0\] \(base\) must be between"):
            arm.pabs([32768, 0, 0, 0, 0, 0])  # past the 16-bit registers
        with pytest.raises(protocol.ProtocolError, match="between 0 and 245"):
            arm.speed = 300
        with pytest.raises(ValueError, match="6 finite numbers"):
            arm.prel_cart([0, 0, math.nan, 0, 0, 0])
        with pytest.raises(ValueError, match="unknown pose"):
            arm.reset("Kitchen")
        assert bytes_received(sim) == sent  # not one character reached the arm
        assert arm.registers == (0,) * 6
        for sp in (0, 245):  # just inside: taken
            arm.step([0, 0, 0, 0, 0, 10], speed=sp)
            arm.step([0, 0, 0, 0, 0, -10], speed=sp)
        assert bytes_received(sim) > sent


# --- the range check the client shares with the kinematics ---------------------------------


@settings(max_examples=1000, deadline=None)
@given(
    st.floats(2.5, 14),
    st.floats(-80, 80),
    st.floats(0, 8),
    st.floats(-90, 0),
    st.floats(-180, 180),
    st.floats(0, 3),
)
def test_check_steps_accepts_what_cart_cmd_gives(r, phi, z, pitch, roll, grip):
    pose = [r * math.cos(math.radians(phi)), r * math.sin(math.radians(phi)), z, pitch, roll, grip]
    try:
        steps = kinematics.cart_cmd(pose)
    except Unreachable:
        return
    kinematics.check_steps(steps)


@pytest.mark.parametrize(
    "delta, joint",
    [
        ([1900, 0, 0, 0, 0, 0], "base"),
        ([0, -2300, -2300, 0, 0, -2300], "shoulder"),
        ([0, 0, 0, 0, 0, 1200], "grip"),
        ([0, 0, 0, 1700, -1700, 0], "roll"),
    ],
)
def test_check_steps_names_the_joint(delta, joint):
    home = kinematics.named_pose_steps("Cal Pt--")
    with pytest.raises(Unreachable, match=f"needs the {joint} at"):
        kinematics.check_steps(home + delta)


# --- the worked example -------------------------------------------------------------------


def test_block_stacking_example_stacks_largest_first(capsys):
    from tmlib.examples import block_stacking

    port = "teachmover://sim?timescale=0&pen=0&pose=Cal+Pt--&seed=1"
    widths = block_stacking.main([port])
    assert widths == pytest.approx(block_stacking.SIM_WIDTHS, abs=1 / 371)
    out = capsys.readouterr().out
    assert "measured widths (mm): [25.4 38.1 31.7]" in out
    # all three on the place of the largest, each on the one bigger than itself
    assert "block 1.50 in at (8.00, 0.00), bottom 0.00 in" in out
    assert "block 1.25 in at (8.00, 0.00), bottom 1.50 in" in out
    assert "block 1.00 in at (8.00, 0.00), bottom 2.75 in" in out


def test_replies_nobody_asked_for_are_dropped_before_the_next_command():
    with Teachmover("teachmover://sim?timescale=0&pen=0") as arm:
        arm.simulator.write(b"@STEP 200,30,0,0,0,0,0\r@READ\r")  # another program on the line
        arm.step([10, 0, 0, 0, 0, 0])  # stray replies waiting: settle, re-read, then move
        assert arm.registers == (40, 0, 0, 0, 0, 0) == tuple(arm.simulator.registers)
        assert [reply for _, reply in arm.late_replies] == ["1", "1", "30,0,0,0,0,0,254"]
        assert arm.position_known


# --- the pose of a simulator URL is the client's ---------------------------------------------


def test_a_simulator_urls_pose_is_the_clients():
    with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--") as arm:
        assert arm.pose == "Cal Pt--" and arm.registers == (0,) * 6
        assert np.allclose(arm.cart_disp(), kinematics.cart_disp(arm.simulator.true_steps))
        assert np.allclose(arm.cart_disp()[:3], [2, 0, 3], atol=0.01)
    with Teachmover("teachmover://sim?timescale=0&pose=Cal%20Pt", pose="Cal Pt") as arm:
        assert arm.pose == "Cal Pt"  # given twice, the same: still fine
    with Teachmover("teachmover://sim?timescale=0") as arm:
        assert arm.pose == "Home"


def test_a_pose_that_disagrees_with_the_url_is_refused_before_the_port_opens():
    url = "teachmover://sim?timescale=0&pose=Cal+Pt"
    with pytest.raises(ValueError) as caught:
        Teachmover(url, pose="Cal Pt--")
    assert str(caught.value) == (
        f"pose='Cal Pt--', but the port {url} stands the simulated arm at 'Cal Pt': "
        "give the pose once, in the URL"
    )
    with pytest.raises(ValueError, match="pose='Cal Pt', .* at 'Home'"):
        Teachmover("teachmover://sim?timescale=0", pose="Cal Pt")  # no pose: Home


def test_a_reopened_simulator_stands_where_its_url_says_again():
    with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        arm.reset("Home")  # told, wrongly, that it stands at Home now
        arm.reopen()  # the simulated arm starts afresh, at the URL's Cal Pt
        assert arm.pose == "Cal Pt"
        assert np.allclose(arm.cart_disp()[:3], [5, 0, 0], atol=0.01)


def test_a_pose_on_a_real_port_is_still_the_clients():
    with arm_on_pty(pose="Cal Pt") as (arm, sim):
        assert arm.pose == "Cal Pt" and np.allclose(arm.cart_disp()[:3], [5, 0, 0], atol=0.01)


# --- the seam: STOP from the host, a simulator reopened ---------------------------------------


def test_stop_is_pressed_from_the_host_only_on_a_simulated_arm():
    with Teachmover("teachmover://sim?timescale=0") as arm:
        assert arm.press_stop() is True
        assert arm.read().inputs.key_name == "STOP"  # the arm saw its STOP key
    with arm_on_pty() as (arm, sim):  # a real port: only the arm's own key stops it
        sent = bytes_received(sim)
        assert arm.press_stop() is False
        assert bytes_received(sim) == sent and arm.read().inputs.key_name != "STOP"


def test_a_reopened_simulator_is_the_clients_new_simulator():
    with Teachmover("teachmover://sim?timescale=0") as arm:
        old = arm.simulator
        arm.step([100, 0, 0, 0, 0, 0])
        arm.reopen()  # a power cycle: a fresh simulated arm, and the client talks to it
        assert arm.simulator is not None and arm.simulator is not old
        assert arm.simulator.registers == [0] * 6 and arm.registers == (0,) * 6
        assert arm.teach_control and arm.press_stop()
        assert arm.read().inputs.key_name == "STOP"


def test_a_roll_in_the_tables_frame_off_the_x_axis_with_the_pen_up_and_pressed():
    # off the x axis the arm's roll and the table's (cartesian) roll differ by the base
    # angle (Eqn 10); a move asked in the table's frame must come out in it, also with the
    # pen pressed onto the paper, where the client solves the pose itself
    with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        arm.prel_cart([0, 3, 1, 0, 0, 0])
        x, y = arm.cart_disp()[:2]
        base = math.degrees(math.atan2(y, x))
        assert arm.cart_disp("cartesian")[4] - arm.cart_disp()[4] == pytest.approx(base, abs=0.3)
        for d in ([0, 0, 0, 0, 20, 0], [0, 0, -0.9, 0, 0, 0]):
            before = arm.cart_disp("cartesian")
            arm.prel_cart(d, roll_frame="cartesian")
            assert arm.cart_disp("cartesian") == pytest.approx(before + d, abs=0.3)
        arm.approach()
        assert arm.cart_disp()[2] < 0  # pressed: below the table top
        before = arm.cart_disp("cartesian")
        d = [0, 1, 0, 0, -20, 0]
        arm.prel_cart(d, roll_frame="cartesian")
        assert arm.cart_disp("cartesian") == pytest.approx(before + d, abs=0.3)


# --- @CLOSE's reply deadline: the hand's travel at the speed asked ------------------------


def test_a_close_at_the_slowest_speed_from_wide_open_is_waited_for():
    # at SP 1 the hand takes 31.6 s of arm time to shut from 3 in open, far past the 0.5 s
    # slack and past what SP 245 would take (4.5 s): the deadline follows the speed asked.
    # The simulator runs 10 times faster than the wall clock (3.2 s), and the client's
    # allowance (10 s wall) scales with it
    with Teachmover("teachmover://sim?timescale=0.1&pen=0", timeout=0.5) as arm:
        arm.prel([0, 0, 0, 0, 0, 1113])  # 3 in open: the grip's whole range
        start = arm.simulator.model_time
        arm.close_hand(speed=1)
        took = arm.simulator.model_time - start
        assert took >= 1113 * protocol.close_period(1)  # it really was that slow
        assert arm.registers == (0,) * 6 and arm.position_known


def test_a_silent_close_waits_for_the_hands_opening_and_whole_travel_then_gives_up():
    # the hand stands 1 in open with the elbow bent (the opening is K6 - K3, Eqn 22);
    # the arm never answers: the client waits for closing that inch and 3 in more (the
    # registers may be wrong) at the speed of @CLOSE, 1.5 times, plus its slack, and then
    # says how long it waited, in the simulator's time scale
    scale, slack = 0.2, 0.1
    with Teachmover(f"teachmover://sim?timescale={scale}&pen=0", timeout=slack) as arm:
        arm.prel([0, 0, 600, 0, 0, 0])  # the elbow key: the hand motor turns with it
        arm.step([0, 0, 0, 0, 0, 371])
        assert arm.registers == (0, 0, 600, 0, 0, 971) and arm.cart_disp()[5] == 1.0
        arm.simulator.firmware.rc = b"B"  # re-addressed: it answers nothing from now on
        model = (371 + 3 * 371) * protocol.close_period(245) + protocol.wire_time(7 + 2)
        allowed = slack + 1.5 * model * scale  # 1.88 s
        caught = []

        def close():
            t = time.monotonic()
            with pytest.raises(ReplyTimeout) as e:
                arm.close_hand()
            caught.append((e.value, time.monotonic() - t))

        helper = threading.Thread(target=close, daemon=True)
        helper.start()
        helper.join(10 * allowed)  # bounded: a close that is never answered gives up
        assert not helper.is_alive(), "a close the arm never answered was waited for > 18 s"
        error, waited = caught[0]
        said = float(re.search(r"'@CLOSE' on .* within (\d+\.\d) s", str(error)).group(1))
        assert said == pytest.approx(allowed, abs=0.05)  # the message rounds to 0.1 s
        assert waited >= allowed
        assert not arm.position_known


# --- a gripped block: squeezed harder, then let go ------------------------------------------


def test_a_gripped_block_squeezed_harder_then_let_go_by_dgrip():
    # while the hand squeezes a block (32 half-steps past the switch), a dgrip is counted
    # from where the client says the fingers are (the block's width): -0.1 in turns the
    # hand motor 0.1 in further closed, the squeeze kept; +0.5 in then opens the hand to
    # 0.5 in wider than that, the squeeze gone with the block
    with arm_on_pty(pose="Cal Pt", pen=False, lost_steps=False) as (arm, sim):
        arm.prel_cart([0, 0, 0.5, 0, 0, 2.5])
        block = sim.place_block(1.125, 5, 0)
        width = arm.grip()
        opening = arm.registers[5] - arm.registers[2]
        arm.prel_cart([0, 0, 0, 0, 0, -0.1])
        assert arm.registers[5] - arm.registers[2] == pytest.approx(opening - 37, abs=1)
        assert tuple(sim.registers) == arm.registers and sim.world.held is block
        assert arm.cart_disp()[5] == pytest.approx(width - 0.1, abs=1 / 371)
        arm.prel_cart([0, 0, -0.5, 0, 0, 0.5])  # put it down and let go
        assert sim.world.held is None and block.z == 0.0
        assert arm.cart_disp()[5] == pytest.approx(width - 0.1 + 0.5, abs=1 / 371)
        assert sim.world.motor_opening() == pytest.approx(width + 0.4, abs=1 / 371)


def test_a_pen_pressed_onto_the_paper_draws_a_long_line_split_along_it():
    # after approach the pen is pressed 0.03 in into its spring; a 6 in line along the
    # table dips 0.66 in as one @STEP, so it is split along the straight line, every
    # piece at the pen's depth (which only the spring allows): drawn, not refused
    with arm_on_pty(pose="Cal Pt", lost_steps=False) as (arm, sim):
        arm.prel_cart([-1, 0, 0.5, 0, 0, 0])
        start = arm.approach()
        assert -PEN_SWITCH_TRAVEL < start[2] < 0  # pressed: below the table top
        n = len(sim.ink)
        arm.prel_cart([6, 0, 0, 0, 0, 0])
        assert arm.cart_disp() == pytest.approx(start + [6, 0, 0, 0, 0, 0], abs=0.01)
        assert -PEN_SWITCH_TRAVEL < sim.world.pen_z() < 0  # still on the paper
        drawn = np.vstack(list(sim.ink)[n - 1 :])  # the stroke on from where it stood
        assert drawn[:, 0].max() == pytest.approx(start[0] + 6, abs=0.01)
        assert np.abs(drawn[:, 1]).max() < 0.01  # along the line, no detour
