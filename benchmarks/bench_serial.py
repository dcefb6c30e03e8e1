"""Serial round trips: ``@READ`` through a pseudo-terminal against the 9600-baud bound.

Goal (serial issue): at real-time pacing, ``Teachmover.read()`` round trips per
second through the pty reach >= 90% of the bound the wire sets: 9600 baud, 10
bits a character, 6 characters out (``@READ\\r``) and 18 back (``1\\r`` and
``0,0,0,0,0,0,254\\r``), so at most 40 round trips a second. Measured with the
simulator in its own process (``tmlib-sim``, as a real arm is) and in this one
(a thread, sharing the interpreter with the client). Then the same with the time
scale off, to show what the client and the simulator cost on their own.

    python -m benchmarks.bench_serial
"""

import contextlib
import os
import signal
import subprocess
import sys
import time

from tmlib import Teachmover, protocol
from tmlib.sim import Simulator
from tmlib.sim.pty import PtyServer

READ_CHARS = len("@READ\r") + len("1\r") + len("0,0,0,0,0,0,254\r")
BOUND = 1.0 / protocol.wire_time(READ_CHARS)  # round trips per second at 9600 baud


@contextlib.contextmanager
def sim_process(timescale):
    """A ``tmlib-sim`` process; yields its device."""
    exe = os.path.join(os.path.dirname(sys.executable), "tmlib-sim")
    command = [exe] if os.path.exists(exe) else [sys.executable, "-m", "tmlib.sim.pty"]
    proc = subprocess.Popen(
        [*command, "--timescale", str(timescale)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL
    )
    try:
        yield proc.stdout.readline().decode().strip()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=5)


@contextlib.contextmanager
def sim_thread(timescale):
    """A simulator served on a pty from a thread of this process; yields its device."""
    with PtyServer(Simulator(timescale=timescale)) as server:
        yield server.device


@contextlib.contextmanager
def sim_url(timescale):
    """No pty at all: pyserial's URL handler; yields the URL."""
    yield f"teachmover://sim?timescale={timescale}"


def reads_per_second(port, seconds):
    with Teachmover(port) as arm:
        for _ in range(3):  # warm up
            arm.read()
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            arm.read()
            n += 1
        return n / (time.perf_counter() - start)


def main(seconds=3.0):
    rows = []
    for label, transport in (("pty, tmlib-sim process", sim_process), ("pty, thread", sim_thread)):
        with transport(1) as port:
            rate = reads_per_second(port, seconds)
        rows.append((f"{label}, real time", rate, BOUND, f"{rate / BOUND:.1%} of the bound"))
    for label, transport in (
        ("pty, tmlib-sim process", sim_process),
        ("pty, thread", sim_thread),
        ("URL handler, no pty", sim_url),
    ):
        with transport(0) as port:
            rate = reads_per_second(port, seconds / 2)
        rows.append((f"{label}, timescale 0", rate, BOUND, f"{rate / BOUND:.1f}x the bound"))
    print(f"@READ round trips per second ({READ_CHARS} characters at 9600 baud 8N1)")
    print(f"{'transport':<38} {'measured/s':>11} {'9600-baud bound/s':>18}  ratio")
    for label, rate, bound, ratio in rows:
        print(f"{label:<38} {rate:>11.1f} {bound:>18.1f}  {ratio}")
    print("goal: real time >= 90% of the bound")
    return rows


if __name__ == "__main__":
    main()
