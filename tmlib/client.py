"""A Teachmover on a serial port: the raw commands and the thesis' robot functions.

``Teachmover(port)`` opens the line at 9600 baud, 8N1, no flow control. ``port``
is a device (``"/dev/ttyUSB0"``, ``"COM3"``), any pyserial URL, or None for
the simulated arm (``"teachmover://sim"``, see ``tmlib.sim``), so the same
program runs with no arm and then drives a real one by changing that one
argument. Each reply is read up to its CR against a deadline that allows for
the line's wire time and the move's duration (``tmlib.protocol``'s speed
model), so a dead line raises ``ReplyTimeout`` instead of hanging.

Positions. The arm's registers count half-steps since the last ``@RESET``;
the client knows the named pose the arm was reset at (thesis Figure 6-16:
``Home``, ``Cal Pt``, ``Cal Pt--``), so ``steps`` and ``pabs`` use half-steps
from Home, the frame of ``cart_cmd``: ``arm.pabs(cart_cmd(pose))`` goes to a
pose wherever the registers were zeroed. Every target is checked against the
joint ranges and the workspace before a byte is sent (``Unreachable``).

Errors are ``TmlibError``s (``tmlib.errors``). A request the checks refuse
raises ``Unreachable`` or ``ProtocolError`` (both ValueErrors) before a byte
is sent; what goes wrong on the line raises a ``TeachmoverError`` that names
the command, the port and what arrived: ``CommandRefused`` (reply 0),
``Stopped`` (reply 2 to a motion: the registers are re-read first, so the
client's idea of the position is the arm's), ``ReplyTimeout``, ``BadReply``
(bytes that are not the protocol's, or a reply the command does not have),
``PortError`` (the port cannot be opened, or "the line to the arm is gone":
pyserial, OS and terminal errors, a closed port; every later call says the
same until ``reopen``), ``ApproachFailed``.

A position that is known or marked unknown. After any exchange that did not
end cleanly (no reply in time, a bad reply, bytes nobody asked for), the
client marks the arm's position unknown (``position_known`` is False). The
next command first re-synchronises: it waits, bounded, for the late reply or
for the line to go quiet, drops what came (``late_replies`` keeps it), and
sends ``@READ``, whose data line pairs the replies up again; only then is a
motion computed, from the registers read. If the registers cannot be read,
the motion is refused, nothing is sent, and the error says why. A motion that
returns normally has happened. On a clean line this costs nothing: no extra
byte is sent. ``docs/hardware.md`` draws the states.

>>> with Teachmover("teachmover://sim?timescale=0&pen=0") as arm:
...     arm.pabs(cart_cmd([5, 0, 1, -90, 0, 2]))
...     width = arm.grip()                      # nothing in the hand: it shuts
...     arm.cart_disp().round(2) + 0        # a shut hand is longer (Eqn 22)
array([  5.  ,   0.  ,   0.88, -90.  ,   0.  ,   0.  ])
>>> width
0.0
"""

from __future__ import annotations

import re
import time
import urllib.parse
from collections import deque

import numpy as np
import serial

from . import arm as _arm
from . import joints, kinematics, paths, protocol
from . import sim as _sim  # noqa: F401  (registers teachmover:// with pyserial)
from .errors import (
    ApproachFailed,
    BadReply,
    BadValue,
    CommandRefused,
    PortError,
    ProtocolError,
    ReplyTimeout,
    Stopped,
    TeachmoverError,
    Unreachable,
)
from .instruments import instruments_of
from .kinematics import cart_cmd
from .protocol import TOUCH_INPUT, decode
from .sim.protocol_teachmover import parse_url

__all__ = [
    "Teachmover",
    "TeachmoverError",
    "CommandRefused",
    "Stopped",
    "ReplyTimeout",
    "BadReply",
    "ApproachFailed",
    "PortError",
    "Unreachable",
    "SIM_URL",
    "decode",
]

SIM_URL = _sim.URL  #: the port of ``Teachmover(None)``: the simulator, in real time
DEFAULT_SPEED = 240  #: the fastest speed that stays stable (Chapter 7; the sim agrees)
GRIP_SQUEEZE = 32  #: half-steps past the grip switch for about 1 lb of force (Table 5-1)
APPROACH_STEP = 0.04  #: inches per step of ``approach``: less than the pen's switch travel
APPROACH_DEPTH = 0.25  #: inches below the table top ``approach`` may press the pen
_POLL = 0.05  # seconds per read() call; the deadline is checked between calls
QUIET = 0.1  #: seconds without a byte after which a line that misbehaved counts as quiet
SHOWN = 60  #: bytes of a bad reply shown in an error message
#: Commands the arm answers 2 (stopped by the STOP key), Table 5-2; @RUN is the
#: simulator's assumption (docs/simulator.md), not the manual's.
STOPPABLE = ("STEP", "CLOSE", "RUN")
#: Motor half-steps of one half-step of each Teach Control key (rows B, S, E, P, R,
#: G): the keys uncouple the joints as the thesis' prel does. E turns the hand
#: motor with the elbow so the opening stays (Eqn 5); P turns both wrist motors
#: one way (pitch), R opposite ways (roll).
KEY_MOTORS = np.array(
    [
        [1, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0],
        [0, 0, 1, 0, 0, 1],
        [0, 0, 0, 1, 1, 0],
        [0, 0, 0, 1, -1, 0],
        [0, 0, 0, 0, 0, 1],
    ],
    dtype=np.int64,
)
_EOL = re.compile(rb"[\r\n]")
try:  # what a serial line can raise under pyserial (termios.error is no OSError)
    import termios

    _LINE_ERRORS = (serial.SerialException, OSError, termios.error)
except ImportError:  # pragma: no cover (Windows)
    _LINE_ERRORS = (serial.SerialException, OSError)


def _line_text(line: str) -> str:
    return line.rstrip("\r")


def _shown(data: bytes) -> str:
    """What arrived, cut to a readable length."""
    data = bytes(data)
    return repr(data[:SHOWN]) + (
        f" and {len(data) - SHOWN} more bytes" if len(data) > SHOWN else ""
    )


def _url_pose(port):
    """The named pose a simulator URL stands its arm at (Home if it names none), or None
    for any other port (and a URL the port itself will refuse, saying why)."""
    if not isinstance(port, str) or not port.startswith(f"{SIM_URL.split(':')[0]}:"):
        return None
    try:
        pose = parse_url(port).get("pose", "Home")
        kinematics.named_pose_steps(pose)
    except (serial.SerialException, ValueError):
        return None
    return pose


class Teachmover:
    """A Teachmover on ``port`` (see the module docstring).

    ``pose`` names where the arm was when its registers were last zeroed (at
    power-on or ``@RESET``; default Home); with ``port=None`` the simulated arm
    stands there. A simulator URL's own ``pose`` is the client's, so
    ``Teachmover("teachmover://sim?pose=Cal+Pt")`` knows it is at Cal Pt and
    ``pose=`` is not needed with it (given, it must name the same pose).
    ``speed`` is the SP of moves (0-245, larger is faster); ``timeout`` is the
    slack in seconds added to every reply's expected time.

    Besides its commands, every arm offers what jobs need, the same on a
    simulated and a real one (``tmlib.instruments``): ``clock`` (``now()``:
    model time on the simulator, the monotonic wall clock on a real arm;
    ``timescale``), ``press_stop()``, and the instruments ``ink``,
    ``microphone``, ``motors`` (where the motors truly are), ``blocks`` and
    ``teach_control`` (its keys, and hands that set the arm at a pose), each
    of which a real arm has ``Absent``: false, and saying why when used.

    >>> with Teachmover(pose="Cal Pt") as arm:      # the simulator, in real time
    ...     arm.port_name, arm.simulator.world.touching()
    ('teachmover://sim?pose=Cal%20Pt', True)
    >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
    ...     arm.pose, arm.cart_disp()[:3].round(2) + 0, bool(arm.ink)
    ('Cal Pt', array([5., 0., 0.]), True)
    >>> Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt", pose="Home")
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: pose='Home', but the port teachmover://sim?timescale=0&pose=Cal+Pt \
stands the simulated arm at 'Cal Pt': give the pose once, in the URL
    """

    def __init__(
        self, port=None, *, pose=None, speed=DEFAULT_SPEED, timeout=2.0, trust_cache=False
    ):
        self._url_pose = _url_pose(port)
        if self._url_pose is not None and pose is not None:
            same = np.array_equal(
                kinematics.named_pose_steps(pose), kinematics.named_pose_steps(self._url_pose)
            )
            if not same:
                raise BadValue(
                    f"pose={pose!r}, but the port {port} stands the simulated arm at "
                    f"{self._url_pose!r}: give the pose once, in the URL"
                )
        pose = self._url_pose or pose or "Home"  # the URL's name is the one the arm knows
        self._origin = kinematics.named_pose_steps(pose)
        if port is None:  # the simulated arm, standing where the client is told it stands
            port = SIM_URL if pose == "Home" else f"{SIM_URL}?pose={urllib.parse.quote(pose)}"
            self._url_pose = pose
        self.port_name = str(port)
        self._pose = pose
        self.speed = speed
        self.timeout = float(timeout)
        #: True: ``pabs`` and ``cart_disp`` use the registers last read or moved to
        #: instead of reading them first (one ``@READ`` less per call).
        self.trust_cache = bool(trust_cache)
        self.recognition_char = "@"  # the @ARM character the arm answers to
        self._buf = bytearray()
        self._squeeze = 0  # half-steps the hand motor is driven past the grip switch
        self._program = {}  # step number -> (SP, register targets), for @RUN's deadline
        self._delay = 0  # the arm's @DELAY: it spaces the characters it sends
        self._unknown = "the registers have not been read yet"  # None: the position is known
        self._owed = []  # (command, model seconds) of lines whose reply never came
        self._gone = None  # why the line to the arm is gone, or None
        #: Replies that came after their deadline: (the command they answer, the reply).
        self.late_replies = deque(maxlen=32)
        try:
            self._port = serial.serial_for_url(
                self.port_name,
                baudrate=9600,
                bytesize=serial.EIGHTBITS,
                parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE,
                xonxoff=False,
                rtscts=False,
                timeout=_POLL,
                write_timeout=self.timeout,
            )
        except (serial.SerialException, ValueError) as e:
            raise PortError(
                f"cannot open {self.port_name}: {e} (python -m serial.tools.list_ports lists "
                f"the serial ports; Teachmover(None) is the simulated arm)"
            ) from None
        #: The ``tmlib.sim.Simulator`` behind the port, or None on a real arm: for
        #: teaching the simulator itself; jobs use the seam (``clock``, the instruments).
        self.simulator = getattr(self._port, "simulator", None)
        self._seam()
        self.registers = (0,) * 6
        try:
            self.read()
        except BaseException:
            self._port.close()
            raise

    # --- the line ------------------------------------------------------------------------

    def close(self) -> None:
        """Close the serial port (``with Teachmover(...) as arm:`` does it for you).

        >>> arm = Teachmover("teachmover://sim?timescale=0")
        >>> arm.close()
        >>> arm.read()
        Traceback (most recent call last):
        ...
        tmlib.errors.PortError: the line to the arm is gone (the port was closed): '@READ' \
was not sent on teachmover://sim?timescale=0; arm.reopen() opens it again
        """
        if self._gone is None:
            self._gone = "the port was closed"
        self._port.close()

    def reopen(self) -> None:
        """Open the port again after the line was lost or closed, and re-read the registers.

        On a simulator URL the simulated arm starts afresh, as a real one does
        after a power cycle.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.close()
        ...     arm.reopen()
        ...     arm.position_known
        True
        """
        try:
            if self._port.is_open:
                self._port.close()
            self._port.open()
        except _LINE_ERRORS as e:
            raise PortError(f"cannot open {self.port_name} again: {e}") from None
        self.simulator = getattr(self._port, "simulator", None)
        self._seam()
        if self._url_pose is not None:  # a simulated arm starts afresh where its URL says
            self._origin, self._pose = kinematics.named_pose_steps(self._url_pose), self._url_pose
        self._gone, self._owed, self._buf = None, [], bytearray()
        self._unknown = "the port was reopened"
        self.read()

    def _seam(self) -> None:
        """The clock and instruments the port brings; the rest are ``Absent``."""
        found = instruments_of(self._port)
        #: The arm's clock: ``now()`` in seconds (the simulator's model time; on a real
        #: arm the monotonic wall clock), ``timescale`` wall seconds per arm second.
        self.clock = found["clock"]
        #: The pen's record on the paper (``strokes``, ``clear()``), or ``Absent``.
        self.ink = found["ink"]
        #: The microphone (``last_recording()`` of the last motion, at ``fs``), or ``Absent``.
        self.microphone = found["microphone"]
        #: Where the motors truly are (``true_steps``: lost steps show), or ``Absent``.
        self.motors = found["motors"]
        #: Blocks on the table (``place(width, x, y)``, ``all``), or ``Absent``.
        self.blocks = found["blocks"]
        #: The Teach Control's keys (``press``) and the hands (``set_by_hand``), or ``Absent``.
        self.teach_control = found["teach_control"]

    def press_stop(self) -> bool:
        """Press the STOP key from the host, if this arm lets it: True if the move in
        progress ends now (reply 2), False if only the arm's own key can do that (a real
        arm: a job then stops after the move in progress).

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.press_stop()
        True
        """
        if not self.teach_control:
            return False
        self.teach_control.press("STOP")
        return True

    def __enter__(self) -> Teachmover:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Teachmover({self.port_name!r}, pose={self._pose!r}, speed={self.speed})"

    @property
    def position_known(self) -> bool:
        """False after an exchange that did not end cleanly, until the registers are re-read.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.position_known
        True
        """
        return self._unknown is None and self._gone is None

    def _scale(self) -> float:
        return self.clock.timescale

    def _deadline(self, line: str, seconds: float, reply_chars: int) -> float:
        """Wall seconds to wait for the reply to ``line``: its expected time, with slack."""
        model = seconds + protocol.wire_time(len(line) + reply_chars * (1 + self._delay))
        return self.timeout + 1.5 * model * self._scale()

    def _quiet(self) -> float:
        """Wall seconds of silence that end a reply of unknown length (and a settling wait)."""
        gap = 20 * protocol.wire_time(1 + self._delay) * self._scale()
        return max(QUIET * min(1.0, self._scale()), gap)  # a real arm's timescale is 1

    def _lost(self, command: str, error: Exception):
        """The line failed under ``command``: from now on it is gone."""
        self._gone = f"{type(error).__name__}: {error}"
        self._unknown = f"the line failed during {command!r}"
        return PortError(
            f"the line to the arm is gone: {command!r} on {self.port_name} failed "
            f"({self._gone}); check the cable and the arm's power, then arm.reopen()"
        )

    def _io(self, command: str, action, *args):
        """``action(*args)`` on the port, its pyserial, OS or terminal errors a ``PortError``."""
        try:
            return action(*args)
        except _LINE_ERRORS as e:
            raise self._lost(command, e) from None

    def _receive(self, command: str, block: bool = True) -> bool:
        """Add what has arrived (waiting up to _POLL if ``block``) to the buffer; True if
        anything did."""
        port = self._port

        def some():
            waiting = port.in_waiting
            return port.read(max(1, waiting)) if waiting or block else b""

        data = self._io(command, some)
        self._buf += data
        return bool(data)

    def _next_line(self, command: str, until: float, quiet: float | None = None) -> str | None:
        """The next non-empty reply line (CR, LF or CR LF ends it), by monotonic ``until``.

        With ``quiet``: None once no byte has come for that many seconds."""
        last = time.monotonic()
        while True:
            m = _EOL.search(self._buf)
            if m is not None:
                raw = bytes(self._buf[: m.start()]).strip()
                del self._buf[: m.end()]
                if not raw:
                    continue
                try:
                    return raw.decode("ascii")
                except UnicodeDecodeError:
                    raise BadReply(
                        f"reply {_shown(raw)} to {command!r} on {self.port_name} is not "
                        f"ASCII (noise on the line, or the wrong baud rate?)"
                    ) from None
            now = time.monotonic()
            if quiet is not None and now - last >= quiet:
                return None
            if now > until:
                raise ReplyTimeout(command, self.port_name, self._allowed, bytes(self._buf[:SHOWN]))
            if self._receive(command):
                last = time.monotonic()

    def _status(self, command: str, text: str) -> int:
        try:
            status = protocol.parse_status(text)
        except ProtocolError as e:
            raise BadReply(f"{e}, in reply to {command!r} on {self.port_name}") from None
        word = command[1:].split(" ")[0]
        if status == 2 and word not in STOPPABLE:
            raise BadReply(
                f"reply 2 (stopped) to {command!r} on {self.port_name}: only "
                f"@{', @'.join(STOPPABLE)} answer 2 (Table 5-2)"
            )
        return status

    def _late(self, text: str) -> None:
        """A reply line that came after its command's deadline: credit it to that command."""
        owed = self._owed[0][0] if self._owed else None
        self.late_replies.append((owed, text))
        if owed is None:
            return
        data = "," in text
        # a reply ends with its status; @READ's with its data line after it (or a refusal)
        if (data or text == "0") if owed[1:].startswith("READ") else not data:
            self._owed.pop(0)

    def _settle(self, command: str) -> None:
        """Wait (bounded) for replies still owed and for the line to go quiet; drop it all."""
        owed = sum(s for _, s in self._owed)
        until = time.monotonic() + self.timeout + 1.5 * owed * self._scale()
        quiet, last = self._quiet(), time.monotonic()
        while True:
            # at least once: what is waiting is dropped (no wait for a line that is quiet at once)
            got = self._receive(command, block=bool(self._owed) or quiet > 0)
            now = time.monotonic()
            if got:
                last = now
            while (m := _EOL.search(self._buf)) is not None:
                raw = bytes(self._buf[: m.start()]).strip()
                del self._buf[: m.end()]
                if raw:
                    self._late(raw.decode("ascii", "replace"))
            if now >= until or (not self._owed and not got and now - last >= quiet):
                break
        if self._buf:
            self.late_replies.append((None, bytes(self._buf).decode("ascii", "replace")))
        self._buf.clear()

    def _stray(self) -> bool:
        """True if bytes no command asked for are waiting (then the position is unknown)."""
        if not self._buf and not self._io("the line", lambda: self._port.in_waiting):
            return False
        self._unknown = "bytes no command asked for arrived"
        return True

    def _usable(self, command: str) -> None:
        if self._gone is not None:
            raise PortError(
                f"the line to the arm is gone ({self._gone}): {command!r} was not sent on "
                f"{self.port_name}; arm.reopen() opens it again"
            )

    def _resync(self, command: str, force: bool = False) -> None:
        """Re-read the registers if the position is unknown (or ``force``); refuse
        ``command`` if that fails."""
        self._usable(command)
        if self._unknown is None and not force and not self._stray():
            return
        why = self._unknown or "it is read before every move"
        try:
            self.read()
        except PortError:
            raise
        except TeachmoverError as e:
            raise TeachmoverError(
                f"{command!r} was not sent on {self.port_name}: the arm's position is unknown "
                f"({why}) and re-reading its registers failed: {e}. Check that the arm is on "
                f"and its cable in; arm.read() tries again."
            ) from e

    def _moved_meanwhile(self, command: str, planned) -> TeachmoverError:
        return TeachmoverError(
            f"{command!r} was not sent on {self.port_name}: it was planned from the registers "
            f"{list(planned)}, and re-reading them found {list(self.registers)}; nothing was "
            f"moved: plan the move again from there"
        )

    def _command(self, line: str, *, seconds=0.0, reply_chars=24, wait=0.0, kind="status"):
        """Send ``line``; return its status (and the ``@READ`` or ``@QDUMP`` data).

        ``kind`` is "status", "read" or "qdump". Raises on 0; a 2 is the caller's
        (to the commands that have it). ``seconds`` is the arm's expected time
        (scaled with a simulator's time scale), ``wait`` wall seconds for a
        person (the Teach Control)."""
        command = _line_text(line)
        self._usable(command)
        if self._unknown is not None or self._stray():
            if kind == "read":  # this @READ is the re-synchronisation
                self._settle(command)
            else:
                before = self.registers
                self._resync(command)
                if self.registers != before and command[1:].startswith("STEP"):
                    raise self._moved_meanwhile(command, before)
        owed = sum(s for _, s in self._owed)  # a busy arm answers those first
        self._allowed = self._deadline(line, seconds + owed, reply_chars) + wait
        until = time.monotonic() + self._allowed
        self._io(command, self._port.write, line.encode("ascii"))
        try:
            if kind == "read":
                return self._read_reply(command, until)
            if kind == "qdump":
                return self._qdump_reply(command, until)
            return self._status_reply(command, until)
        except ReplyTimeout:
            self._owed.append((command, seconds))
            self._unknown = f"no reply to {command!r} in time"
            raise
        except BadReply as e:
            self._unknown = f"a bad reply to {command!r}: {e}"
            raise

    def _status_reply(self, command: str, until: float) -> int:
        while True:
            text = self._next_line(command, until)
            if text != command:  # an echo of the line sent (a terminal adapter's) is no reply
                break
        status = self._status(command, text)
        if status == 0:
            raise CommandRefused(command)
        return status

    def _read_reply(self, command: str, until: float) -> protocol.ReadReply:
        status = None
        while True:
            text = self._next_line(command, until)
            if text == command:
                continue
            if "," in text:
                if status is None:
                    raise BadReply(
                        f"the data line {text!r} came before a status, in reply to "
                        f"{command!r} on {self.port_name}"
                    )
                try:
                    reply = protocol.parse_read(text)
                except ProtocolError as e:
                    raise BadReply(f"{e}, in reply to {command!r} on {self.port_name}") from None
                self._unknown, self._owed = None, []
                self.registers = reply.registers
                return reply
            if status is not None:  # two statuses: the first answered a line sent before
                if not self._owed:
                    raise BadReply(
                        f"status {status} then {text!r}, no data line, in reply to "
                        f"{command!r} on {self.port_name}"
                    )
                self._late(str(status))
                status = None
            if self._owed and text in ("0", "2"):  # a reply owed to an earlier line
                self._late(text)
                continue
            if self._status(command, text) == 0:
                raise CommandRefused(command)
            status = 1

    def _qdump_reply(self, command: str, until: float) -> list[str]:
        """The ``@QDUMP`` lines, whether its status comes last (as the manual has it) or first."""
        rows, status = [], None
        while True:
            text = self._next_line(command, until, self._quiet() if status else None)
            if text is None:  # status first, and the line went quiet after the rows
                return rows
            if text == command:
                continue
            if "," in text:
                rows.append(text)
                continue
            if self._status(command, text) == 0:
                raise CommandRefused(command)
            if rows:  # status last
                return rows
            status = 1

    def _motion(self, line: str, seconds: float) -> None:
        if self._command(line, seconds=seconds, reply_chars=2) == 2:
            self.read()
            raise Stopped(_line_text(line), self.registers)

    # --- positions ----------------------------------------------------------------------

    @property
    def pose(self) -> str:
        """The named pose the registers were zeroed at.

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--") as arm:
        ...     arm.pose, arm.registers, arm.cart_disp()[:3].round(2) + 0
        ('Cal Pt--', (0, 0, 0, 0, 0, 0), array([2., 0., 3.]))
        """
        return self._pose

    @property
    def rc(self) -> str:
        """Deprecated name of ``recognition_char`` (kept for one release)."""
        return self.recognition_char

    @rc.setter
    def rc(self, char: str) -> None:
        self.recognition_char = char

    @property
    def speed(self) -> int:
        """SP of the moves (0-245, larger is faster); above 240 the arm loses steps.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.speed = 190
        ...     arm.speed
        190
        """
        return self._speed

    @speed.setter
    def speed(self, sp) -> None:
        self._speed = protocol.check_speed(sp)

    @property
    def steps(self) -> np.ndarray:
        """Half-steps from Home the registers say the motors are at (as ``cart_cmd`` counts).

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     arm.steps
        array([   0, -522, 1159,  384,  384, 1159])
        """
        return self._origin + np.asarray(self.registers, dtype=np.int64)

    def _squeeze_after(self, target, start=None) -> int:
        """The grip's squeeze left after a move from ``start`` (the registers) to register
        ``target``: opening the hand releases it."""
        start = self.registers if start is None else start
        opening = (target[5] - target[2]) - (start[5] - start[2])
        return max(0, self._squeeze - max(0, int(opening)))

    def _check(self, target, below_table=0.0) -> int:
        """Refuse register ``target`` past a range or the workspace; return the squeeze after."""
        squeeze = self._squeeze_after(target)
        home = self._origin + np.asarray(target, dtype=np.int64)
        home[5] += squeeze  # squeezing a block is force, not a position: check the contact
        kinematics.check_steps(home, below_table=below_table)
        return squeeze

    def _plan(self, target, below_table=0.0, split=False) -> list[tuple[int, ...]]:
        """The register targets that take the arm from its registers to ``target`` safely.

        The path of the one ``@STEP`` there is checked (``tmlib.paths``); if it
        leaves the workspace and ``split``, pieces along the straight line between
        the two poses are tried; else ``Unreachable`` names the lowest point."""
        start = self.steps
        start[5] += self._squeeze
        end = self._origin + np.asarray(target, dtype=np.int64)
        end[5] += self._squeeze
        # a pen pressed onto the paper at the start may stay as deep (approach, drawing)
        pressed = min(APPROACH_DEPTH, -float(kinematics.cart_disp(start)[2]))
        allow = max(below_table, pressed) + paths.DIP
        try:
            paths.check_path(start, end, below_table=allow, what="the @STEP")
        except Unreachable:
            pieces = self._straight_pieces(start, end, allow) if split else None
            if pieces is None:
                raise
            return [tuple(int(v) for v in p - self._origin) for p in pieces]
        return [tuple(int(v) for v in target)]

    def _straight_pieces(self, start, end, allow):
        """Register targets (home frame) along the straight line from ``start`` to ``end``
        whose ``@STEP``s each stay in the workspace, or None."""
        p0, p1 = kinematics.cart_disp(np.array([start, end]))
        o0, o1 = start[5] - start[2], end[5] - end[2]
        for n in (2, 4, 8, 16, 32):
            f = np.linspace(0.0, 1.0, n + 1)[1:-1, None]
            try:  # cart_cmd's solution, and its checks but for a pen pressed onto the paper
                mids = _solve(p0 + f * (p1 - p0), "arm")
                kinematics.check_steps(mids, below_table=allow)
            except Unreachable:
                return None  # the straight line itself leaves the workspace
            mids[:, 5] = mids[:, 2] + np.rint(o0 + f[:, 0] * (o1 - o0)).astype(np.int64)
            points = np.vstack([start, mids, end])
            try:
                for a, b in zip(points[:-1], points[1:], strict=True):
                    paths.check_path(a, b, below_table=allow)
            except Unreachable:
                continue
            pieces = points[1:].copy()
            pieces[:, 5] -= self._squeeze
            return pieces
        return None

    def _go(self, pieces, sp, squeeze, out=None) -> None:
        """``@STEP`` to each register target of ``pieces`` in turn (checked already)."""
        start = self.registers
        for k, target in enumerate(pieces):
            here = self.registers
            self._resync("the @STEP")  # stray bytes since the plan: re-read first
            if self.registers != here:
                raise self._moved_meanwhile("the @STEP", here)
            delta = [t - r for t, r in zip(target, self.registers, strict=True)]
            last = k == len(pieces) - 1
            line = protocol.step_cmd(sp, delta, out if last else None, rc=self.recognition_char)
            try:
                self._motion(line, protocol.move_time(sp, delta))
            except Stopped:
                self._squeeze = self._squeeze_after(self.registers, start)  # where it stopped
                raise
            self.registers = tuple(target)
        self._squeeze = squeeze

    # --- the raw commands --------------------------------------------------------------------

    def read(self) -> protocol.ReadReply:
        """``@READ``: the registers and the input word; updates ``registers``.

        After an exchange that did not end cleanly this is the re-synchronisation:
        it waits for the line to settle first, and makes the position known again.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     reply = arm.read()
        >>> reply.registers, reply.inputs.closed(0)   # hand shut: the grip switch is closed
        ((0, 0, 0, 0, 0, 0), True)
        """
        return self._command(protocol.read_cmd(rc=self.recognition_char), kind="read")

    def step(self, steps, speed=None, out=None) -> None:
        """``@STEP``: move the motors by ``steps`` half-steps (relative, raw), at ``speed``.

        The target and the move's joint-interpolated path are checked first
        (nothing is sent for a move into the table, the body or past a range);
        ``Stopped`` if the STOP key ends it. If the position is unknown, the
        registers are re-read first and the move is made from there.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.step([100, -50, 0, 0, 0, 0], speed=200)
        ...     arm.registers
        (100, -50, 0, 0, 0, 0)
        """
        self._step(steps, speed, out)

    def _step(self, steps, speed=None, out=None, squeeze=None) -> None:
        """``step``; a given ``squeeze`` (what the grip's squeeze will be) skips the checks."""
        sp = self.speed if speed is None else speed
        line = protocol.step_cmd(sp, steps, out, rc=self.recognition_char)  # checks the arguments
        self._resync(_line_text(line))
        delta = [int(s) for s in steps]
        target = [r + d for r, d in zip(self.registers, delta, strict=True)]
        pieces = [tuple(target)]
        if squeeze is None:
            squeeze = self._check(target)
            pieces = self._plan(target)
        self._go(pieces, sp, squeeze, out)

    def close_hand(self, speed=None) -> None:
        """``@CLOSE``: close the hand until the grip switch closes, then re-read the registers.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.prel([0, 0, 0, 0, 0, 371])
        ...     arm.close_hand()
        ...     arm.registers
        (0, 0, 0, 0, 0, 0)
        """
        opening = max(self.registers[5] - self.registers[2], 0) + _arm.GRIP_STEPS_PER_INCH * 3
        sp = 245 if speed is None else speed
        line = protocol.close_cmd(speed, rc=self.recognition_char)
        try:
            self._motion(line, opening * protocol.close_period(sp))
        finally:
            self._squeeze = 0
        self.read()

    def reset(self, pose="Home") -> None:
        """``@RESET``: zero the registers (motor current off); the arm stands at ``pose``.

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     arm.reset("Cal Pt")
        ...     arm.cart_disp().round(1) + 0
        array([  5.,   0.,   0., -90.,   0.,   0.])
        """
        origin = kinematics.named_pose_steps(pose)
        self._command(protocol.reset_cmd(rc=self.recognition_char), reply_chars=2)
        self.registers = (0,) * 6
        self._origin, self._pose, self._squeeze = origin, pose, 0

    def set_pendant(self, speed=None, timeout=600.0) -> None:
        """``@SET``: hand control to the Teach Control until REC or MODE is pressed.

        Waits up to ``timeout`` seconds for that, then re-reads the registers.

        >>> import threading
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     def student():                  # at the Teach Control
        ...         while not arm.simulator.firmware.pendant:
        ...             pass
        ...         arm.simulator.jog(0, 50)    # the base key
        ...         arm.simulator.press("REC")
        ...     threading.Thread(target=student).start()
        ...     arm.set_pendant()
        ...     arm.registers
        (50, 0, 0, 0, 0, 0)
        """
        self._command(
            protocol.set_cmd(speed, rc=self.recognition_char), wait=timeout, reply_chars=2
        )
        self._squeeze = 0
        self.read()

    def set_recognition(self, char: str) -> None:
        """``@ARM``: the arm answers to ``char`` instead of ``@`` from now on.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.set_recognition("B")
        ...     arm.read().registers
        (0, 0, 0, 0, 0, 0)
        """
        self._command(protocol.arm_cmd(char, rc=self.recognition_char), reply_chars=2)
        self.recognition_char = char

    def delay(self, n: int) -> None:
        """``@DELAY``: the arm waits ``n`` units between the characters it sends (slow hosts).

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.delay(5)
        ...     arm.simulator.firmware.delay
        5
        """
        self._command(protocol.delay_cmd(n, rc=self.recognition_char), reply_chars=2)
        self._delay = int(n)

    def qwrite(self, n: int, steps, speed=None) -> None:
        """``@QWRITE``: store program step ``n``: go to ``steps`` (half-steps from Home).

        The stored positions are absolute registers; the target is range-checked.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.qwrite(0, [2000, 0, 0, 0, 0, 0])
        Traceback (most recent call last):
        ...
        tmlib.errors.Unreachable: pose [-3.6692, 17.5484, 7.68, 0, 0, 0] needs the base at \
101.8 deg, past its range of -90 to 90 deg (base angle theta1)
        """
        steps = protocol.check_steps(steps, "steps")  # 6 integers, as pabs's p
        sp = self.speed if speed is None else speed
        target = [s - int(o) for s, o in zip(steps, self._origin, strict=True)]
        line = protocol.qwrite_cmd(n, protocol.pack_step(sp, target), rc=self.recognition_char)
        kinematics.check_steps(np.asarray(steps, dtype=np.int64))
        self._command(line, reply_chars=2)
        self._program[int(n)] = (sp, target)

    def qdump(self) -> list[tuple[int, int, int, list[int]]]:
        """``@QDUMP``: the stored program as (step, opcode, SP, register targets) rows.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.qwrite(0, [10, 0, 0, 0, 0, 0], speed=100)
        ...     arm.qdump()
        [(0, 1, 100, [10, 0, 0, 0, 0, 0])]
        """
        line = protocol.qdump_cmd(rc=self.recognition_char)
        lines = self._command(line, kind="qdump", reply_chars=40 * protocol.PROGRAM_STEPS)
        rows = []
        for text in lines:
            try:
                n, words = protocol.parse_qdump_line(text)
            except ProtocolError as e:
                self._unknown = f"a bad reply to {_line_text(line)!r}"
                raise BadReply(
                    f"{e}, in reply to {_line_text(line)!r} on {self.port_name}"
                ) from None
            rows.append((n, *protocol.unpack_step(words)))
        return rows

    def run_program(self, timeout=None) -> None:
        """``@RUN``: run the stored program, then re-read the registers.

        The deadline comes from the steps this client wrote, or ``timeout`` seconds.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.qwrite(0, [100, 0, 0, 0, 0, 0])
        ...     arm.qwrite(1, [0, -100, 0, 0, 0, 0])
        ...     arm.run_program()
        ...     arm.registers
        (0, -100, 0, 0, 0, 0)
        """
        if timeout is None:
            seconds, here = 0.0, list(self.registers)
            for n in sorted(self._program):
                sp, target = self._program[n]
                seconds += protocol.move_time(sp, np.subtract(target, here))
                here = target
            timeout = seconds if self._program else 120.0
        try:
            self._motion(protocol.run_cmd(rc=self.recognition_char), timeout)
        finally:
            self._squeeze = 0
        self.read()

    # --- the thesis' functions ---------------------------------------------------------------

    def pabs(self, p, speed=None, *, fresh=None) -> None:
        """Position absolute (pabs.m): turn the motors until the registers are at ``p``.

        ``p`` is integer half-steps from Home, ``[base, shoulder, elbow, right
        wrist, left wrist, grip]``, as ``cart_cmd`` gives them. As the thesis'
        pabs, it reads the registers first (``@READ``) and moves by the
        difference; ``fresh=False`` (or ``trust_cache``) uses the registers last
        read or moved to instead. The target and the path are checked before
        anything is sent; a move whose joint-interpolated path would dip into
        the table or the body is split into ``@STEP``s along the straight line
        between the two poses where that is safe (the hand still ends at ``p``),
        else refused, naming the lowest point.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.pabs(cart_cmd([5, 0, 0, -90, 0, 0]))
        ...     arm.steps
        array([   0, -522, 1159,  384,  384, 1159])
        """
        p = protocol.check_steps(p, "p")
        fresh = self._reads_first(fresh)
        target = [int(t) - int(o) for t, o in zip(p, self._origin, strict=True)]
        squeeze = self._check(target)
        if self._unknown is None:
            self._plan(target, split=True)  # refuse on what is known: nothing sent
        if fresh:
            self._resync("pabs", force=True)
        else:
            self._resync("pabs")
        squeeze = self._check(target)
        sp = protocol.check_speed(self.speed if speed is None else speed)
        self._go(self._plan(target, split=True), sp, squeeze)

    def prel(self, p, speed=None) -> None:
        """Position relative (prel.m): move as the Teach Control's keys do, ``p`` =
        half-steps of the keys ``[B, S, E, P, R, G]``, the joints uncoupled.

        B, S move the base and shoulder motors; E the elbow, with the hand motor
        following so the opening and the hand's pitch stay; P both wrist motors
        one way (pitch), R opposite ways (roll); G the hand motor (the opening).
        ``step`` is the raw relative motor move.

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     arm.prel([0, 0, 0, 0, 0, 371])   # open the hand an inch
        ...     arm.prel([0, 0, -100, 0, 0, 0])  # the elbow key: the opening stays
        ...     arm.registers, round(float(arm.cart_disp()[5]), 3)
        ((0, 0, -100, 0, 0, 271), 1.0)
        """
        keys = np.array(protocol.check_steps(p, "p"), dtype=np.int64)
        self._step((keys @ KEY_MOTORS).tolist(), speed)

    def cart_disp(self, roll_frame="arm", *, fresh=None) -> np.ndarray:
        """Where the hand is (cart_disp.m): ``[x, y, z, pitch, roll, grip]``.

        Inches and degrees. As the thesis' cart_disp it reads the registers
        first; ``fresh=False`` (or ``trust_cache``) uses those last read or
        moved to. While ``grip`` squeezes a block, the grip is the block's width.

        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     arm.cart_disp().round(3)      # Home, the hand shut
        array([17.928,  0.   ,  7.68 ,  0.   ,  0.   ,  0.   ])
        """
        if self._reads_first(fresh):
            self.read()
        return self._pose_now(roll_frame)

    def _reads_first(self, fresh) -> bool:
        # the thesis' pabs and cart_disp read the registers first, unless told to trust the cache
        return (not self.trust_cache) if fresh is None else bool(fresh)

    def _pose_now(self, roll_frame="arm") -> np.ndarray:
        home = self.steps
        home[5] += self._squeeze
        return kinematics.cart_disp(home, roll_frame)

    def prel_cart(self, d, roll_frame="arm", speed=None) -> None:
        """Cartesian relative move (prel_cart.m): add ``d`` = ``[dx, dy, dz, dpitch,
        droll, dgrip]`` (inches, degrees) to the pose. A dgrip of 0 keeps the hand as it is.

        After ``approach`` the pen may press a little below the table top: moves
        that go no deeper than it already is are allowed, so it can draw there.
        As ``pabs``, a move whose joint path would dip into the table is split
        along the straight line, or refused.

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     arm.prel_cart([0, 0, 2, 0, 0, 0])
        ...     arm.cart_disp().round(2) + 0
        array([  5.,   0.,   2., -90.,   0.,   0.])
        """
        self._resync("prel_cart")
        pressed = min(max(0.0, -float(self._pose_now()[2])), APPROACH_DEPTH)
        self._cart_move(d, roll_frame, speed, below_table=pressed)

    def _cart_move(self, d, roll_frame="arm", speed=None, below_table=0.0) -> None:
        d = np.asarray(d, dtype=float)
        if d.shape != (6,) or not np.isfinite(d).all():
            raise ValueError(
                f"d must be 6 finite numbers [dx, dy, dz, dpitch, droll, dgrip], got {d}"
            )
        self._resync("prel_cart")
        target_pose = self._pose_now(roll_frame) + d
        if below_table == 0:
            home = cart_cmd(target_pose, roll_frame)
        else:  # cart_cmd refuses z < 0: solve here, and let check_steps allow the pen's spring
            home = _solve(target_pose, roll_frame)
        target = home - self._origin
        if d[5] == 0:  # keep the opening (and any squeeze) to the half-step
            target[5] = target[2] + self.registers[5] - self.registers[2]
        elif d[5] < 0 and self._squeeze:
            target[5] -= self._squeeze
        squeeze = self._check(target, below_table)
        pieces = self._plan(target, below_table, split=True)
        sp = protocol.check_speed(self.speed if speed is None else speed)
        self._go(pieces, sp, squeeze)

    def grip(self, speed=None) -> float:
        """Close on a block, measure it, and squeeze it (grip.m); returns its width in inches.

        As the Teach Control's GRIP: ``@CLOSE`` until the grip switch closes,
        read the hand and elbow registers (width = (K6 - K3) / 371 in; x 25.4
        for the thesis' millimetres), then 32 more half-steps of closing for
        about a pound of grip force.

        >>> with Teachmover("teachmover://sim?timescale=0&pen=0&pose=Cal+Pt") as arm:
        ...     arm.prel_cart([0, 0, 0.5, 0, 0, 2])
        ...     arm.blocks.place(1.25, 5, 0)       # the simulator's table (a real arm: by hand)
        ...     round(arm.grip(), 3)
        Block(width=1.25, x=5.0, y=0.0, z=0.0)
        1.248
        """
        self.close_hand()
        k = self.steps
        width = float(k[5] - k[2]) / _arm.GRIP_STEPS_PER_INCH
        sp = self.speed if speed is None else speed
        self._step([0, 0, 0, 0, 0, -GRIP_SQUEEZE], sp, squeeze=GRIP_SQUEEZE)  # force, not position
        return width

    def touching(self) -> bool:
        """True if the pen's touch sensor (input 1, active low) is closed.

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     arm.touching()                 # the pen rests on the paper, unpressed
        False
        """
        return self.read().inputs.closed(TOUCH_INPUT)

    def approach(self, step=APPROACH_STEP, max_travel=2.0, speed=None) -> np.ndarray:
        """Find the paper with the touch-sensor pen (approach.m, v.3); returns the pose.

        "Rise until not touching, then touch, then back off one step": the pen
        ends on the paper with its spring just short of the switch. ``step`` is
        inches per move, ``max_travel`` the most it goes up or down looking.

        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     arm.prel_cart([0, 0, 0.5, 0, 0, 0])
        ...     float(arm.approach()[2].round(2))
        -0.02
        """
        step = float(step)
        if not 0 < step <= 0.5:
            raise ValueError(f"step must be between 0 and 0.5 in, got {step}")
        travel = 0.0
        while self.touching():
            if travel > max_travel:
                raise ApproachFailed(f"the touch sensor stayed closed over {travel:.2f} in of rise")
            self._cart_move([0, 0, step, 0, 0, 0], speed=speed, below_table=APPROACH_DEPTH)
            travel += step
        travel = 0.0
        while not self.touching():
            if travel > max_travel:
                raise ApproachFailed(f"no surface within {max_travel} in below the pen")
            try:
                self._cart_move([0, 0, -step, 0, 0, 0], speed=speed, below_table=APPROACH_DEPTH)
            except Unreachable as e:
                raise ApproachFailed(
                    f"no surface found: the pen reached {APPROACH_DEPTH} in below the table top "
                    f"without closing its touch sensor (input {TOUCH_INPUT}): {e}"
                ) from None
            travel += step
        self._cart_move([0, 0, step, 0, 0, 0], speed=speed, below_table=APPROACH_DEPTH)
        return self.cart_disp(fresh=False)  # the registers its last step moved to


def _solve(pose, roll_frame):
    """The registers cart_cmd would give a pose (or poses), without its refusals."""
    q = kinematics.inverse(_to_si(pose, roll_frame))
    return np.rint(joints.angles_to_steps(q)).astype(np.int64)


def _to_si(pose, roll_frame):
    """A thesis pose (inches, degrees, roll in ``roll_frame``) in the kinematics' units."""
    p = np.array(pose, dtype=float)
    p[..., 3:5] = np.radians(p[..., 3:5])
    if roll_frame == "cartesian":
        p[..., 4] -= np.arctan2(p[..., 1], p[..., 0])  # Eqn 10
    return p
