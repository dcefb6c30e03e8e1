"""The command language: every builder's line, its argument checks, and the reply parsers."""

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tmlib import protocol as p
from tmlib.errors import BadType
from tmlib.protocol import ProtocolError

int16 = st.integers(-32768, 32767)


def test_every_command_line():
    assert p.step_cmd(0, [-32768, 32767, 0, 1, -1, 2]) == "@STEP 0,-32768,32767,0,1,-1,2\r"
    assert p.step_cmd(245, [0] * 6, out=31) == "@STEP 245,0,0,0,0,0,0,31\r"
    assert p.read_cmd() == "@READ\r"
    assert p.close_cmd() == "@CLOSE\r"
    assert p.close_cmd(0) == "@CLOSE 0\r"
    assert p.reset_cmd() == "@RESET\r"
    assert p.set_cmd() == "@SET\r"
    assert p.set_cmd(245) == "@SET 245\r"
    assert p.arm_cmd("Z") == "@ARM Z\r"
    assert p.delay_cmd(0) == "@DELAY 0\r"
    assert p.qwrite_cmd(52, [1, 2, 3, 4, 5, 6, 7]) == "@QWRITE 52,1,2,3,4,5,6,7\r"
    assert p.qdump_cmd() == "@QDUMP\r"
    assert p.run_cmd() == "@RUN\r"


def test_any_recognition_character():
    assert p.read_cmd(rc="B") == "BREAD\r"
    assert p.arm_cmd("@", rc="B") == "BARM @\r"
    assert p.step_cmd(10, [0] * 6, rc="~").startswith("~STEP ")


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: p.step_cmd(246, [0] * 6), "between 0 and 245, got 246"),
        (lambda: p.step_cmd(-1, [0] * 6), "between 0 and 245, got -1"),
        (lambda: p.step_cmd(100.0, [0] * 6), "must be an integer, got 100.0"),
        (lambda: p.step_cmd(100, [0] * 5), "6 integers (one per motor), got 5"),
        (lambda: p.step_cmd(100, [0, 0, 1.5, 0, 0, 0]), "steps[2] (elbow) must be an integer"),
        (lambda: p.step_cmd(100, [0, 0, 0, 0, 0, 32768]), "steps[5] (grip) must be between"),
        (lambda: p.step_cmd(100, [0] * 6, out=256), "output bits OUT must be between 0 and 255"),
        (lambda: p.arm_cmd(" "), "recognition character"),
        (lambda: p.arm_cmd("AB"), "recognition character"),
        (lambda: p.read_cmd(rc="\r"), "recognition character"),
        (lambda: p.delay_cmd(256), "the delay must be between 0 and 255"),
        (lambda: p.qwrite_cmd(53, [0] * 7), "the step number must be between 0 and 52"),
        (lambda: p.qwrite_cmd(0, [0] * 6), "a program step is 7 words"),
        (lambda: p.qwrite_cmd(0, [65536] + [0] * 6), "word w2 must be between -32768 and 65535"),
    ],
)
def test_bad_arguments_are_refused_with_a_reason(build, message):
    with pytest.raises(ProtocolError, match=re.escape(message)):
        build()


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: p.step_cmd(True, [0] * 6), "the speed SP must be an integer, got True"),
        (lambda: p.close_cmd("fast"), "the speed SP must be an integer, got 'fast'"),
        (lambda: p.step_cmd(100, [0, None, 0, 0, 0, 0]), "steps[1] (shoulder) must be an integer"),
    ],
)
def test_arguments_that_are_no_number_are_type_errors(build, message):
    # the library's one rule: not a number at all is a TypeError, a bad number a ValueError
    with pytest.raises(BadType, match=re.escape(message)):
        build()


def test_status_and_read_replies():
    assert [p.parse_status(s) for s in (b"0\r", "1", " 2\r\n")] == [0, 1, 2]
    for bad in (b"3\r", b"", b"1,2\r", b"\xff\r"):
        with pytest.raises(ProtocolError):
            p.parse_status(bad)
    reply = p.parse_read(b"-5,0,32767,-32768,1,2,1789\r")
    assert reply.registers == (-5, 0, 32767, -32768, 1, 2)
    assert reply.inputs.key == 6 and reply.inputs.key_name == "MOVE"
    for bad in (b"1,2,3,4,5,6\r", b"1,2,3,4,5,6,7,8\r", b"1,2,3,4,5,x,7\r", b"0,0,0,0,0,0,70000"):
        with pytest.raises(ProtocolError):
            p.parse_read(bad)


@pytest.mark.parametrize("sp, ok", [(0, True), (245, True), (246, False), (-1, False)])
def test_speed_boundaries(sp, ok):
    if ok:
        assert p.check_speed(sp) == sp and p.step_cmd(sp, [0] * 6).startswith(f"@STEP {sp},")
    else:
        with pytest.raises(ProtocolError, match=f"between 0 and 245, got {sp}"):
            p.step_cmd(sp, [0] * 6)


@pytest.mark.parametrize("k, ok", [(32767, True), (-32768, True), (32768, False), (-32769, False)])
def test_read_registers_are_16_bit(k, ok):
    line = f"{k},0,0,0,0,{k},255"
    if ok:
        assert p.parse_read(line).registers == (k, 0, 0, 0, 0, k)
    else:
        with pytest.raises(ProtocolError, match=r"registers\[0\] \(base\) must be between"):
            p.parse_read(line)


def test_decode_as_decode_m():
    # The thesis: I = CurrentKey*256 + 255 - 2^InputBit, bits normally high.
    for key in (0, 7, 14):
        for bit in range(8):
            inputs = p.decode(key * 256 + 255 - 2**bit)
            assert inputs.key == key
            assert [inputs.closed(k) for k in range(8)] == [k == bit for k in range(8)]
    assert p.decode(0).bits == (0,) * 8
    with pytest.raises(ProtocolError, match="between 0 and 65535"):
        p.decode(-1)


@given(st.integers(0, 245), st.lists(int16, min_size=6, max_size=6))
def test_program_steps_round_trip(sp, steps):
    words = p.pack_step(sp, steps)
    assert all(-32768 <= w <= 32767 for w in words)
    assert p.unpack_step(words) == (1, sp, steps)
    line = p.qwrite_cmd(7, words)
    assert p.parse_qdump_line(line[len("@QWRITE ") :]) == (7, words)


def test_speed_model():
    assert p.step_period(245) == pytest.approx(0.002)  # ~500 half-steps/s at the top
    periods = [p.step_period(sp) for sp in range(246)]
    assert all(a > b for a, b in zip(periods, periods[1:], strict=False))  # faster with SP
    # affine in 255 - SP
    assert p.step_period(100) - p.step_period(200) == pytest.approx(
        p.step_period(0) - p.step_period(100)
    )
    assert p.move_time(200, [0, -300, 10, 0, 0, 0]) == pytest.approx(300 * p.step_period(200))
    assert p.move_time(200, [0] * 6) == 0
    assert p.close_period(100) > p.step_period(100)
    assert p.wire_time(960) == pytest.approx(1.0)


# --- the edges and the messages (mutation testing found these untested) ----------------------


@pytest.mark.parametrize("rc, ok", [("!", True), ("~", True), (" ", False), ("\x7f", False)])
def test_the_recognition_character_is_printable_ascii_from_bang_to_tilde(rc, ok):
    """'!' (0x21) and '~' (0x7E) are the ends of the range the firmware answers to; space
    and DEL just outside it are refused, the message showing the character."""
    if ok:
        assert p.arm_cmd(rc) == f"@ARM {rc}\r" and p.read_cmd(rc=rc) == f"{rc}READ\r"
    else:
        with pytest.raises(ProtocolError, match=re.escape(f"other than space, got {rc!r}")):
            p.read_cmd(rc=rc)


@pytest.mark.parametrize(
    "parse, line, message",
    [
        (p.parse_status, b"3\r", "a status reply is 0, 1 or 2, got '3'"),
        (p.parse_status, b"\xff\r", r"reply b'\xff\r' is not ASCII"),
        (
            p.parse_read,
            b"1,2,3\r",
            "the @READ data line must be 7 comma-separated integers, got '1,2,3'",
        ),
        (p.parse_read, "0,0,0,0,0,0,1.5", "the @READ data line must be 7 comma-separated"),
        (
            p.parse_qdump_line,
            "0,1,2\r",
            "a @QDUMP line must be 8 comma-separated integers, got '0,1,2'",
        ),
    ],
)
def test_a_bad_reply_is_refused_with_the_line_and_what_it_must_be(parse, line, message):
    """The client shows these to the student when the line garbles a reply: they must say
    which reply it was and what came."""
    with pytest.raises(ProtocolError, match=re.escape(message)):
        parse(line)


@pytest.mark.parametrize("I, ok", [(0, True), (65535, True), (-1, False), (65536, False)])
def test_parse_read_refuses_an_input_word_past_16_bits(I, ok):
    line = f"0,0,0,0,0,0,{I}"
    if ok:
        assert p.parse_read(line).I == I and p.parse_read(line).inputs.key == I >> 8
    else:
        message = f"the @READ input word I must be between 0 and 65535, got {I}"
        with pytest.raises(ProtocolError, match=re.escape(message)):
            p.parse_read(line)


def test_step_counts_and_program_positions_are_named_in_their_messages():
    # check_steps on its own speaks of "steps"; a program step of "positions"
    with pytest.raises(
        ProtocolError, match=re.escape("steps must be 6 integers (one per motor), got 5")
    ):
        p.check_steps([0] * 5)
    message = "positions[5] (grip) must be between -32768 and 32767, got 40000"
    with pytest.raises(ProtocolError, match=re.escape(message)):
        p.pack_step(245, [0, 0, 0, 0, 0, 40000])
    with pytest.raises(ProtocolError, match=re.escape("positions must be 6 integers")):
        p.pack_step(245, [0] * 7)
    for k, name in enumerate(["base", "shoulder", "elbow", "right wrist", "left wrist", "grip"]):
        steps = [0] * 6
        steps[k] = -32769
        with pytest.raises(ProtocolError, match=re.escape(f"steps[{k}] ({name}) must be between")):
            p.check_steps(steps)


def test_unpack_step_refuses_a_step_that_is_not_7_words():
    with pytest.raises(ProtocolError, match=re.escape("a program step is 7 words (w2..w8), got 6")):
        p.unpack_step([0] * 6)
    with pytest.raises(ProtocolError, match=re.escape("got 8")):
        p.unpack_step([0] * 8)
