"""The simulated arm's clock and instruments, as ``tmlib.Teachmover`` offers them to jobs.

A ``teachmover://sim`` port hands these to the client (``Serial.instruments``);
``tmlib.instruments`` lists what each offers, and what a real arm has instead.
Each is a thin view of one ``Simulator``: the simulator stays the one place
that knows the world.

>>> from tmlib.sim import Simulator
>>> found = for_simulator(Simulator(timescale=0, pose="Cal Pt"))
>>> found["teach_control"].set_by_hand("Cal Pt--")     # the pen in the air: no dot
False
>>> found["motors"].true_steps
array([    0, -1191,  1176,   384,   384,  1176])
"""

from __future__ import annotations

import numpy as np

from ..kinematics import named_pose_steps
from .simulator import Simulator
from .world import SAMPLE_RATE, Block

__all__ = ["SimClock", "SimInk", "SimMicrophone", "SimMotors", "SimBlocks", "SimTeachControl"]


class _View:
    present = True

    def __init__(self, simulator: Simulator):
        self.simulator = simulator

    def __bool__(self) -> bool:
        return True

    def __repr__(self) -> str:
        return f"<the simulator's {type(self).__name__[3:].lower()}>"


class SimClock(_View):
    """Model time: ``now()`` seconds since the simulator started; ``timescale`` wall
    seconds per model second (0: as fast as the computer goes).

    >>> sim = Simulator(timescale=0)
    >>> sim.write(b"@STEP 245,500,0,0,0,0,0\\r")
    >>> clock = SimClock(sim)
    >>> round(clock.now(), 3), clock.timescale, clock.name
    (1.027, 0.0, 'modelled arm time')
    """

    name = "modelled arm time"

    def now(self) -> float:
        return self.simulator.model_time

    @property
    def timescale(self) -> float:
        return self.simulator.timescale


class SimInk(_View):
    """The pen's strokes on the simulated paper (``Simulator.ink``); ``clear()`` a fresh sheet.

    >>> sim = Simulator(timescale=0, pose="Cal Pt")
    >>> sim.write(b"@STEP 200,100,0,0,0,0,0\\r")
    >>> ink = SimInk(sim)
    >>> [s.shape for s in ink.strokes]
    [(52, 2)]
    >>> ink.clear()
    >>> ink.strokes
    []
    """

    @property
    def strokes(self) -> list[np.ndarray]:
        return self.simulator.ink

    def clear(self) -> None:
        with self.simulator.lock:
            self.simulator.world.clear_ink()


class SimMicrophone(_View):
    """The simulated microphone: ``last_recording()`` of the last motion command at ``fs``.

    >>> sim = Simulator(timescale=0)
    >>> sim.write(b"@STEP 245,1000,0,0,0,0,0\\r")       # 2 s
    >>> mic = SimMicrophone(sim)
    >>> len(mic.last_recording()) / mic.fs
    2.0
    """

    fs = SAMPLE_RATE

    def last_recording(self) -> np.ndarray:
        return self.simulator.last_audio


class SimMotors(_View):
    """Where the simulated motors really are: ``true_steps`` (half-steps from Home).

    >>> sim = Simulator(timescale=0, seed=2)
    >>> sim.write(b"@STEP 245,3000,0,0,0,0,0\\r")
    >>> int(SimMotors(sim).true_steps[0]), sim.registers[0]    # 63 half-steps lost
    (2937, 3000)
    """

    @property
    def true_steps(self) -> np.ndarray:
        return self.simulator.true_steps


class SimBlocks(_View):
    """The simulated table's blocks: ``place(width, x, y)``, and ``all`` where they are.

    >>> blocks = SimBlocks(Simulator(timescale=0))
    >>> blocks.place(1.5, 6, 0)
    Block(width=1.5, x=6.0, y=0.0, z=0.0)
    >>> len(blocks.all)
    1
    """

    def place(self, width: float, x: float, y: float) -> Block:
        return self.simulator.place_block(width, x, y)

    @property
    def all(self) -> list[Block]:
        return self.simulator.blocks


class SimTeachControl(_View):
    """The simulated Teach Control, and the student's hands beside it.

    ``press(key)`` presses a key (``Simulator.press``: STOP ends the move in
    progress at once). ``set_by_hand(pose)`` puts the arm at a named pose, as
    hands do after FREE (the motors are off): the stroke the pen was drawing
    ends there, and a pen that lands on the paper leaves one dot
    (``World.set_by_hand``); it returns True if it did.

    >>> sim = Simulator(timescale=0)
    >>> SimTeachControl(sim).set_by_hand("Cal Pt")
    True
    >>> sim.world.pose().round(2)[:3] + 0, [s.shape for s in sim.ink]
    (array([5., 0., 0.]), [(1, 2)])
    """

    def press(self, key: str) -> None:
        self.simulator.press(key)

    def set_by_hand(self, pose: str) -> bool:
        steps = named_pose_steps(pose)
        with self.simulator.lock:
            world = self.simulator.world
            world.set_by_hand(steps)
            return world.touching()


def for_simulator(simulator: Simulator) -> dict:
    """The clock and every instrument of ``simulator``, by the names ``Teachmover`` gives them.

    >>> sorted(for_simulator(Simulator(timescale=0)))
    ['blocks', 'clock', 'ink', 'microphone', 'motors', 'teach_control']
    """
    return {
        "clock": SimClock(simulator),
        "ink": SimInk(simulator),
        "microphone": SimMicrophone(simulator),
        "motors": SimMotors(simulator),
        "blocks": SimBlocks(simulator),
        "teach_control": SimTeachControl(simulator),
    }
