"""Fault injection: the client against a scripted fake arm on a real pseudo-terminal.

Each scenario asserts that no call hangs past its deadline, the exception's type
and message, the client's idea of the position against the arm's true
registers, and what the client sent afterwards (the fake logs every byte).
"""

import contextlib
import re
import time

import pytest

from tests.fake_arm import FakeArm
from tmlib import Teachmover, kinematics, paths, protocol
from tmlib.errors import (
    ApproachFailed,
    BadReply,
    CommandRefused,
    PortError,
    ReplyTimeout,
    Stopped,
    TeachmoverError,
    Unreachable,
)

TIMEOUT = 0.3  # the client's slack: small, so that faults cost little time
BOUND = 3.0  # wall seconds no call may take here (every deadline is far below it)


@contextlib.contextmanager
def rig(timeout=TIMEOUT, **options):
    """A fake arm and a client on its device; yields both."""
    with FakeArm(**options) as fake:
        arm = Teachmover(fake.device, timeout=timeout, pose="Cal Pt")
        try:
            yield arm, fake
        finally:
            arm.close()


@contextlib.contextmanager
def within(seconds=BOUND):
    """The block must return (or raise) within ``seconds``: no call hangs."""
    t = time.monotonic()
    yield
    assert time.monotonic() - t < seconds


def step_line(delta, sp=240):
    return protocol.step_cmd(sp, delta).rstrip("\r")


def agrees(arm, fake):
    """The client's registers are the arm's, and it says the position is known."""
    return arm.position_known and list(arm.registers) == fake.registers


CAL = kinematics.named_pose_steps("Cal Pt")
UP = CAL + kinematics.cart_cmd([5, 0, 2, -90, 0, 0]) - CAL  # 2 in above Cal Pt
LIFT = [int(v) for v in kinematics.cart_cmd([5, 0, 2, -90, 0, 0]) - CAL]


# --- timing: the deadline grows with the move --------------------------------------------


def test_a_move_longer_than_the_timeout_succeeds():
    # 300 half-steps at SP 245 take 0.6 s, twice the slack: the deadline must allow for it
    with rig(pace=1.0) as (arm, fake):
        n = len(fake.lines)
        with within():
            arm.step([300, 0, 0, 0, 0, 0], speed=245)
        assert agrees(arm, fake) and fake.registers[0] == 300
        assert fake.sent_since(n) == [step_line([300, 0, 0, 0, 0, 0], 245)]


def test_the_deadline_grows_with_the_moves_duration():
    with rig() as (arm, fake):
        line = protocol.step_cmd(245, [300, 0, 0, 0, 0, 0])
        short = arm._deadline(line, 0.0, 2)
        long = arm._deadline(line, protocol.move_time(245, [300]), 2)
        assert short == pytest.approx(TIMEOUT + 1.5 * protocol.wire_time(len(line) + 2))
        assert long - short == pytest.approx(1.5 * 0.6)


# --- silence, late and partial replies ---------------------------------------------------


def test_silence_then_the_next_motion_re_reads_first():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"")  # it moves and never answers
        with within(), pytest.raises(ReplyTimeout, match=r"no reply to '@STEP 240,40,0,0,0,0,0'"):
            arm.step([40, 0, 0, 0, 0, 0])
        assert not arm.position_known and fake.registers[0] == 40 and arm.registers[0] == 0
        n = len(fake.lines)
        with within():
            arm.pabs(CAL)
        assert fake.sent_since(n) == ["@READ", step_line([-40, 0, 0, 0, 0, 0])]
        assert agrees(arm, fake) and fake.registers == [0] * 6


def test_a_late_reply_is_not_credited_to_the_next_command():
    # the move outlasts its deadline (0.82 s); its "1" comes while the next command waits
    # (up to 0.77 s more) for the line to settle
    with rig() as (arm, fake):
        fake.fault(word="STEP", after=1.2)
        with within(), pytest.raises(ReplyTimeout, match=re.escape(fake.device)):
            arm.step([140, 0, 0, 0, 0, 0])
        n = len(fake.lines)
        with within():
            arm.pabs(CAL + [100, 0, 0, 0, 0, 0])
        assert ("@STEP 240,140,0,0,0,0,0", "1") in arm.late_replies
        assert fake.sent_since(n) == ["@READ", step_line([-40, 0, 0, 0, 0, 0])]
        assert fake.registers[0] == 100 and agrees(arm, fake)


def test_a_reply_later_than_the_settling_wait_still_pairs_up():
    # the arm answers only after the client has given up waiting (1.6 s) and sent @READ,
    # whose deadline (2.5 s) allows for the move the arm may still be making
    with rig(timeout=0.6) as (arm, fake):
        fake.fault(word="STEP", after=2.1)
        with pytest.raises(ReplyTimeout):
            arm.step([60, 0, 0, 0, 0, 0])
        with within():
            reply = arm.read()
        assert reply.registers[0] == 60 and agrees(arm, fake)


def test_a_partial_status_times_out_naming_what_came():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"1")
        with within(), pytest.raises(ReplyTimeout, match=r"\(only b'1' arrived\)"):
            arm.step([10, 0, 0, 0, 0, 0])
        assert not arm.position_known
        n = len(fake.lines)
        arm.step([5, 0, 0, 0, 0, 0])  # re-read first: from 10, not from 0
        assert fake.sent_since(n) == ["@READ", step_line([5, 0, 0, 0, 0, 0])]
        assert fake.registers[0] == 15 and agrees(arm, fake)


def test_a_partial_read_line_times_out():
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"1\r0,0,0")
        with within(), pytest.raises(ReplyTimeout, match=r"'@READ'.*only b'0,0,0' arrived"):
            arm.read()
        assert not arm.position_known
        assert arm.read().registers == tuple(fake.registers) and agrees(arm, fake)


def test_an_arm_that_stays_silent_is_not_moved():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"")
        for _ in range(3):
            fake.fault(reply=b"")  # and then answers nothing at all
        with pytest.raises(ReplyTimeout):
            arm.step([10, 0, 0, 0, 0, 0])
        n = len(fake.lines)
        with within(2 * BOUND), pytest.raises(TeachmoverError) as e:
            arm.pabs(CAL)
        assert type(e.value) is TeachmoverError
        assert re.search(r"'pabs' was not sent on .*position is unknown.*re-reading", str(e.value))
        assert "arm.read() tries again" in str(e.value)
        assert fake.sent_since(n) == ["@READ"]  # no @STEP from a guess
        assert not arm.position_known


# --- noise, echo, line endings, floods ---------------------------------------------------


def test_a_garbled_reply_to_step_then_pabs_home():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"\x93\xfe1\r")
        with within(), pytest.raises(BadReply, match=r"reply b'\\x93\\xfe1' to '@STEP.*not ASCII"):
            arm.step([40, 0, 0, 0, 0, 0])
        assert not arm.position_known and fake.registers[0] == 40
        n = len(fake.lines)
        arm.pabs(CAL)
        assert fake.sent_since(n) == ["@READ", step_line([-40, 0, 0, 0, 0, 0])]
        assert fake.registers == [0] * 6 and agrees(arm, fake)


def test_printable_noise_is_a_bad_reply():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"x#1\r")
        with pytest.raises(BadReply, match=r"got 'x#1', in reply to '@STEP 240,7,0,0,0,0,0'"):
            arm.step([7, 0, 0, 0, 0, 0])
        arm.step([-7, 0, 0, 0, 0, 0])
        assert fake.registers == [0] * 6 and agrees(arm, fake)


def test_a_long_garbled_reply_is_cut_to_a_readable_length():
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"\xff" * 500 + b"\r")
        with pytest.raises(BadReply) as e:
            arm.read()
        assert "and 440 more bytes" in str(e.value) and len(str(e.value)) < 400


@pytest.mark.parametrize("n, rest", [(60, ""), (61, " and 1 more bytes")])
def test_a_garbled_reply_of_the_shown_length_is_shown_whole(n, rest):
    # just inside (all 60 bytes shown, nothing said to be left out) and just past
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"\xff" * n + b"\r")
        with pytest.raises(BadReply) as e:
            arm.read()
        shown = repr(b"\xff" * 60)
        assert f"reply {shown}{rest} to '@READ' on " in str(e.value)


def test_an_echoing_line():
    with rig(echo=True) as (arm, fake):
        arm.step([20, 0, 0, 0, 0, 0])
        arm.prel([0, 0, 30, 0, 0, 0])
        assert agrees(arm, fake) and fake.registers == [20, 0, 30, 0, 0, 30]


@pytest.mark.parametrize("eol", [b"\r\n", b"\n"])
def test_crlf_and_lf_endings(eol):
    with rig(eol=eol) as (arm, fake):
        arm.step([20, -10, 0, 0, 0, 0])
        assert arm.read().registers == (20, -10, 0, 0, 0, 0) and agrees(arm, fake)
        fake.program[0] = protocol.pack_step(200, [1, 2, 3, 4, 5, 6])
        assert arm.qdump() == [(0, 1, 200, [1, 2, 3, 4, 5, 6])]


def test_a_flood_of_statuses_is_not_taken_as_replies():
    with rig() as (arm, fake):
        fake.fault(word="STEP", then=(0.05, b"1\r" * 50))
        arm.step([10, 0, 0, 0, 0, 0])
        fake.idle()  # the flood has been sent ...
        deadline = time.monotonic() + BOUND
        while arm._port.in_waiting < 100:  # ... and the kernel has passed it to the device
            assert time.monotonic() < deadline
            time.sleep(0.001)
        n = len(fake.lines)
        arm.step([10, 0, 0, 0, 0, 0])  # stray bytes: settle and re-read first
        assert fake.sent_since(n) == ["@READ", step_line([10, 0, 0, 0, 0, 0])]
        assert fake.registers[0] == 20 and agrees(arm, fake)


def test_a_flood_that_never_stops_refuses_to_move():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"")
        with pytest.raises(ReplyTimeout):
            arm.step([10, 0, 0, 0, 0, 0])
        for k in range(100):  # noise for longer than any wait
            fake.send(b"\x55" * 20, after=k * 0.02)
        for _ in range(3):  # and the noise garbles the replies too
            fake.fault(word="READ", reply=b"\x55\x55\x55\r1\r\x55,0,0\r")
        n = len(fake.lines)
        with within(2 * BOUND), pytest.raises(TeachmoverError, match="position is unknown"):
            arm.step([10, 0, 0, 0, 0, 0])
        assert fake.sent_since(n) == ["@READ"] and fake.registers[0] == 10


# --- the line is cut ---------------------------------------------------------------------


def test_a_cut_line_mid_move():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"", cut=True)
        with within(), pytest.raises(PortError) as e:
            arm.step([50, 0, 0, 0, 0, 0])
        text = str(e.value)
        assert text.startswith("the line to the arm is gone: '@STEP 240,50,0,0,0,0,0' on ")
        assert fake.device in text and "arm.reopen()" in text
        assert not arm.position_known
        for call in (arm.read, lambda: arm.pabs(CAL), lambda: arm.cart_disp()):
            with within(), pytest.raises(PortError, match="the line to the arm is gone"):
                call()


def test_a_closed_port_says_the_line_is_gone_until_reopened():
    with rig() as (arm, fake):
        arm.step([5, 0, 0, 0, 0, 0])
        arm.close()
        n = len(fake.lines)
        with pytest.raises(PortError, match=r"the line to the arm is gone \(the port was closed\)"):
            arm.step([5, 0, 0, 0, 0, 0])
        assert fake.sent_since(n) == []
        arm.reopen()
        assert fake.sent_since(n) == ["@READ"] and agrees(arm, fake)
        arm.step([-5, 0, 0, 0, 0, 0])
        assert fake.registers == [0] * 6


# --- 0 and 2 in every place (Table 5-2) --------------------------------------------------


@pytest.mark.parametrize(
    "call, line",
    [
        (lambda arm: arm.step([9, 0, 0, 0, 0, 0]), "@STEP 240,9,0,0,0,0,0"),
        (lambda arm: arm.read(), "@READ"),
        (lambda arm: arm.reset("Cal Pt"), "@RESET"),
        (lambda arm: arm.close_hand(), "@CLOSE"),
        (lambda arm: arm.delay(3), "@DELAY 3"),
        (lambda arm: arm.set_recognition("B"), "@ARM B"),
        (lambda arm: arm.qdump(), "@QDUMP"),
    ],
)
def test_zero_is_a_refusal_and_the_position_stays_known(call, line):
    with rig() as (arm, fake):
        arm.step([3, 0, 0, 0, 0, 0])
        fake.fault(reply=b"0\r", move=False)
        n = len(fake.lines)
        with within(), pytest.raises(CommandRefused, match=re.escape(f"refused {line!r}")):
            call(arm)
        assert agrees(arm, fake) and arm.recognition_char == "@"
        arm.step([-3, 0, 0, 0, 0, 0])  # no re-read needed: the line ended cleanly
        assert fake.sent_since(n) == [line, step_line([-3, 0, 0, 0, 0, 0])]


@pytest.mark.parametrize(
    "call, line",
    [
        (lambda arm: arm.read(), "@READ"),
        (lambda arm: arm.reset("Cal Pt"), "@RESET"),
        (lambda arm: arm.delay(3), "@DELAY 3"),
        (lambda arm: arm.set_recognition("B"), "@ARM B"),
        (lambda arm: arm.qwrite(0, CAL), None),
    ],
)
def test_two_is_only_a_reply_of_step_and_close(call, line):
    with rig() as (arm, fake):
        fake.fault(reply=b"2\r", move=False)
        with within(), pytest.raises(BadReply, match=r"reply 2 \(stopped\) to '.*Table 5-2"):
            call(arm)
        assert not arm.position_known and arm.recognition_char == "@" and arm.pose == "Cal Pt"
        n = len(fake.lines)
        arm.step([4, 0, 0, 0, 0, 0])
        assert fake.sent_since(n) == ["@READ", step_line([4, 0, 0, 0, 0, 0])]
        assert agrees(arm, fake)


def test_two_to_step_re_reads_where_it_stopped():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"2\r", move=False)
        fake.registers[0] = 33  # it got a third of the way
        n = len(fake.lines)
        with within(), pytest.raises(Stopped, match=r"registers now read \[33, 0, 0, 0, 0, 0\]"):
            arm.step([100, 0, 0, 0, 0, 0])
        assert fake.sent_since(n) == [step_line([100, 0, 0, 0, 0, 0]), "@READ"]
        assert agrees(arm, fake)


def test_two_to_close_re_reads():
    with rig() as (arm, fake):
        arm.step([0, 0, 0, 0, 0, 300])
        fake.fault(word="CLOSE", reply=b"2\r", move=False)
        fake.registers[5] = 120
        with pytest.raises(Stopped, match="'@CLOSE' was stopped"):
            arm.close_hand()
        assert agrees(arm, fake) and arm.registers[5] == 120


def test_a_data_line_before_the_status_is_a_bad_reply():
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"0,0,0,0,0,0,254\r1\r")
        with pytest.raises(BadReply, match="came before a status"):
            arm.read()
        assert arm.read().registers == tuple(fake.registers) and agrees(arm, fake)


def test_a_status_where_the_data_line_belongs():
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"1\r1\r")
        with pytest.raises(BadReply, match="status 1 then '1', no data line"):
            arm.read()
        assert arm.read().registers == tuple(fake.registers)


def test_a_short_data_line_names_itself():
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"1\r0,0,0,0,0,254\r")
        with pytest.raises(BadReply, match=r"7 comma-separated integers, got '0,0,0,0,0,254'"):
            arm.read()
        assert not arm.position_known


@pytest.mark.parametrize("k, ok", [(32767, True), (-32768, True), (32768, False), (-32769, False)])
def test_registers_past_16_bits_are_a_bad_reply(k, ok):
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=f"1\r0,{k},0,0,0,0,254\r".encode())
        if ok:
            assert arm.read().registers == (0, k, 0, 0, 0, 0) and arm.position_known
            return
        with pytest.raises(BadReply, match=r"registers\[1\] \(shoulder\) must be between"):
            arm.read()
        assert not arm.position_known


@pytest.mark.parametrize("first", [False, True])
def test_qdump_with_its_status_first_or_last(first):
    with rig(program_status_first=first) as (arm, fake):
        arm.qwrite(0, CAL, speed=200)
        arm.qwrite(1, UP, speed=100)
        assert arm.qdump() == [(0, 1, 200, [0] * 6), (1, 1, 100, LIFT)]
        assert agrees(arm, fake)


# --- paths: into the table, split or refused ---------------------------------------------


def test_a_move_through_the_table_is_split_along_the_straight_line():
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        a = kinematics.cart_cmd([3, 0, 0.1, -90, 0, 0])
        b = kinematics.cart_cmd([12.5, 0, 0.1, -90, 0, 0])
        assert paths.lowest_point(a, b)[2] < -1.5  # one @STEP would go 1.6 in into the table
        arm.pabs(a)
        n = len(fake.lines)
        arm.pabs(b)
        sent = fake.sent_since(n)
        assert sent[0] == "@READ" and len(sent) > 2 and all(s.startswith("@STEP") for s in sent[1:])
        assert list(arm.steps) == list(b) and agrees(arm, fake)
        # every piece keeps the hand above the table along its own joint path
        here = a.copy()
        for line in sent[1:]:
            delta = [int(v) for v in line.split(" ")[1].split(",")[1:]]
            there = here + delta
            assert paths.lowest_point(here, there)[2] > -kinematics.arm.RESOLUTION
            here = there


def test_a_raw_step_through_the_table_is_refused_with_nothing_sent():
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        a = kinematics.cart_cmd([3, 0, 0.1, -90, 0, 0])
        b = kinematics.cart_cmd([12.5, 0, 0.1, -90, 0, 0])
        arm.pabs(a)
        fake.sync()
        sent = bytes(fake.received)
        with pytest.raises(Unreachable, match=r"would go down to \(8.03, 0.00, -1.62\) in along"):
            arm.step((b - a).tolist())
        c = kinematics.cart_cmd([0.3, 2.5, 0.1, -90, 0, 0])
        d = kinematics.cart_cmd([0.3, -12, 0.1, -90, 0, 0])
        arm.pabs(c)
        fake.sync()
        sent = bytes(fake.received)
        # through the table as one @STEP, and through the body as a straight line
        with pytest.raises(Unreachable, match=r"down to \(7.32, -0.13, -1.68\) in along"):
            arm.pabs(d, fresh=False)
        fake.sync()
        assert bytes(fake.received) == sent and agrees(arm, fake)


# --- the thesis' pabs and cart_disp read the arm first -----------------------------------


def test_pabs_and_cart_disp_read_the_registers_first():
    with rig() as (arm, fake):
        fake.registers[0] = 98  # the base moved behind the client's back (the Teach Control)
        n = len(fake.lines)
        assert arm.cart_disp(fresh=False)[1] == pytest.approx(0.0)  # the cache: no byte sent
        assert fake.sent_since(n) == []
        assert arm.cart_disp()[1] > 0.4  # cart_disp.m reads the registers
        assert fake.sent_since(n) == ["@READ"]
        fake.registers[0] = 0
        arm.pabs(CAL + [50, 0, 0, 0, 0, 0])  # pabs.m reads, then moves by the difference
        assert fake.sent_since(n + 1) == ["@READ", step_line([50, 0, 0, 0, 0, 0])]
        arm.trust_cache = True  # where a notebook needs speed
        arm.pabs(CAL)
        assert fake.sent_since(n + 3) == [step_line([-50, 0, 0, 0, 0, 0])]
        assert agrees(arm, fake) and fake.registers == [0] * 6


# --- reopening, a line that fails, moves made meanwhile ----------------------------------


def test_a_line_that_failed_says_why_on_every_later_call():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"", cut=True)
        with pytest.raises(PortError) as first:
            arm.step([50, 0, 0, 0, 0, 0])
        # pyserial or the OS says what failed, by the error's type (which depends on when
        # the read saw the line go)
        why = re.search(r" failed \(((SerialException|OSError): .*)\); check", str(first.value))
        assert why, str(first.value)
        n = len(fake.received)
        with pytest.raises(PortError) as e:
            arm.read()
        # the first failure, named by its type, and nothing tried on the dead line
        assert str(e.value).startswith(f"the line to the arm is gone ({why.group(1)}): ")
        assert "'@READ' was not sent on " in str(e.value)
        assert len(fake.received) == n and not arm.position_known


def test_a_reopened_port_is_read_before_anything_moves():
    with rig() as (arm, fake):
        arm.step([5, 0, 0, 0, 0, 0])
        arm.close()
        fake.fault(word="READ", reply=b"0\r", move=False)  # the reopened arm refuses @READ
        with pytest.raises(CommandRefused):
            arm.reopen()
        assert not arm.position_known  # registers from before the reopen are no position
        fake.fault(word="READ", reply=b"")  # and then stays silent
        n = len(fake.lines)
        with within(2 * BOUND), pytest.raises(TeachmoverError) as e:
            arm.step([5, 0, 0, 0, 0, 0])
        assert "position is unknown (the port was reopened)" in str(e.value)
        assert fake.sent_since(n) == ["@READ"] and fake.registers[0] == 5


def test_a_port_that_cannot_be_reopened_names_itself(tmp_path):
    link = tmp_path / "ttyTEACHMOVER"
    with FakeArm() as fake:
        link.symlink_to(fake.device)
        arm = Teachmover(str(link), timeout=TIMEOUT)
        arm.close()
        link.unlink()  # the adapter was unplugged
        with pytest.raises(PortError, match=f"^cannot open {re.escape(str(link))} again: "):
            arm.reopen()
        assert not arm.position_known


def test_stray_bytes_between_the_pieces_of_a_split_move_stop_it():
    # the arm answers the first piece's @STEP, but the line has more to say and the
    # registers are not where that piece went: the rest is planned from a guess, so
    # nothing more is sent
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        a = kinematics.cart_cmd([4, 0, 0.2, -90, 0, 1])
        b = kinematics.cart_cmd([10, 0, 0.2, -90, 0, 1])
        arm.pabs(a)
        fake.fault(word="STEP", reply=b"1\r1\r", move=False)
        n = len(fake.lines)
        with within(), pytest.raises(TeachmoverError) as e:
            arm.pabs(b, fresh=False)
        sent = fake.sent_since(n)
        assert sent[0].startswith("@STEP") and sent[1:] == ["@READ"]
        first = [int(v) for v in sent[0].split(",")[1:]]
        planned = [int(r + d) for r, d in zip(a - arm._origin, first, strict=True)]
        assert str(e.value) == (
            f"'the @STEP' was not sent on {fake.device}: it was planned from the registers "
            f"{planned}, and re-reading them found {fake.registers}; nothing was moved: plan "
            f"the move again from there"
        )
        assert agrees(arm, fake) and list(arm.steps) == list(a)


def hand_at(steps):
    return kinematics.cart_disp(steps)


def split_pieces(fake, n, start):
    """The register targets (from Home) of the @STEPs sent after line ``n``, from ``start``."""
    here, ends = start.copy(), []
    for line in fake.sent_since(n):
        if line.startswith("@STEP"):
            here = here + [int(v) for v in line.split(",")[1:7]]
            ends.append(here.copy())
    return ends


@pytest.mark.parametrize(
    "x0, x1, y1, z, pieces",
    [
        (4, 10, 0, 0.2, 2),  # dips 0.43 in as one @STEP: halved
        (3, 12.5, 0, 0.1, 8),  # dips 1.6 in: halves and quarters still dip (below)
        (2.5, 8.5, -6, 0, 16),  # along the table top, from close in to 6 in aside
        (2.5, 12, -6, 0, 32),  # the same, further out: the most parts it takes
    ],
)
def test_a_split_move_takes_equal_parts_of_the_straight_line(x0, x1, y1, z, pieces):
    # each part ends on the line at k / pieces of the way, the hand open as it was (1 in):
    # the fewest of 2, 4, 8, 16, 32 equal parts whose joint paths stay out of the table
    a = kinematics.cart_cmd([x0, 0, z, -90, 0, 1])
    b = kinematics.cart_cmd([x1, y1, z, -90, 0, 1])
    for fewer in (1, 2, 4, 8, 16):
        if fewer < pieces:  # fewer equal parts dip past what a path may (paths.DIP)
            ends = [
                kinematics.cart_cmd([x0 + (x1 - x0) * k / fewer, y1 * k / fewer, z, -90, 0, 1])
                for k in range(fewer + 1)
            ]
            lows = [paths.lowest_point(p, q)[2] for p, q in zip(ends[:-1], ends[1:], strict=True)]
            assert min(lows) < -paths.DIP
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        arm.pabs(a)
        n = len(fake.lines)
        arm.pabs(b)
        ends = split_pieces(fake, n, a)
        assert len(ends) == pieces and list(ends[-1]) == list(b) and agrees(arm, fake)
        for k, end in enumerate(ends, 1):
            x, y, zk, pitch, roll, grip = hand_at(end)
            assert x == pytest.approx(x0 + (x1 - x0) * k / pieces, abs=0.02)
            assert y == pytest.approx(y1 * k / pieces, abs=0.02)
            assert (zk, pitch, roll) == pytest.approx((z, -90, 0), abs=0.02)
            assert end[5] - end[2] == b[5] - b[2]  # the opening, to the half-step


def test_a_split_move_carries_the_hand_opening_from_start_to_end():
    # the opening changes from 0.5 in to 1.5 in: each part opens it by its share
    a = kinematics.cart_cmd([3, 0, 0.1, -90, 0, 0.5])
    b = kinematics.cart_cmd([12.5, 0, 0.1, -90, 0, 1.5])
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        arm.pabs(a)
        n = len(fake.lines)
        arm.pabs(b)
        ends = split_pieces(fake, n, a)
        assert len(ends) > 2 and list(ends[-1]) == list(b)
        o0, o1 = a[5] - a[2], b[5] - b[2]
        for k, end in enumerate(ends, 1):
            assert abs(end[5] - end[2] - (o0 + (o1 - o0) * k / len(ends))) <= 0.5


# --- every command: its character, its speed, its person's wait --------------------------


def test_a_readdressed_arm_gets_every_command_with_its_character():
    with rig() as (arm, fake):
        arm.set_recognition("B")
        fake.fault(word="RUN", reply=b"1\r")  # the fake has no program runner: it answers 1
        n = len(fake.lines)
        arm.read()
        arm.step([4, 0, 0, 0, 0, 0])
        arm.prel([0, 0, 0, 0, 0, 20])
        arm.close_hand()
        arm.delay(1)
        arm.delay(0)
        arm.qwrite(0, CAL, speed=200)
        assert arm.qdump() == [(0, 1, 200, [0] * 6)]
        arm.set_pendant(speed=100, timeout=5)
        arm.run_program()
        arm.reset("Cal Pt")
        sent = fake.sent_since(n)
        assert len(sent) == 14 and all(line.startswith("B") for line in sent), sent
        assert "BSET 100" in sent and "BSTEP 240,0,0,0,0,0,20" in sent


def test_the_keys_move_at_the_speed_asked_and_name_p():
    with rig() as (arm, fake):
        n = len(fake.lines)
        arm.prel([0, 0, 10, 0, 0, 0], speed=100)
        assert fake.sent_since(n) == [step_line([0, 0, 10, 0, 0, 10], 100)]
        with pytest.raises(protocol.ProtocolError, match=r"^p\[1\] \(shoulder\) must be an integ"):
            arm.prel([0, 0.5, 0, 0, 0, 0])


def test_a_person_at_the_teach_control_may_take_longer_than_the_reply_slack():
    # @SET answers when REC is pressed: 1 s here, past the 0.3 s slack, within timeout=5
    with rig() as (arm, fake):
        fake.fault(word="SET", after=1.0)
        n = len(fake.lines)
        with within(5):
            arm.set_pendant(speed=100, timeout=5)
        assert fake.sent_since(n) == ["@SET 100", "@READ"] and agrees(arm, fake)


def test_a_program_longer_than_the_reply_slack_runs():
    # the deadline adds up the steps this client stored: 2.4 s then 0.2 s of moves, far past
    # the 0.3 s slack; the arm answers after 1.5 s (the fake runs no program: it only waits)
    with rig() as (arm, fake):
        arm.qwrite(0, CAL + [1200, 0, 0, 0, 0, 0], speed=245)
        arm.qwrite(1, CAL + [1100, 0, 0, 0, 0, 0], speed=245)
        fake.fault(word="RUN", reply=b"1\r", after=1.5)
        n = len(fake.lines)
        with within(5):
            arm.run_program()
        assert fake.sent_since(n) == ["@RUN", "@READ"]


def test_a_program_this_client_did_not_store_may_run_long():
    # stored at the Teach Control, say: the client cannot know its length, so it waits long
    with rig() as (arm, fake):
        fake.fault(word="RUN", reply=b"1\r", after=1.0)
        with within(5):
            arm.run_program()
        assert agrees(arm, fake)


@pytest.mark.parametrize(
    "run, within_s",
    [
        (lambda arm: arm.run_program(), "0.6"),  # 0.3 s + 1.5 x (100 half-steps at 2 ms)
        (lambda arm: arm.run_program(timeout=1.0), "1.8"),  # 0.3 s + 1.5 x 1 s
    ],
)
def test_a_silent_program_run_says_how_long_it_waited(run, within_s):
    with rig() as (arm, fake):
        arm.qwrite(0, CAL + [100, 0, 0, 0, 0, 0], speed=245)
        fake.fault(word="RUN", reply=b"")
        with within(), pytest.raises(ReplyTimeout, match=rf"'@RUN' on .* within {within_s} s"):
            run(arm)


@pytest.mark.parametrize(
    "hand_over",
    [
        lambda arm, fake: arm.set_pendant(timeout=5),
        lambda arm, fake: (fake.fault(word="RUN", reply=b"1\r"), arm.run_program()),
    ],
)
def test_after_a_program_or_the_teach_control_the_grip_squeezes_nothing(hand_over):
    # grip() squeezes 32 half-steps past the switch; a program or a person moved the hand
    # since, so the pose is the registers' own, with no squeeze added
    with rig() as (arm, fake):
        arm.prel([0, 0, 0, 0, 0, 300])
        arm.grip()
        assert arm.cart_disp(fresh=False)[5] == pytest.approx(0.0, abs=1e-9)  # squeezed
        hand_over(arm, fake)
        assert agrees(arm, fake)
        assert arm.cart_disp(fresh=False) == pytest.approx(kinematics.cart_disp(arm.steps))


# --- speeds, approach's loops, the pen's depth, reset, the program dump ------------------


def sp_of(line):
    return int(line.split(" ")[1].split(",")[0])


def test_every_motion_moves_at_the_speed_asked():
    with rig() as (arm, fake):
        n = len(fake.lines)
        arm.pabs(CAL + [10, 0, 0, 0, 0, 0], speed=100)
        arm.prel_cart([0, 0, 0.5, 0, 0, 1], speed=110)
        arm.step([5, 0, 0, 0, 0, 0], speed=120, out=3)
        arm.close_hand(speed=130)
        arm.grip(speed=140)  # closes at its own speed, squeezes at the one asked
        sent = [s for s in fake.sent_since(n) if s != "@READ"]
        assert [s.split(" ")[0] for s in sent] == ["@STEP"] * 3 + ["@CLOSE"] * 2 + ["@STEP"]
        assert [sp_of(s) for s in sent[:3]] == [100, 110, 120]
        assert sent[2] == "@STEP 120,5,0,0,0,0,0,3"  # the output bits go along
        assert sent[3:5] == ["@CLOSE 130", "@CLOSE"]
        assert sent[5] == "@STEP 140,0,0,0,0,0,-32"


TOUCHED = b"1\r0,0,0,0,0,0,252\r"  # at Cal Pt, the pen's switch (input 1, active low) closed
OPEN = b"1\r0,0,0,0,0,0,254\r"


def hand_moves(fake, n):
    """Where each @STEP sent after line ``n`` takes the hand from Cal Pt, and its SP."""
    moves = []
    for line in fake.sent_since(n):
        if line.startswith("@STEP"):
            delta = [int(v) for v in line.split(",")[1:7]]
            moves.append((sp_of(line), kinematics.cart_disp(CAL + delta)))
    return moves


def test_approach_rises_off_the_paper_touches_and_backs_off_one_step():
    # the fake's @READ says: pressed, pressed, lifted, lifted, touching
    with rig() as (arm, fake):
        for reply in (TOUCHED, TOUCHED, OPEN, OPEN, TOUCHED):
            fake.fault(word="READ", reply=reply, move=False)
        n = len(fake.lines)
        pose = arm.approach(step=0.04, speed=100)
        moves = hand_moves(fake, n)
        assert fake.sent_since(n).count("@READ") == 5
        assert [sp for sp, _ in moves] == [100] * 4
        for (_, hand), dz in zip(moves, (0.04, 0.04, -0.04, 0.04), strict=True):
            assert hand == pytest.approx([5, 0, dz, -90, 0, 0], abs=0.005)  # only z moves
        assert pose == pytest.approx([5, 0, 0.04, -90, 0, 0], abs=0.005)


@pytest.mark.parametrize("rising", [True, False])
def test_approach_gives_up_just_past_its_travel(rising):
    # 0.08 in of travel is two 0.04 in steps: the third goes past it, then it gives up
    with rig() as (arm, fake):
        for _ in range(4):
            fake.fault(word="READ", reply=TOUCHED if rising else OPEN, move=False)
        n = len(fake.lines)
        if rising:
            message = "the touch sensor stayed closed over 0.12 in of rise"
        else:
            message = "no surface within 0.08 in below the pen"
        with pytest.raises(ApproachFailed, match=f"^{message}$"):
            arm.approach(step=0.04, max_travel=0.08)
        moves = hand_moves(fake, n)
        assert len(moves) == 3


@pytest.mark.parametrize("step", [0.0, -0.04, 0.5000001, 1.0])
def test_approach_refuses_a_step_out_of_range(step):
    with rig() as (arm, fake):
        n = len(fake.lines)
        with pytest.raises(ValueError, match=rf"^step must be between 0 and 0.5 in, got {step}$"):
            arm.approach(step=step)
        assert fake.sent_since(n) == []


def test_approach_takes_a_half_inch_step():
    # just inside the largest step: taken; from the table top it goes 0.5 in down, past
    # what the pen's spring allows, so it is refused there and approach says why
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=OPEN, move=False)
        with pytest.raises(ApproachFailed, match="reached 0.25 in below the table top"):
            arm.approach(step=0.5)


def test_a_pen_not_pressed_may_not_go_below_the_table():
    # at Cal Pt the pen is on the table top (z = 0), not pressed: no depth is allowed
    with rig() as (arm, fake):
        n = len(fake.lines)
        with pytest.raises(Unreachable):
            arm.prel_cart([0, 0, -0.02, 0, 0, 0])
        assert fake.sent_since(n) == []
        arm.prel_cart([1, 0, 0, 0, 0, 0])  # along the table top: fine
        assert len(fake.sent_since(n)) == 1


def test_a_reset_zeroes_the_registers_and_the_squeeze():
    with rig() as (arm, fake):
        arm.prel([0, 0, 0, 0, 0, 300])
        arm.grip()
        arm.step([20, 0, 0, 0, 0, 0])
        arm.reset()  # the arm now stands at Home, says the caller
        assert arm.pose == "Home" and arm.registers == (0,) * 6 and agrees(arm, fake)
        home = kinematics.named_pose_steps("Home")
        assert arm.cart_disp(fresh=False) == pytest.approx(kinematics.cart_disp(home))
        n = len(fake.lines)
        arm.step([-7, 0, 0, 0, 0, 0])
        assert fake.sent_since(n) == [step_line([-7, 0, 0, 0, 0, 0])]
        assert fake.registers[0] == -7


def test_closing_the_hand_again_leaves_no_squeeze():
    with rig() as (arm, fake):
        arm.prel([0, 0, 0, 0, 0, 300])
        arm.grip()
        arm.close_hand()
        assert arm.cart_disp(fresh=False) == pytest.approx(kinematics.cart_disp(arm.steps))


def test_a_program_dump_may_take_the_wire_time_of_every_step():
    # 53 steps of up to 40 characters: 2.2 s at 9600 baud, far past the 0.3 s slack
    with rig() as (arm, fake):
        arm.qwrite(0, CAL, speed=200)
        fake.fault(word="QDUMP", after=1.0)
        with within(5):
            assert arm.qdump() == [(0, 1, 200, [0] * 6)]


def test_a_bad_program_row_is_a_bad_reply_and_the_position_unknown():
    with rig() as (arm, fake):
        fake.program[0] = [1, 2]
        with pytest.raises(BadReply, match=rf"in reply to '@QDUMP' on {re.escape(fake.device)}$"):
            arm.qdump()
        assert not arm.position_known
        n = len(fake.lines)
        arm.step([3, 0, 0, 0, 0, 0])
        assert fake.sent_since(n) == ["@READ", step_line([3, 0, 0, 0, 0, 0])]


def test_a_program_dump_on_an_echoing_line():
    with rig(echo=True) as (arm, fake):
        arm.qwrite(0, CAL, speed=200)
        assert arm.qdump() == [(0, 1, 200, [0] * 6)]


def test_a_dead_line_names_the_call_that_was_not_sent():
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"", cut=True)
        with pytest.raises(PortError):
            arm.step([50, 0, 0, 0, 0, 0])
        for call, name in (
            (lambda: arm.pabs(CAL), "'pabs'"),
            (lambda: arm.pabs(CAL, fresh=False), "'pabs'"),
            (lambda: arm.prel_cart([0, 0, 1, 0, 0, 0]), "'prel_cart'"),
            (lambda: arm.step([1, 0, 0, 0, 0, 0]), "'@STEP 240,1,0,0,0,0,0'"),
            (lambda: arm.step([1, 0, 0, 0, 0, 0], out=3), "'@STEP 240,1,0,0,0,0,0,3'"),
        ):
            with pytest.raises(PortError, match=f": {name} was not sent on "):
                call()


def test_a_pabs_read_that_fails_says_it_reads_before_every_move():
    with rig() as (arm, fake):
        fake.fault(word="READ", reply=b"")
        with within(), pytest.raises(TeachmoverError) as e:
            arm.pabs(CAL + [5, 0, 0, 0, 0, 0])
        assert "position is unknown (it is read before every move)" in str(e.value)


def test_pabs_refuses_a_path_into_the_table_before_reading():
    # planned on the registers it knows: the refusal costs no @READ
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        arm.pabs(kinematics.cart_cmd([0.3, 2.5, 0.1, -90, 0, 0]))
        n = len(fake.lines)
        with pytest.raises(Unreachable):
            arm.pabs(kinematics.cart_cmd([0.3, -12, 0.1, -90, 0, 0]))
        assert fake.sent_since(n) == []


def test_fresh_overrides_the_cache_both_ways():
    with rig() as (arm, fake):
        n = len(fake.lines)
        arm.pabs(CAL + [5, 0, 0, 0, 0, 0], fresh=False)
        assert fake.sent_since(n) == [step_line([5, 0, 0, 0, 0, 0])]
        arm.trust_cache = True
        arm.cart_disp(fresh=True)
        assert fake.sent_since(n)[1:] == ["@READ"]


@pytest.mark.parametrize(
    "steps, message",
    [
        ([0, 0, 0, 0, 0], r"^steps must be 6 integers \(one per motor\), got 5$"),
        ([0] * 7, r"^steps must be 6 integers \(one per motor\), got 7$"),
        ([0, 0.5, 0, 0, 0, 0], r"^steps\[1\] \(shoulder\) must be an integer, got 0.5$"),
        ([32768, 0, 0, 0, 0, 0], r"^steps\[0\] \(base\) must be between -32768 and 32767, got 3"),
    ],
)
def test_a_program_step_that_is_not_6_integers_is_refused_naming_it(steps, message):
    # a wrong count once failed inside zip, naming no argument, and 0.5 was stored as 0
    with rig() as (arm, fake):
        n = len(fake.lines)
        with pytest.raises(protocol.ProtocolError, match=message):
            arm.qwrite(0, steps)
        assert fake.sent_since(n) == [] and fake.program == {}
        arm.qwrite(0, list(CAL))  # six integers: stored
        assert fake.program[0] == protocol.pack_step(240, [0] * 6)


def test_a_close_may_take_the_hands_whole_travel():
    # @CLOSE allows for 3 in more than the opening (4.5 s at SP 245 from shut): the arm
    # answers after 1.5 s here, five times the slack
    with rig() as (arm, fake):
        fake.fault(word="CLOSE", after=1.5)
        with within(5):
            arm.close_hand()
        assert agrees(arm, fake)


def test_a_split_move_carries_a_gripped_block_still_squeezed():
    # grip() drives the hand 32 half-steps past the switch; a move through the table's
    # dip, split along the line, must keep that squeeze on every piece, not add it again
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        a = kinematics.cart_cmd([3, 0, 0.1, -90, 0, 0])
        arm.pabs(a)
        assert arm.grip() == pytest.approx(0.0)
        b = kinematics.cart_cmd([12.5, 0, 0.1, -90, 0, 0])
        b[5] -= 32  # the same squeeze there
        n = len(fake.lines)
        arm.pabs(b)
        ends = split_pieces(fake, n, a + [0, 0, 0, 0, 0, -32])
        assert len(ends) > 2 and list(arm.steps) == list(b) and agrees(arm, fake)
        assert all(end[5] - end[2] == b[5] - b[2] for end in ends)  # squeezed all the way
        assert arm.cart_disp(fresh=False)[5] == pytest.approx(0.0)  # still holding it


def test_an_unreachable_pabs_is_refused_before_the_re_read_when_the_position_is_unknown():
    # the target is past the grip's range wherever the arm is: no @READ is needed to know
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"")
        with pytest.raises(ReplyTimeout):
            arm.step([10, 0, 0, 0, 0, 0])
        fake.idle()
        n = len(fake.lines)
        with pytest.raises(Unreachable, match="grip"):
            arm.pabs(kinematics.named_pose_steps("Cal Pt--") + [0, 0, 0, 0, 0, -50])
        assert fake.sent_since(n) == [] and not arm.position_known


def test_after_the_line_failed_a_move_says_the_line_is_gone_not_where_the_path_goes():
    # the line died mid-move: the registers the client has are no position, so a pabs is
    # not planned from them (which would refuse this one for a path through the body,
    # the arm being anywhere) but refused because the line is gone
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        c = kinematics.cart_cmd([0.3, 2.5, 0.1, -90, 0, 0])
        d = kinematics.cart_cmd([0.3, -12, 0.1, -90, 0, 0])  # from c: through the body
        arm.pabs(c)
        fake.fault(word="STEP", reply=b"", cut=True)
        with within(), pytest.raises(PortError):
            arm.step([5, 0, 0, 0, 0, 0])
        with within(), pytest.raises(PortError, match="the line to the arm is gone .*'pabs'"):
            arm.pabs(d)
        assert not arm.position_known


def test_a_prel_cart_through_the_table_is_split_along_the_straight_line():
    # as pabs: 9.5 in along the table dips 1.6 in as one @STEP; prel_cart splits it too
    with FakeArm() as fake, Teachmover(fake.device, timeout=TIMEOUT) as arm:
        a = kinematics.cart_cmd([3, 0, 0.1, -90, 0, 0])
        arm.pabs(a)
        n = len(fake.lines)
        arm.prel_cart([9.5, 0, 0, 0, 0, 0])
        ends = split_pieces(fake, n, a)
        assert len(ends) > 2 and agrees(arm, fake)
        assert arm.cart_disp() == pytest.approx([12.5, 0, 0.1, -90, 0, 0], abs=0.01)
        for here, there in zip([a, *ends[:-1]], ends, strict=True):
            assert paths.lowest_point(here, there)[2] > -paths.DIP - kinematics.arm.RESOLUTION


def test_a_pen_not_pressed_stops_at_the_table_top_to_the_thousandth():
    # 1 in up, the pen is not pressed: a move to 0.003 in above the table top is taken, one
    # to 0.003 in below it refused (as cart_cmd refuses it), with nothing sent
    with rig() as (arm, fake):
        arm.prel_cart([0, 0, 1, 0, 0, 0])
        z = arm.cart_disp()[2]
        n = len(fake.lines)
        with pytest.raises(Unreachable, match="puts the hand in the table"):
            arm.prel_cart([0, 0, -z - 0.003, 0, 0, 0])
        assert fake.sent_since(n) == []
        arm.prel_cart([0, 0, -z + 0.003, 0, 0, 0])
        assert fake.sent_since(n)[-1].startswith("@STEP") and agrees(arm, fake)


def test_approach_looks_two_inches_down_by_default():
    # the fake's switch never closes: from 2.5 in up the pen goes down 2 in (and one step),
    # then gives up, well above the table top
    with rig() as (arm, fake):
        arm.prel_cart([0, 0, 2.5, 0, 0, 0])
        n = len(fake.lines)
        with pytest.raises(ApproachFailed, match=r"^no surface within 2.0 in below the pen$"):
            arm.approach(step=0.04)
        assert fake.sent_since(n).count("@READ") > 50  # it looked, step by step
        lowest = kinematics.cart_disp(CAL + fake.registers)[2]  # where it gave up
        assert 2.5 - 2.0 - 0.041 < lowest < 2.5 - 2.0 + 0.04 + 0.005


def test_a_garbled_program_dump_names_qdump():
    with rig() as (arm, fake):
        fake.fault(word="QDUMP", reply=b"\xff\xfe\r")
        with pytest.raises(BadReply, match=r"^reply b'\\xff\\xfe' to '@QDUMP' on .*not ASCII"):
            arm.qdump()
        assert not arm.position_known


def test_a_late_reply_ends_the_settling_wait_once_the_line_is_quiet():
    # the @STEP's "1" comes 0.5 s past its deadline (3.1 s with a 3 s slack), while the next
    # command waits for the line to settle; that reply was all the arm owed, so the client
    # re-reads as soon as the line is quiet after it (0.1 s), instead of sitting out the
    # whole settling bound (3 s more). 2 s is the bound here: it takes 0.6 s (under load)
    with rig(timeout=3.0) as (arm, fake):
        fake.fault(word="STEP", after=3.6)
        with pytest.raises(ReplyTimeout):
            arm.step([10, 0, 0, 0, 0, 0])
        n = len(fake.lines)
        t = time.monotonic()
        arm.step([5, 0, 0, 0, 0, 0])
        assert time.monotonic() - t < 2.0
        assert ("@STEP 240,10,0,0,0,0,0", "1") in arm.late_replies
        assert fake.sent_since(n) == ["@READ", step_line([5, 0, 0, 0, 0, 0])]
        assert fake.registers[0] == 15 and agrees(arm, fake)


def test_late_replies_are_credited_to_the_commands_they_answer():
    # a @STEP and then the @READ that re-synchronised both went unanswered; their replies
    # come at last, together: the @STEP's status, then the @READ's status and data line,
    # each credited to its own command (the data line once went to no command at all)
    with rig() as (arm, fake):
        fake.fault(word="STEP", reply=b"")
        with pytest.raises(ReplyTimeout):
            arm.step([10, 0, 0, 0, 0, 0])
        fake.fault(word="READ", reply=b"")
        with pytest.raises(ReplyTimeout):
            arm.read()
        late = b"1\r1\r10,0,0,0,0,0,254\r"
        fake.send(late)
        fake.idle()
        deadline = time.monotonic() + BOUND
        while arm._port.in_waiting < len(late):  # the kernel has passed it to the device
            assert time.monotonic() < deadline
            time.sleep(0.001)
        assert arm.read().registers == (10, 0, 0, 0, 0, 0) and agrees(arm, fake)
        assert list(arm.late_replies)[-3:] == [
            ("@STEP 240,10,0,0,0,0,0", "1"),
            ("@READ", "1"),
            ("@READ", "10,0,0,0,0,0,254"),
        ]


def test_bytes_nobody_asked_for_during_approach_stop_its_next_step():
    # approach reads the touch sensor, then steps down (as approach.m, with prel_cart); a status
    # nobody asked for came after that @READ's reply: the position is unknown, so before
    # the step the registers are read again, and when that read fails nothing moves
    with rig() as (arm, fake):
        arm.prel_cart([0, 0, 0.5, 0, 0, 0])
        fake.fault(word="READ", reply=OPEN, move=False)  # not touching: it goes down
        fake.fault(word="READ", reply=OPEN + b"1\r", move=False)  # a stray "1", one write
        for _ in range(3):
            fake.fault(word="READ", reply=b"")  # then silence
        n = len(fake.lines)
        with within(2 * BOUND), pytest.raises(TeachmoverError) as e:
            arm.approach()
        assert type(e.value) is TeachmoverError
        assert str(e.value).startswith(f"'prel_cart' was not sent on {fake.device}: ")
        assert "position is unknown (bytes no command asked for arrived)" in str(e.value)
        assert fake.sent_since(n) == ["@READ"] * 3  # the sensor twice, the re-read: no @STEP
