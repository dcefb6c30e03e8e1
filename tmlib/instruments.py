"""What an arm offers the jobs above it, besides its serial commands: a clock and instruments.

A drawing job, the speed loop and the widgets need more of an arm than its
commands: a clock to time runs by, a way to press STOP, and instruments to
measure with. ``tmlib.Teachmover`` offers the same set on every arm, so no job
asks which arm it has; an instrument the arm does not have is ``Absent``,
which is false and says why when it is used. The simulator's port
(``teachmover://sim``) brings them all (``tmlib.sim.instruments``); a real
arm has a wall clock and none of the instruments (a microphone of your own
goes to the job that listens: ``microphone=``).

=================  ==========================================================
``clock``          ``now()``: the arm's seconds (the simulator's model time);
                   ``timescale``: wall seconds per arm second; ``name``
``ink``            ``strokes``: the pen's (N, 2) paths on the paper, in inches;
                   ``clear()``: a fresh sheet
``microphone``     ``last_recording()``: samples of the last motion command at
                   ``fs`` Hz
``motors``         ``true_steps``: where the motors really are, half-steps from
                   Home (the registers minus the steps lost)
``blocks``         ``place(width, x, y)``: a block on the table; ``all``: where
                   they are
``teach_control``  ``press(key)``: a Teach Control key (STOP ends the move in
                   progress at once); ``set_by_hand(pose)``: the student's
                   hands put the arm at a named pose (after FREE)
=================  ==========================================================

>>> ink = Absent("ink", "a real arm's pen leaves no record the host can read")
>>> bool(ink), ink.present
(False, False)
>>> ink.strokes
Traceback (most recent call last):
...
tmlib.instruments.NoInstrument: this arm has no ink: a real arm's pen leaves no record the \
host can read
"""

from __future__ import annotations

import time

from .errors import TmlibError

__all__ = ["INSTRUMENTS", "Absent", "NoInstrument", "WallClock", "instruments_of"]

#: The instruments every ``Teachmover`` has as attributes, present or ``Absent``.
INSTRUMENTS = ("ink", "microphone", "motors", "blocks", "teach_control")

#: Why a real arm has none of them.
_WHY = {
    "ink": "a real arm's pen leaves no record the host can read (look at the paper)",
    "microphone": "a real arm has no microphone on its line: pass microphone= to the job",
    "motors": "a real arm's motors have no encoders: only the registers are known",
    "blocks": "a real arm's blocks are put on the table by hand",
    "teach_control": "a program cannot press a real arm's Teach Control keys or move it by hand",
}


class NoInstrument(TmlibError, AttributeError):
    """An instrument the arm does not have was used; the message says which and why."""


class Absent:
    """An instrument this arm does not have: false, and every use says why.

    >>> Absent("motors", "no encoders")
    <no motors: no encoders>
    """

    present = False

    def __init__(self, name: str, why: str):
        self.name, self.why = name, why

    def __bool__(self) -> bool:
        return False

    def __getattr__(self, attr):
        if attr.startswith("__"):  # copy, pickle and friends look for these
            raise AttributeError(attr)
        raise NoInstrument(f"this arm has no {self.name}: {self.why}")

    def __repr__(self) -> str:
        return f"<no {self.name}: {self.why}>"


class WallClock:
    """The clock of a real arm: the computer's monotonic seconds, one per arm second.

    >>> clock = WallClock()
    >>> clock.name, clock.timescale, clock.now() <= clock.now()
    ('wall clock', 1.0, True)
    """

    present = True
    timescale = 1.0
    name = "wall clock"

    def now(self) -> float:
        return time.monotonic()

    def __repr__(self) -> str:
        return "<the wall clock>"


def instruments_of(port) -> dict:
    """The clock and instruments a serial ``port`` brings (its ``instruments()``, if it
    has one, as ``teachmover://sim`` ports do), the rest ``Absent``.

    >>> found = instruments_of(object())     # a port with none: a real arm's
    >>> found["clock"], found["ink"]
    (<the wall clock>, <no ink: a real arm's pen leaves no record the host can read (look at \
the paper)>)
    """
    offered = getattr(port, "instruments", None)
    offered = dict(offered()) if callable(offered) else {}
    found = {"clock": offered.pop("clock", None) or WallClock()}
    for name in INSTRUMENTS:
        found[name] = offered.pop(name, None) or Absent(name, _WHY[name])
    if offered:
        raise ValueError(f"the port offers instruments tmlib does not know: {sorted(offered)}")
    return found
