"""What the kiosk's notebook runs: the arm the command line chose, and the kiosk on it.

``tmlib kiosk`` starts Voila on ``kiosk.ipynb`` (beside this module) with the
arm's port in the kernel's environment (``TMLIB_KIOSK_PORT``; ``TMLIB_KIOSK_POSE``
where a real arm was reset, ``TMLIB_KIOSK_TIMESCALE`` the simulator's). The
notebook's one cell is ``kiosk_page()``: whatever goes wrong there, the page
shows one sentence and the details go to the operator's terminal.
"""

from __future__ import annotations

import atexit
import html
import logging
import os
import sys
import urllib.parse

__all__ = ["kiosk_page", "open_arm", "SIM_PORT"]

SIM_PORT = "sim"  #: the simulated arm (the default)
log = logging.getLogger("tmlib.kiosk")


def open_arm(port: str = SIM_PORT, pose: str = "Cal Pt--", timescale: float = 1.0):
    """The Teachmover on ``port``: "sim" (the simulator, in real time with
    ``timescale`` 1, standing at ``pose``), a simulator URL (standing at
    ``pose`` unless it names its own), or a serial device (reset at ``pose``).

    >>> with open_arm(timescale=0) as arm:
    ...     arm.port_name, arm.pose, arm.cart_disp().round(2)[:3] + 0
    ('teachmover://sim?timescale=0&pose=Cal+Pt--', 'Cal Pt--', array([2., 0., 3.]))
    >>> with open_arm("teachmover://sim?timescale=0") as arm:
    ...     arm.port_name
    'teachmover://sim?timescale=0&pose=Cal+Pt--'
    """
    from ..client import SIM_URL, Teachmover

    if port == SIM_PORT:
        query = urllib.parse.urlencode({"timescale": timescale, "pose": pose})
        port = f"{SIM_URL}?{query}"
    elif port.startswith(SIM_URL):  # the URL's own pose is the arm's; else it stands at pose
        if "pose" not in urllib.parse.parse_qs(urllib.parse.urlsplit(port).query):
            port += ("&" if "?" in port else "?") + urllib.parse.urlencode({"pose": pose})
        return Teachmover(port)
    return Teachmover(port, pose=pose)


def _log_to_terminal():
    """The kiosk's log goes to the kernel's own stderr (Voila's terminal), never the page."""
    if not log.handlers:
        handler = logging.StreamHandler(sys.__stderr__)
        handler.setFormatter(logging.Formatter("[tmlib kiosk] %(levelname)s %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False


def kiosk_page(environ=None):
    """The kiosk on the arm ``environ`` names (default ``os.environ``), or an HTML
    sentence if it cannot start."""
    import ipywidgets as w

    from .app import Kiosk
    from .turns import SENTENCES

    _log_to_terminal()
    env = os.environ if environ is None else environ
    port = env.get("TMLIB_KIOSK_PORT", SIM_PORT)
    try:
        arm = open_arm(
            port,
            pose=env.get("TMLIB_KIOSK_POSE", "Cal Pt--"),
            timescale=float(env.get("TMLIB_KIOSK_TIMESCALE", "1")),
        )
    except Exception:
        log.exception("cannot open the arm on %s", port)
        text = html.escape(SENTENCES["no arm"])
        return w.HTML(f'<p role="status" style="font-size:32px;margin:40px">{text}</p>')
    atexit.register(arm.close)
    log.info("the kiosk draws on %s", arm.port_name)
    return Kiosk(arm)
