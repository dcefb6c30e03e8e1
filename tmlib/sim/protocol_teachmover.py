"""pyserial's handler for ``teachmover://sim`` URLs: a serial port with the simulator behind it.

pyserial's ``serial.serial_for_url`` looks for a module ``protocol_<scheme>``
in the packages of ``serial.protocol_handler_packages``; importing ``tmlib.sim``
(or ``tmlib.client``) puts ``tmlib.sim`` there. The query string sets the
simulator's options (``tmlib.sim.Simulator``)::

    teachmover://sim?timescale=0&seed=1&lost_steps=0&slip_model=physics&pose=Cal+Pt&pen=1&baud=9600

``timescale`` wall seconds per model second (1 real time, 0 as fast as
possible), ``seed`` of every random draw, ``lost_steps`` and ``pen`` 0 or 1,
``slip_model`` how lost steps are decided (``probability``, the default, or
``physics``: by torque, ``tmlib.sim.world.physics_lost_steps``),
``pose`` the named pose the arm stands at on power-on (``Home``, ``Cal Pt``,
``Cal Pt--``; ``+`` or ``%20`` for the space), ``baud`` the rate its switches
are set to. The port's ``simulator`` attribute is the ``Simulator``; its
``instruments()`` the clock, ink, microphone and the rest that
``tmlib.Teachmover`` offers jobs (``tmlib.instruments``).

>>> import serial, tmlib.sim
>>> port = serial.serial_for_url("teachmover://sim?timescale=0&pose=Cal+Pt", timeout=1)
>>> port.simulator.world.touching()
True
>>> port.close()
"""

from __future__ import annotations

import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException, to_bytes

from .instruments import for_simulator
from .simulator import Simulator

SCHEME = "teachmover"
OPTIONS = ("timescale", "seed", "lost_steps", "slip_model", "pose", "pen", "baud")
_FORMAT = "teachmover://sim[?timescale=1&seed=0&lost_steps=1&pose=Home&pen=1&baud=9600]"


def parse_url(url: str) -> dict:
    """The ``Simulator`` options of a ``teachmover://sim`` URL.

    >>> parse_url("teachmover://sim?timescale=0.5&pose=Cal+Pt--&lost_steps=0")
    {'timescale': 0.5, 'pose': 'Cal Pt--', 'lost_steps': False}
    >>> parse_url("teachmover://sim?slip_model=physics")
    {'slip_model': 'physics'}
    >>> parse_url("teachmover://arm2")
    Traceback (most recent call last):
    ...
    serial.serialutil.SerialException: expected teachmover://sim[?timescale=1&seed=0&\
lost_steps=1&pose=Home&pen=1&baud=9600], got 'teachmover://arm2'
    """
    parts = urllib.parse.urlsplit(url)
    if parts.scheme != SCHEME or parts.netloc != "sim" or parts.path not in ("", "/"):
        raise SerialException(f"expected {_FORMAT}, got {url!r}")
    options = {}
    for name, values in urllib.parse.parse_qs(parts.query, keep_blank_values=True).items():
        if name not in OPTIONS:
            raise SerialException(f"unknown option {name!r} in {url!r}: the options are {OPTIONS}")
        value = values[-1]
        try:
            if name == "timescale":
                options[name] = float(value)
            elif name in ("seed", "baud"):
                options[name] = int(value)
            elif name in ("lost_steps", "pen"):
                if value not in ("0", "1"):
                    raise ValueError("0 or 1")
                options[name] = value == "1"
            else:
                options[name] = value
        except ValueError:
            raise SerialException(f"option {name}={value!r} in {url!r} is not valid") from None
    return options


class Serial(SerialBase):
    """A serial port whose far end is a simulated Teachmover."""

    simulator: Simulator | None = None

    def open(self):
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        try:
            self.simulator = Simulator(**parse_url(self._port))
        except ValueError as e:  # a bad pose name, timescale or slip_model
            raise SerialException(f"{self._port!r}: {e}") from None
        self.is_open = True
        self._reconfigure_port()

    def close(self):
        self.is_open = False
        super().close()

    def instruments(self) -> dict:
        """The simulator's clock and instruments, for ``tmlib.Teachmover``'s seam
        (``tmlib.sim.instruments``)."""
        self._check_open()
        return for_simulator(self.simulator)

    def _reconfigure_port(self):
        if self.simulator is not None and self._baudrate != self.simulator.baud:
            raise SerialException(
                f"the simulated Teachmover's line runs at {self.simulator.baud} baud, "
                f"this port is set to {self._baudrate}"
            )

    def _check_open(self):
        if not self.is_open:
            raise PortNotOpenError()

    @property
    def in_waiting(self):
        self._check_open()
        return self.simulator.waiting()

    def read(self, size=1):
        self._check_open()
        return self.simulator.read(size, self._timeout)

    def write(self, data):
        self._check_open()
        data = to_bytes(data)
        self.simulator.write(data)
        return len(data)

    def reset_input_buffer(self):
        self._check_open()
        self.simulator.take()

    def reset_output_buffer(self):
        self._check_open()

    @property
    def out_waiting(self):
        return 0

    def _update_break_state(self):
        pass

    def _update_rts_state(self):
        pass

    def _update_dtr_state(self):
        pass

    @property
    def cts(self):
        return True

    @property
    def dsr(self):
        return True

    @property
    def ri(self):
        return False

    @property
    def cd(self):
        return True
