"""A real terminal program (pyserial's miniterm) talking to the ``tmlib-sim`` command.

As the thesis tested its line with HyperTerminal: type ``@CLOSE``, read ``1``.
"""

import os
import signal
import subprocess
import sys
import time

import pexpect
import pytest
import serial

TMLIB_SIM = os.path.join(os.path.dirname(sys.executable), "tmlib-sim")


@pytest.fixture
def sim_device():
    """Start ``tmlib-sim`` and yield the device path it prints on its first line."""
    assert os.path.exists(TMLIB_SIM), "the tmlib-sim script is not installed: pip install -e ."
    proc = subprocess.Popen(
        [TMLIB_SIM, "--timescale", "1", "--seed", "5"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        device = proc.stdout.readline().strip()
        assert device.startswith("/dev/"), device
        assert os.path.exists(device)
        yield device
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C stops it cleanly
        assert proc.wait(timeout=5) == 0
        assert "Ctrl-C stops it" in proc.stderr.read()


def test_miniterm_types_commands_and_reads_replies(sim_device):
    term = pexpect.spawn(
        sys.executable,
        ["-m", "serial.tools.miniterm", sim_device, "9600", "--eol", "CR", "--echo"],
        encoding="ascii",
        timeout=10,
    )
    try:
        term.expect("Quit: Ctrl")
        term.expect("---\r\n")

        def typed(line, reply):
            # typed a character at a time, Enter at the end, as a person would
            for ch in line:
                term.send(ch)
                time.sleep(0.005)
            term.send("\r")
            term.expect_exact(f"{line}\r\n{reply}\r\n")

        typed("@CLOSE", "1")
        typed("@READ", "1\r\n0,0,0,0,0,0,254")
        typed("@STEP 200,150,0,0,0,0,0", "1")
        typed("@READ", "1\r\n150,0,0,0,0,0,254")
        typed("@RESET", "1")
        typed("@HELLO", "0")
        typed("@READ", "1\r\n0,0,0,0,0,0,254")
    finally:
        term.sendcontrol("]")  # miniterm's exit key
        term.expect(pexpect.EOF)
        term.close()


def test_the_first_line_is_only_the_device(sim_device):
    # a script can do: DEV=$(tmlib-sim | head -1); a pyserial program can open it
    with serial.Serial(sim_device, 9600, timeout=2) as port:
        port.write(b"@READ\r")
        assert port.read_until(b"\r") == b"1\r"
        assert port.read_until(b"\r") == b"0,0,0,0,0,0,254\r"


def test_bad_options_are_reported():
    result = subprocess.run(
        [TMLIB_SIM, "--pose", "Kitchen"], capture_output=True, text=True, timeout=20
    )
    assert result.returncode == 2
    assert "unknown pose 'Kitchen'" in result.stderr
