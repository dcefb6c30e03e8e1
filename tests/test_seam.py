"""The seam between the arm and the jobs above it: a clock, STOP and instruments.

Jobs, widgets, the command line, the kiosk and the speed loop use what every
``Teachmover`` offers (``tmlib.instruments``) and never ask whether a simulator
is behind the port; a real arm (here the scripted fake on a pseudo-terminal)
runs the same code with its instruments absent.
"""

import ast
from pathlib import Path

import numpy as np
import pytest

import tmlib
from tests.fake_arm import fake_arm
from tmlib import Teachmover, cart_cmd
from tmlib.drawing import SHAPES, place, plan_drawing
from tmlib.drawing.job import DrawingJob
from tmlib.errors import BadValue
from tmlib.instruments import INSTRUMENTS, NoInstrument
from tmlib.speed import BangBangController, closed_loop, run_listen_adjust

PACKAGE = Path(tmlib.__file__).parent
#: Where a simulator may be named: the simulator itself, and the client that finds it.
SEAM = {PACKAGE / "client.py"}


def _simulator_uses(source):
    """(line, what) of every use of an attribute called ``simulator`` in code (docstrings,
    which teach the simulator's own API, are strings and do not count)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            named = any(isinstance(s, ast.Attribute) and s.attr == "simulator" for s in sides)
            if named and any(isinstance(s, ast.Constant) and s.value is None for s in sides):
                found.append((node.lineno, "compares .simulator with None"))
                continue
        if isinstance(node, ast.Attribute) and node.attr == "simulator":
            found.append((node.lineno, "uses .simulator"))
    return found


def test_the_simulator_check_finds_what_it_is_meant_to():
    source = (
        "def f(arm):\n"
        '    """>>> arm.simulator.press("STOP")"""\n'
        "    if arm.simulator is not None:\n"
        "        return arm.simulator.ink\n"
    )
    assert _simulator_uses(source) == [
        (3, "compares .simulator with None"),
        (3, "uses .simulator"),
        (4, "uses .simulator"),
    ]


def test_no_module_above_the_seam_asks_whether_there_is_a_simulator():
    # A job that asks which arm it has grows a branch for each; the arm's seam (clock,
    # press_stop, instruments) answers the same questions on any arm.
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path in SEAM or (PACKAGE / "sim") in path.parents:
            continue
        for line, what in _simulator_uses(path.read_text()):
            offenders.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {what}")
    assert not offenders, "use the arm's clock, press_stop() and instruments:\n" + "\n".join(
        offenders
    )


@pytest.fixture
def real_arm():
    """A client on the fake arm's pseudo-terminal: to it, a real arm, reset at Cal Pt--."""
    with fake_arm() as fake, Teachmover(fake.device, pose="Cal Pt--") as arm:
        yield arm, fake


def test_a_real_arm_has_a_wall_clock_and_says_which_instruments_it_lacks(real_arm):
    arm, _ = real_arm
    assert arm.simulator is None
    assert arm.clock.name == "wall clock" and arm.clock.timescale == 1.0
    for name in INSTRUMENTS:
        instrument = getattr(arm, name)
        assert not instrument and not instrument.present
    with pytest.raises(NoInstrument, match="this arm has no ink: .*look at the paper"):
        _ = arm.ink.strokes
    with pytest.raises(NoInstrument, match="no microphone .*pass microphone="):
        arm.microphone.last_recording()
    assert arm.press_stop() is False  # no key a program can press


def test_a_simulated_arm_has_them_all():
    with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        assert all(getattr(arm, name).present for name in INSTRUMENTS)
        assert arm.clock.name == "modelled arm time" and arm.clock.timescale == 0
        t0 = arm.clock.now()
        arm.prel_cart([0, 0, 1, 0, 0, 0])
        assert arm.clock.now() > t0  # model time: the move took some
        assert len(arm.microphone.last_recording()) > 0
        assert np.array_equal(arm.motors.true_steps, arm.simulator.true_steps)
        assert arm.press_stop() is True


def test_a_drawing_job_runs_on_a_real_arm_with_no_instruments(real_arm):
    arm, fake = real_arm
    plan = plan_drawing(place(SHAPES["square"], size=2), start="Cal Pt--")
    report = DrawingJob(arm, plan).run()
    assert report.done == report.total and not report.stopped
    assert report.ink_deviation is None and report.ink_coverage is None
    assert report.lost_steps is None
    assert report.seconds > 0  # the wall clock
    assert list(arm.registers) == fake.registers  # the arm is where the client thinks
    steps = [line for line in fake.sent_since(0) if line.startswith("@STEP")]
    assert len(steps) == report.moves_sent == report.total
    assert repr(report).startswith(f"<JobReport: {report.total} moves in")


def test_stop_on_a_real_arm_ends_the_job_after_the_move_in_progress(real_arm):
    arm, fake = real_arm
    plan = plan_drawing(place(SHAPES["square"], size=2), start="Cal Pt--")
    job = None

    def stop_after_three(done, total):
        if done == 3:
            job.progress = None
            job.stop()  # as a widget's STOP does, between two moves here

    job = DrawingJob(arm, plan, progress=stop_after_three)
    report = job.run()
    assert report.stopped and report.done == 3 and report.moves_sent == 3
    assert len([line for line in fake.sent_since(0) if line.startswith("@STEP")]) == 3
    report = job.resume()
    assert report.done == report.total and not report.stopped


def test_a_speed_controller_on_a_real_arm_needs_a_microphone(real_arm):
    arm, _ = real_arm
    plan = plan_drawing(place(SHAPES["square"], size=2), start="Cal Pt--")
    with pytest.raises(BadValue, match="no microphone .*pass microphone="):
        DrawingJob(arm, plan, controller=BangBangController())


class LoudMicrophone:
    """A microphone that hears the shaking of a fast arm: it starts listening, lets the arm
    run, and returns a signal as loud as the simulator's at SP 245 (RMS 0.02)."""

    def __init__(self):
        self.calls = 0

    def __call__(self, perform):
        recordings = perform()
        self.calls += 1
        assert recordings == []  # a real arm sends no recording down its line
        t = np.arange(2000) / 11025
        return 0.02 * np.sqrt(2) * np.sin(2 * np.pi * 140 * t)


def test_the_speed_loop_runs_on_a_real_arm_with_its_own_microphone(real_arm):
    arm, fake = real_arm
    job = [cart_cmd([9, -2, 0.5, -90, 0, 0]), cart_cmd([9, 2, 0.5, -90, 0, 0])]
    mic = LoudMicrophone()
    controller = BangBangController()
    result = closed_loop(controller, runs=3, job=job, arm=arm, microphone=mic, initial_speed=245)
    assert mic.calls == 3
    assert result.speeds == (245, 239, 239)  # loud at 245: the bang-bang controller slows down
    assert result.lost is None and result.drift is None and result.ink == ()
    assert len(result.seconds) == 3 and all(s > 0 for s in result.seconds)  # wall seconds
    assert list(arm.registers) == fake.registers
    run = run_listen_adjust(arm, iter([None]), 200, microphone=mic)
    assert run.lost is None and run.seconds >= 0
