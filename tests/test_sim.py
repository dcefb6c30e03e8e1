"""The simulated Teachmover: firmware (on its own clock), world, and the pyserial URL handler."""

import math
import re

import numpy as np
import pytest
import serial
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import tmlib.sim
from tmlib import kinematics, protocol
from tmlib.errors import BadValue
from tmlib.sim import Firmware, Simulator, World
from tmlib.sim.firmware import Motion
from tmlib.sim.protocol_teachmover import parse_url
from tmlib.sim.world import PEN_SWITCH_TRAVEL, SAMPLE_RATE, TOUCH_INPUT

CHAR = 10 / 9600


def talk(sim, *lines):
    """Send lines to a timescale-0 simulator; every reply line it sent back, decoded."""
    sim.write("".join(f"{line}\r" for line in lines).encode())
    return sim.take().decode().split("\r")[:-1]


def fast(**options):
    return Simulator(timescale=0, **options)


# --- every command -------------------------------------------------------------------


def test_step_read_and_reset():
    sim = fast(pen=False)
    assert talk(sim, "@STEP 200,10,-20,30,-40,50,60,5", "@READ") == [
        "1",
        "1",
        "10,-20,30,-40,50,60,255",
    ]
    assert sim.firmware.outputs == 5
    assert talk(sim, "@STEP 200 1 1 1 1 1 1") == ["1"]  # spaces separate as well as commas
    assert sim.registers == [11, -19, 31, -39, 51, 61]
    before = sim.true_steps
    assert talk(sim, "@RESET", "@READ") == ["1", "1", "0,0,0,0,0,0,255"]  # hand still open
    assert np.array_equal(sim.true_steps, before)  # the registers are zeroed, the arm stays
    assert not sim.firmware.motor_current


def test_registers_are_16_bit():
    sim = fast(pen=False, lost_steps=False)
    sim.firmware.registers = [32767, -32768, 0, 0, 0, 0]
    assert talk(sim, "@STEP 245,1,-1,0,0,0,0", "@READ")[2].startswith("-32768,32767,")


def test_close_shuts_the_hand_and_closes_the_grip_switch():
    sim = fast(pen=False)
    assert talk(sim, "@STEP 240,0,0,0,0,0,742") == ["1"]  # open 2 in
    assert protocol.parse_read(talk(sim, "@READ")[1]).inputs.closed(0) is False
    assert talk(sim, "@CLOSE", "@READ") == ["1", "1", "0,0,0,0,0,0,254"]
    assert talk(sim, "@CLOSE 100") == ["1"]  # already shut: nothing to do


def test_set_waits_for_rec_or_mode():
    sim = fast(pen=False)
    sim.write(b"@SET 100\r@READ\r")
    assert sim.take() == b""  # control is with the Teach Control: the host waits
    sim.jog(0, 25)
    sim.press("REC")
    assert sim.take() == b"1\r1\r25,0,0,0,0,0,254\r"
    with pytest.raises(RuntimeError, match="@SET"):
        sim.jog(0, 1)
    with pytest.raises(ValueError, match="no Teach Control key 'ENTER'"):
        sim.press("ENTER")


def test_arm_changes_the_recognition_character():
    sim = fast()
    # a line for another arm of the chain gets no reply at all, not a syntax error
    assert talk(sim, "@ARM B", "@READ", "BREAD") == ["1", "1", "0,0,0,0,0,0,254"]
    assert talk(sim, "BARM @", "@RESET") == ["1", "1"]
    assert talk(sim, "@ARM", "@ARM  ", "@ARM AB") == ["0", "0", "0"]


def test_keys_reach_read():
    sim = fast()
    sim.press("GRIP")
    assert talk(sim, "@READ")[1] == f"0,0,0,0,0,0,{3 * 256 + 254}"
    sim.set_input(5, True)
    assert protocol.parse_read(talk(sim, "@READ")[1]).inputs.closed(5)


def test_stored_program():
    sim = fast(pen=False, lost_steps=False)
    targets = [[100, -50, 20, 0, 0, 20], [0, 0, 0, 10, -10, 0]]
    lines = [protocol.qwrite_cmd(n, protocol.pack_step(200, t))[:-1] for n, t in enumerate(targets)]
    assert talk(sim, *lines) == ["1", "1"]
    dump = talk(sim, "@QDUMP")
    assert dump[-1] == "1" and len(dump) == 3
    assert [protocol.unpack_step(protocol.parse_qdump_line(d)[1]) for d in dump[:2]] == [
        (1, 200, t) for t in targets
    ]
    assert talk(sim, "@STEP 200,7,7,7,7,7,7", "@RUN") == ["1", "1"]
    assert sim.registers == targets[-1]  # positions are absolute, wherever the arm started
    assert talk(sim, "@QWRITE 53,0,0,0,0,0,0,0", "@QWRITE 0,0,0,0,0,0,0") == ["0", "0"]


def test_run_stops_at_a_step_that_is_not_a_move():
    sim = fast(pen=False, lost_steps=False)
    talk(sim, protocol.qwrite_cmd(1, protocol.pack_step(200, [5, 0, 0, 0, 0, 0]))[:-1])
    assert talk(sim, "@RUN") == ["1"]
    assert sim.registers == [0] * 6  # step 0 is empty: the program ends there


@pytest.mark.parametrize(
    "line",
    [
        "@STEP 246,0,0,0,0,0,0",
        "@STEP 100,0,0,0,0,0",
        "@STEP 100,0,0,0,0,0,0,0,0",
        "@STEP 100,0,0,32768,0,0,0",
        "@STEP 100,0,0,0,0,0,0,256",
        "@STEP 100,,0,0,0,0,0",
        "@STEP 100,0.5,0,0,0,0,0",
        "@step 100,0,0,0,0,0,0",
        "@READ 1",
        "@READX",
        "@",
        "@CLOSE 1,2",
        "@DELAY 256",
        "@DELAY",
        "@QDUMP 0",
        "@RUN 1",
        "@RESET 0",
        "@SET 300",
        "@HELLO",
        "@" + "9" * 200,
    ],
)
def test_anything_malformed_is_a_syntax_error(line):
    assert talk(fast(), line) == ["0"]


@pytest.mark.parametrize("line", ["READ", "#READ", "BSTEP 100,1,0,0,0,0,0", "~", "A" * 200])
def test_a_line_for_another_arm_gets_no_reply(line):
    sim = fast()
    assert talk(sim, line, "@READ") == ["1", "0,0,0,0,0,0,254"]  # and the next one is answered


@pytest.mark.parametrize(
    "line",
    [
        "@STEP 232,100,0,0,0,0,0,",  # a trailing comma (a public C# client)
        "@STEP 232, 100, 0, 0, 0, 0, 0",  # comma and space (a public Python client)
        "@STEP 232,100,0,0,0,0,0   ",  # trailing spaces
        "@STEP 232 100 0 0 0 0 0",
        "@STEP 232,100,0,0,0,0,0,0,",  # with OUT, and a trailing comma
    ],
)
def test_what_public_clients_send_is_accepted(line):
    sim = fast(pen=False, lost_steps=False)
    assert talk(sim, line) == ["1"] and sim.registers == [100, 0, 0, 0, 0, 0]


@pytest.mark.parametrize(
    "line", ["@STEP 232,100,0,0,0,0,0,,", "@STEP ,", "@STEP 232,,100,0,0,0,0,0"]
)
def test_a_comma_that_leaves_a_field_empty_is_still_refused(line):
    assert talk(fast(), line) == ["0"]


def test_terminal_typing():
    sim = fast()
    # CR LF line ends, a blank line, and a backspace to correct a typo
    sim.write(b"@RESEX\x7fT\r\n\r\n  @READ \r\n")
    assert sim.take() == b"1\r1\r0,0,0,0,0,0,254\r"


# --- timing, on the firmware's own clock ---------------------------------------------------


def test_read_timing_is_the_wire_time_of_its_characters():
    fw = Firmware(World())
    fw.receive(b"@READ\r", now=0.0)
    fw.advance(1.0)
    times = [t for t, _ in fw._tx]
    assert times[0] == pytest.approx(7 * CHAR)  # 6 in, then the first one out
    assert np.diff(times) == pytest.approx(CHAR)
    assert times[-1] == pytest.approx((6 + 2 + 16) * CHAR)


def _replies_just_after(fw, line, done):
    """Send ``line`` at 0 s: no reply a microsecond before ``done``, its ``1`` just after."""
    fw.receive(line, now=0.0)
    fw.advance(done - 1e-6)
    assert fw.take_output(done - 1e-6) == b""
    fw.advance(done + 2 * CHAR)
    assert fw.take_output(done + 2 * CHAR) == b"1\r"


def test_step_replies_when_the_move_is_done():
    fw = Firmware(World(pen=False))
    line = b"@STEP 190,-300,120,0,0,0,0\r"
    _replies_just_after(fw, line, len(line) * CHAR + 300 * protocol.step_period(190) + CHAR)
    assert fw._tx == type(fw._tx)()  # nothing else


def test_delay_spaces_the_reply_characters():
    fw = Firmware(World())
    fw.receive(b"@DELAY 10\r@READ\r", now=0.0)
    fw.advance(10.0)
    times = [t for t, _ in fw._tx][2:]  # after DELAY's own reply
    assert np.diff(times) == pytest.approx(CHAR + 0.010)


def test_commands_wait_for_the_move_before_them():
    fw = Firmware(World(pen=False))
    fw.receive(b"@STEP 245,100,0,0,0,0,0\r@READ\r", now=0.0)
    fw.advance(0.1)  # mid-move: the @READ waits in the buffer
    assert fw.take_output(0.1) == b""
    fw.advance(1.0)
    assert fw.take_output(1.0) == b"1\r1\r100,0,0,0,0,0,254\r"


def test_stop_ends_a_coordinated_move_where_the_motors_are():
    fw = Firmware(World(pen=False))
    line = b"@STEP 200,400,-200,100,0,0,0\r"
    fw.receive(line, now=0.0)
    start = len(line) * CHAR
    half = start + 200 * protocol.step_period(200)
    fw.press("STOP", now=half)
    fw.advance(half + 1)
    assert fw.take_output(half + 1) == b"2\r"
    assert fw.registers == [200, -100, 50, 0, 0, 0]  # all motors halfway: coordinated
    assert np.array_equal(fw.world.motors, [200, -100, 50, 0, 0, 0])
    assert fw.last_key == 7


def test_stop_during_close_and_run():
    for line in (b"@CLOSE\r", b"@RUN\r"):
        fw = Firmware(World(pen=False))
        fw.world.motors[5] = 371 * 2
        fw.program[0] = protocol.pack_step(100, [500, 0, 0, 0, 0, 0])
        fw.program[1] = protocol.pack_step(100, [0, 0, 0, 0, 0, 0])
        fw.receive(line, now=0.0)
        fw.press("STOP", now=0.5)
        fw.advance(100.0)
        assert fw.take_output(100.0) == b"2\r"
        moved = fw.registers[0] if line == b"@RUN\r" else -fw.registers[5]
        assert 0 < moved < 500


# --- the world --------------------------------------------------------------------------


def test_lost_steps_above_240_and_not_below():
    for sp, loses in ((240, False), (245, True)):
        sim = fast(pen=False, seed=3)
        for _ in range(5):
            talk(sim, f"@STEP {sp},800,-800,600,300,300,0", f"@STEP {sp},-800,800,-600,-300,-300,0")
        assert sim.registers == [0] * 6
        assert np.any(sim.true_steps != 0) == loses
    quiet = fast(pen=False, lost_steps=False)
    talk(quiet, "@STEP 245,800,-800,600,300,300,0")
    assert list(quiet.true_steps) == quiet.registers


CAL_PT_LIFT = "@STEP {},0,-300,0,0,0,0"  # from rest at Cal Pt, the shoulder lifts the arm


def test_physics_slip_model_loses_steps_when_torque_runs_out():
    slow = fast(pen=False, pose="Cal Pt", slip_model="physics")
    assert talk(slow, CAL_PT_LIFT.format(100), CAL_PT_LIFT.format(200).replace("-300", "300"))
    assert slow.registers == [0] * 6 and not slow.world.last_lost.any()
    assert np.array_equal(slow.true_steps, kinematics.named_pose_steps("Cal Pt"))

    quick = fast(pen=False, pose="Cal Pt", slip_model="physics")
    assert talk(quick, CAL_PT_LIFT.format(245)) == ["1"]
    lost = quick.world.last_lost
    assert lost[1] > 0 and not np.delete(lost, 1).any()  # only the shoulder, at its start
    assert quick.true_steps[1] - kinematics.named_pose_steps("Cal Pt")[1] == -300 + lost[1]
    # the seed draws nothing: the same move loses the same steps whatever the seed
    other = fast(pen=False, pose="Cal Pt", slip_model="physics", seed=9)
    talk(other, CAL_PT_LIFT.format(245))
    assert np.array_equal(other.world.last_lost, lost)

    # the probability rule, with lost steps off, loses nothing on the same move
    off = fast(pen=False, pose="Cal Pt", lost_steps=False)
    talk(off, CAL_PT_LIFT.format(245))
    assert not off.world.last_lost.any()
    off_physics = fast(pen=False, pose="Cal Pt", lost_steps=False, slip_model="physics")
    talk(off_physics, CAL_PT_LIFT.format(245))
    assert not off_physics.world.last_lost.any()


def test_slip_model_url_and_constructor_agree():
    assert fast().world.slip_model == "probability"  # the default
    port = serial.serial_for_url("teachmover://sim?timescale=0&pose=Cal+Pt&slip_model=physics")
    try:
        assert port.simulator.world.slip_model == "physics"
        port.write((CAL_PT_LIFT.format(245) + "\r").encode())
        assert port.read(2) == b"1\r"
        sim = fast(pose="Cal Pt", slip_model="physics")
        talk(sim, CAL_PT_LIFT.format(245))
        assert np.array_equal(port.simulator.true_steps, sim.true_steps)
        assert np.array_equal(port.simulator.world.last_lost, sim.world.last_lost)
    finally:
        port.close()


def test_a_bad_slip_model_is_refused():
    message = "slip_model must be 'probability' or 'physics', got 'torque'"
    with pytest.raises(BadValue, match=re.escape(message)):
        Simulator(slip_model="torque")
    with pytest.raises(BadValue, match="slip_model must be"):
        World(slip_model=None)
    with pytest.raises(serial.SerialException, match=re.escape(message)):
        serial.serial_for_url("teachmover://sim?slip_model=torque")


def test_runs_repeat_with_a_seed():
    def run(seed):
        sim = fast(pen=False, seed=seed)
        talk(sim, "@STEP 245,2000,-1500,900,300,300,0")
        return sim.true_steps, sim.last_audio

    (a, sound_a), (b, sound_b), (c, _) = run(7), run(7), run(8)
    assert np.array_equal(a, b) and np.array_equal(sound_a, sound_b)
    assert not np.array_equal(a, c)


def rms(x):
    return float(np.sqrt(np.mean(x**2)))


def test_microphone_louder_and_noisier_when_fast():
    levels = {}
    spectra = {}
    for sp in (190, 239, 240, 245):
        sim = fast(pen=False, seed=sp)
        talk(sim, f"@STEP {sp},1000,0,0,0,0,0")
        audio = sim.last_audio
        assert len(audio) == round(protocol.move_time(sp, [1000]) * SAMPLE_RATE)
        levels[sp] = rms(audio)
        spectra[sp] = np.abs(np.fft.rfft(audio))
    assert levels[190] < levels[239] < 0.007 < levels[245]  # the thesis' bang-bang threshold
    assert levels[240] < 0.007

    def band(sp, lo, hi, how=np.mean):
        f = np.fft.rfftfreq(2 * (len(spectra[sp]) - 1), 1 / SAMPLE_RATE)
        return how(spectra[sp][(f > lo) & (f < hi)])

    assert band(245, 1195, 1205, np.max) > 20 * band(240, 1195, 1205, np.max)  # the spike
    assert band(245, 2000, 5000) > 3 * band(240, 2000, 5000)  # broadband noise


def test_pen_touches_the_table_and_inks_its_path():
    sim = fast(pose="Cal Pt", lost_steps=False)  # pen tip on the paper at (5, 0)
    assert sim.world.touching() and not sim.world.touch_closed()
    # press down: the spring gives until the touch switch closes (input 1 goes low).
    # A fifth of the steps from z = 0.5 in down to the paper: about 0.1 in further down.
    half_inch = kinematics.cart_cmd([5, 0, 0, -90, 0, 0]) - kinematics.cart_cmd(
        [5, 0, 0.5, -90, 0, 0]
    )
    below = np.rint(half_inch * 0.2).astype(int)
    talk(sim, "@STEP 200," + ",".join(map(str, below)))
    assert sim.world.pen_z() < -PEN_SWITCH_TRAVEL
    assert protocol.parse_read(talk(sim, "@READ")[1]).inputs.closed(TOUCH_INPUT)
    talk(sim, "@STEP 200," + ",".join(map(str, -below)))
    # swing the base by 20 degrees: the ink is an arc of radius 5 in
    sim.world.clear_ink()
    talk(sim, "@STEP 200,393,0,0,0,0,0")
    (stroke,) = sim.ink
    radius = np.hypot(stroke[:, 0], stroke[:, 1])
    assert radius == pytest.approx(5.0, abs=0.01)
    angles = np.degrees(np.arctan2(stroke[-1, 1], stroke[-1, 0]))
    assert angles == pytest.approx(20.0, abs=0.1)
    # lift the pen: no more ink
    up = kinematics.cart_cmd([5, 0, 1, -90, 0, 0]) - kinematics.cart_cmd([5, 0, 0, -90, 0, 0])
    talk(sim, "@STEP 200," + ",".join(map(str, up)), "@STEP 200,-393,0,0,0,0,0")
    assert len(sim.ink) == 1 and not sim.world.touching()


def test_a_block_stops_the_fingers_and_moves_with_the_hand():
    sim = fast(pen=False, lost_steps=False, pose="Cal Pt")
    open_hand = kinematics.cart_cmd([5, 0, 0.5, -90, 0, 2]) - kinematics.named_pose_steps("Cal Pt")
    talk(sim, "@STEP 200," + ",".join(map(str, open_hand)))
    block = sim.place_block(1.25, 5.0, 0.0)
    assert talk(sim, "@CLOSE", "@READ")[0] == "1"
    k = sim.registers
    assert (k[5] - k[2]) / 371 == pytest.approx(1.25, abs=1 / 371)  # the registers measure it
    assert sim.world.motor_opening() == pytest.approx(1.25, abs=1 / 371)
    assert sim.world.held is block
    # lift 2 in and swing 30 degrees: the block goes along, then drops when the hand opens
    lift = kinematics.cart_cmd(
        [5 * math.cos(math.radians(30)), 5 * math.sin(math.radians(30)), 2.5, -90, 0, 1.25],
    ) - kinematics.cart_cmd([5, 0, 0.5, -90, 0, 1.25])
    talk(sim, "@STEP 200," + ",".join(map(str, lift)))
    assert block.z == pytest.approx(2.5 - 1.25 / 2, abs=0.02)
    talk(sim, "@STEP 200,0,0,0,0,0,200")
    assert sim.world.held is None and block.z == 0.0
    assert math.degrees(math.atan2(block.y, block.x)) == pytest.approx(30, abs=0.2)


def test_a_block_lands_on_another():
    sim = fast(pen=False)
    low = sim.place_block(1.5, 5, 0)
    high = sim.place_block(1.0, 5.2, 0.1)
    assert high.z == low.top == 1.5


# --- the URL handler -----------------------------------------------------------------------


def test_url_options():
    assert parse_url("teachmover://sim") == {}
    assert parse_url("teachmover://sim/?seed=4&pen=0&baud=1200") == {
        "seed": 4,
        "pen": False,
        "baud": 1200,
    }
    for bad, message in [
        ("teachmover://sim?speed=1", "unknown option 'speed'"),
        ("teachmover://sim?pen=yes", "option pen='yes'"),
        ("teachmover://sim?timescale=fast", "option timescale='fast'"),
    ]:
        with pytest.raises(serial.SerialException, match=re.escape(message)):
            parse_url(bad)
    with pytest.raises(serial.SerialException, match="unknown pose 'Kitchen'"):
        serial.serial_for_url("teachmover://sim?pose=Kitchen")
    with pytest.raises(
        serial.SerialException, match="runs at 9600 baud, this port is set to 19200"
    ):
        serial.serial_for_url("teachmover://sim", baudrate=19200)


def test_url_handler_reads_with_timeouts():
    assert "tmlib.sim" in serial.protocol_handler_packages
    port = serial.serial_for_url(tmlib.sim.URL + "?timescale=1", timeout=0.2)
    try:
        assert port.read(1) == b""  # nothing asked, nothing comes: after the timeout
        port.write(b"@READ\r")
        assert port.read_until(b"\r") == b"1\r"
        assert port.read_until(b"\r") == b"0,0,0,0,0,0,254\r"
        port.write(b"@STEP 100,1000,0,0,0,0,0\r")
        assert port.read(2) == b""  # a 7 s move: not done within 0.2 s
        port.simulator.press("STOP")
        port.timeout = 1
        assert port.read(2) == b"2\r"
        assert 0 < port.simulator.registers[0] < 1000
    finally:
        port.close()
    with pytest.raises(serial.PortNotOpenError):
        port.read(1)


# --- the parser never breaks -------------------------------------------------------------

WORDS = ["STEP", "READ", "CLOSE", "RESET", "SET", "ARM", "DELAY", "QWRITE", "QDUMP", "RUN"]
junk = st.binary(max_size=120).map(lambda b: b.replace(b"\r", b""))


def replies_to(data: bytes) -> list[bytes]:
    fw = Firmware(World(pen=False))
    fw.receive(data + b"\r", now=0.0)
    fw.advance(math.inf)  # returns: the firmware never waits on itself
    assert fw._job is None and not fw._lines
    return fw.take_output(math.inf).split(b"\r")[:-1]


def edited(data: bytes) -> bytes:
    # the firmware's own rules: backspaces edit, space/tab/LF around a line are ignored
    text = bytearray()
    for b in data:
        if b in (8, 127):
            if text:
                text.pop()
        else:
            text.append(b)
    return bytes(text).strip(b" \t\n")


def is_blank(data: bytes) -> bool:
    return not edited(data)


def for_another_arm(data: bytes) -> bool:
    # a line that starts with a printable character other than "@" addresses another arm
    text = edited(data)
    return bool(text) and text[:1] != b"@" and 0x21 <= text[0] <= 0x7E


@settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(junk)
def test_random_bytes_are_syntax_errors(data):
    assume(not any(w.encode() in data for w in WORDS))
    assert replies_to(data) == ([] if is_blank(data) or for_another_arm(data) else [b"0"])


@settings(max_examples=2000, deadline=None)
@given(st.sampled_from(WORDS), junk.filter(lambda b: re.search(rb"[^0-9,+\- \t\n]", b)))
def test_commands_with_junk_arguments_are_syntax_errors(word, args):
    assume(not re.search(rb"[\x08\x7f]", args))  # a backspace could edit the junk away
    if word == "ARM":
        assume(len(args.strip(b" \t\n")) != 1)  # @ARM takes any one character
    assert replies_to(b"@" + word.encode() + b" " + args) == [b"0"]


def test_the_probability_rule_imports_no_sympy():
    import subprocess
    import sys

    code = (
        "import sys, tmlib.sim; s = tmlib.sim.Simulator(timescale=0, slip_model='physics');"
        "q = tmlib.sim.Simulator(timescale=0); q.write(b'@STEP 245,100,0,0,0,0,0\\r'); q.take();"
        "print(sorted({'sympy', 'scipy'} & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# --- every argument's edges, keys and timing details (mutation testing found these untested) ---


@pytest.mark.parametrize(
    "line, reply",
    [
        ("@STEP 0,1,0,0,0,0,0", ["1"]),  # the slowest speed is a speed
        ("@STEP 245,1,0,0,0,0,0,255", ["1"]),
        ("@CLOSE 0", ["1"]),
        ("@CLOSE 245", ["1"]),
        ("@CLOSE 246", ["0"]),
        ("@SET 246", ["0"]),
        ("@SET 1,2", ["0"]),
        ("@DELAY 0", ["1"]),
        ("@DELAY 255", ["1"]),
        ("@DELAY -1", ["0"]),
        ("@QWRITE 52,0,0,0,0,0,0,0", ["1"]),  # the last of the 53 steps
        ("@QWRITE -1,0,0,0,0,0,0,0", ["0"]),
        ("@QWRITE 0,-32768,65535,0,0,0,0,0", ["1"]),  # a word is signed or unsigned 16-bit
        ("@QWRITE 0,-32769,0,0,0,0,0,0", ["0"]),
        ("@QWRITE 0,65536,0,0,0,0,0,0", ["0"]),
        ("@ARM !", ["1"]),  # '!' and '~' are the ends of the printable range
        ("@ARM ~", ["1"]),
        ("@ARM X", ["1"]),
        ("@ARM \x0bB", ["0"]),  # only spaces and tabs set the character off
    ],
)
def test_each_argument_is_taken_at_its_ends_and_refused_just_past(line, reply):
    assert talk(fast(pen=False, lost_steps=False), line) == reply


@pytest.mark.parametrize("sp", [0, 245])
def test_set_takes_a_speed_at_either_end_and_waits_for_rec(sp):
    sim = fast(pen=False)
    sim.write(f"@SET {sp}\r".encode())
    assert sim.take() == b"" and sim.firmware.pendant
    sim.press("MODE")
    assert sim.take() == b"1\r" and not sim.firmware.pendant


def test_the_recognition_character_set_by_arm_is_the_one_answered():
    sim = fast()
    assert talk(sim, "@ARM !", "@READ", "!READ") == ["1", "1", "0,0,0,0,0,0,254"]
    assert talk(sim, "!ARM ~", "~RESET") == ["1", "1"]


def test_close_runs_at_the_speed_it_is_given():
    """``@CLOSE 100`` closes at close_period(100), not at the default 245's rate."""
    world = World(start=[0, 0, 0, 0, 0, 371], pen=False)  # 1 in open: 371 half-steps to shut
    fw = Firmware(world)
    line = b"@CLOSE 100\r"
    _replies_just_after(fw, line, len(line) * CHAR + 371 * protocol.close_period(100) + CHAR)
    assert fw.registers[5] == -371


def test_close_is_quiet_even_at_the_top_speed():
    """The hand closes at half rate: no instability, whatever SP (Motion.unstable)."""
    sim = fast(pen=False, seed=1, pose="Home")
    talk(sim, "@STEP 240,0,0,0,0,0,742")
    assert talk(sim, "@CLOSE 245") == ["1"]
    audio = sim.last_audio
    assert len(audio) > 0 and rms(audio) < 0.007  # the bang-bang threshold
    # and no instability's 1200 Hz spike: about 70 times the band's median with it, 2 without
    spectrum = np.abs(np.fft.rfft(audio))
    f = np.fft.rfftfreq(len(audio), 1 / SAMPLE_RATE)
    spike = spectrum[(f > 1195) & (f < 1205)].max() / np.median(spectrum[(f > 1000) & (f < 1400)])
    assert spike < 10


def test_a_key_other_than_stop_does_not_end_a_move():
    fw = Firmware(World(pen=False))
    line = b"@STEP 200,400,0,0,0,0,0\r"
    fw.receive(line, now=0.0)
    half = len(line) * CHAR + 200 * protocol.step_period(200)
    fw.press("GRIP", now=half)
    fw.advance(half + 10)
    assert fw.take_output(half + 10) == b"1\r" and fw.registers[0] == 400
    assert protocol.KEYS[fw.last_key] == "GRIP"  # the key is still reported


def test_only_rec_or_mode_end_set_and_only_while_set_is_on():
    sim = fast(pen=False)
    sim.press("REC")  # no @SET running: nothing to answer
    assert sim.take() == b""
    sim.write(b"@SET\r")
    sim.press("GRIP")  # a key that is not REC or MODE leaves control with the pendant
    assert sim.take() == b"" and sim.firmware.pendant
    sim.press("REC")
    assert sim.take() == b"1\r"


def test_an_unknown_key_is_refused_naming_every_key():
    names = ", ".join([*(n for c, n in protocol.KEYS.items() if c), "REC", "MODE"])
    assert names.startswith("TRAIN, PAUSE, GRIP") and names.endswith("RUN, REC, MODE")
    message = f"no Teach Control key 'ENTER': the keys are {names}"
    with pytest.raises(BadValue, match=re.escape(message)):
        Firmware().press("ENTER", now=0.0)


def test_a_jog_is_instantaneous_and_silent_and_needs_set():
    fw = Firmware(World(pen=False))
    message = "the joint keys work only after @SET has handed over control"
    with pytest.raises(RuntimeError, match=f"^{re.escape(message)}$"):
        fw.jog(0, 1, now=0.0)
    fw.receive(b"@SET\r", now=0.0)
    fw.advance(1.0)
    fw.jog(2, -40, now=1.0)
    assert fw.registers == [0, 0, -40, 0, 0, 0] and fw.world.motors[2] == -40
    assert len(fw.world.last_audio) == 0  # the model gives a jog no duration: no sound


def test_a_motion_counts_its_steps_and_its_lost_steps_pro_rata_and_no_more():
    m = Motion(1.0, 0.002, np.array([100, -50, 0, 0, 0, 0]), np.array([10, 4, 0, 0, 0, 0]), 245)
    counted, lost = m.done(1.1)  # half way
    assert counted.tolist() == [50, -25, 0, 0, 0, 0] and lost.tolist() == [5, 2, 0, 0, 0, 0]
    assert counted.dtype.kind == lost.dtype.kind == "i"  # whole half-steps
    for t in (m.end, m.end + 5.0):  # at and after its end: all of them, not more
        counted, lost = m.done(t)
        assert counted.tolist() == [100, -50, 0, 0, 0, 0] and lost.tolist() == [10, 4, 0, 0, 0, 0]
    assert m.done(0.0)[0].tolist() == [0] * 6  # before its start: none
    still = Motion(1.0, 0.002, np.zeros(6, np.int64), np.zeros(6, np.int64), 245)
    assert still.end == 1.0 and still.done(0.5)[0].tolist() == [0] * 6  # done at once


def test_a_reply_byte_is_pending_from_the_instant_it_arrives():
    """The transport waits until next_event() and then asks: the byte must be there then."""
    fw = Firmware()
    fw.receive(b"@RESET\r", now=0.0)
    fw.advance(1.0)
    first = fw.next_event()
    assert fw.pending_output(first - 1e-9) == 0
    assert fw.pending_output(first) == 1 and fw.pending_output(1.0) == 2
    assert fw.take_output(first) == b"1"


def test_quiet_time_counts_a_line_that_gets_no_reply():
    fw = Firmware()
    fw.receive(b"BREAD\r", now=0.0)  # another arm's line: no reply, but 6 characters in
    fw.advance(1.0)
    assert fw.take_output(1.0) == b""
    assert fw.quiet_time() == pytest.approx(6 * CHAR)


LONG = "@STEP 100,1,0,0,0,0,0"  # a command to pad out to the line buffer's length


@pytest.mark.parametrize(
    "line, reply",
    [
        (LONG + " " * (80 - len(LONG)), ["1"]),  # 80 characters: the buffer holds it
        (LONG + " " * (81 - len(LONG)), ["0"]),  # 81: refused, though its first 80 are fine
        ("@RESEX\x08T", ["1"]),  # BS deletes as DEL does
        ("!READ", []),  # '!' and '~' are recognition characters: another arm's line
        ("~READ", []),
        ("\x0c@READ", ["0"]),  # a form feed is not blank space around a line
        ("@STEP 100,1,0,0,0,0,0\x0b", ["0"]),  # nor a vertical tab around the arguments
        ("@STEP 100,1,0,0,0,0,0X", ["0"]),
        ("@READ ,", ["0"]),  # a lone comma is an empty field, not a trailing comma
        ("@DELAY 5,", ["1"]),  # one argument and a trailing comma
        ("@DELAY 5 ,", ["1"]),  # and a space before it
        ("@DELAY 5\x0b,", ["0"]),
        ("@DELAY 5X,", ["0"]),
    ],
)
def test_the_line_buffer_and_the_separators(line, reply):
    assert talk(fast(pen=False, lost_steps=False), line) == reply


def test_a_firmware_made_without_a_world_has_its_own_and_powers_up_plainly():
    fw = Firmware()
    assert fw.outputs == 0 and fw.motor_current and not fw.pendant
    fw.receive(b"@READ\r@QDUMP\r", now=0.0)  # no program written: QDUMP sends no step
    fw.advance(1.0)
    assert fw.take_output(1.0) == b"1\r0,0,0,0,0,0,254\r1\r"


def test_motor_current_is_off_after_reset_until_the_next_motion():
    sim = fast(pen=False)
    assert talk(sim, "@RESET") == ["1"] and not sim.firmware.motor_current
    assert talk(sim, "@STEP 200,1,0,0,0,0,0,6", "@STEP 200,1,0,0,0,0,0") == ["1", "1"]
    assert sim.firmware.motor_current
    assert sim.firmware.outputs == 6  # a @STEP without OUT leaves the output bits


def test_take_output_gives_at_most_size_bytes():
    fw = Firmware()
    fw.receive(b"@READ\r", now=0.0)
    fw.advance(1.0)
    assert fw.take_output(1.0, size=1) == b"1" and fw.take_output(1.0, size=3) == b"\r0,"


def test_advancing_to_next_event_runs_that_event():
    """The transport advances the firmware to next_event() exactly: the line's CR arriving
    starts the move, the move's end counts its steps, then the reply's bytes come."""
    fw = Firmware(World(pen=False))
    fw.receive(b"@STEP 245,10,0,0,0,0,0\r", now=0.0)
    cr = fw.next_event()
    fw.advance(cr)
    end = fw.next_event()
    assert end == pytest.approx(cr + 10 * protocol.step_period(245))
    fw.advance(end)
    assert fw.registers[0] == 10
    first = fw.next_event()
    assert first == pytest.approx(end + CHAR) and fw.take_output(first) == b"1"


def test_delay_adds_its_milliseconds_to_each_reply_character():
    """@DELAY 10: 10 ms more per character, its own reply's too: after its 10 characters in,
    20 out (2 of DELAY, 18 of READ, whose line is in by then) (the spacing test above only
    looks at the characters that came)."""
    fw = Firmware(World())
    fw.receive(b"@DELAY 10\r@READ\r", now=0.0)
    fw.advance(1.0)
    assert fw.take_output(1.0) == b"1\r1\r0,0,0,0,0,0,254\r"
    assert fw.quiet_time() == pytest.approx(10 * CHAR + 20 * (CHAR + 0.010))


def test_a_stored_program_runs_at_the_top_speed_with_lost_steps_on():
    """A program step at SP 245 draws lost steps for its move like an @STEP does."""
    sim = fast(pen=False, seed=2)
    talk(sim, protocol.qwrite_cmd(0, protocol.pack_step(245, [800, -800, 0, 0, 0, 0]))[:-1])
    assert talk(sim, "@RUN") == ["1"] and sim.registers == [800, -800, 0, 0, 0, 0]
    assert sim.world.last_lost.any()  # 2 % of 1600 half-steps at SP 245
