"""Windows onto a meshcat scene: a recording, and meshcat's viewer in a browser tab.

Every window takes the same command stream (``send_commands``), so an
``ArmView`` can show one scene in several windows at once:

* ``RecordingWindow`` keeps the commands, for tests and headless runs, and
  writes one self-contained HTML file (meshcat's viewer and the scene);
* ``ServerWindow`` starts a small server for a separate browser tab, on
  127.0.0.1 only, and stops it when closed;
* ``NotebookWindow`` (``tmlib.viz.notebook``) shows the viewer in the output
  cell itself.

>>> from tmlib.viz.commands import set_property
>>> w = RecordingWindow()
>>> w.send_commands([set_property("/Grid", "visible", False)])
>>> w
<RecordingWindow: 1 commands, 0 objects>
"""

from __future__ import annotations

import base64
import collections
import json
import os
import queue
import subprocess
import sys
import threading
import weakref
from functools import lru_cache
from html import escape
from pathlib import Path

from .commands import SceneState, to_frame

__all__ = ["RecordingWindow", "ServerWindow", "viewer_js", "static_html", "VIEWER_DIR"]


def _viewer_dir() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("meshcat")
    if spec is None or spec.origin is None:
        raise RuntimeError("tmlib.viz needs meshcat: pip install meshcat")
    return Path(spec.origin).parent / "viewer" / "dist"


#: Where meshcat keeps its browser viewer (three.js and its controls in one UMD script).
VIEWER_DIR = _viewer_dir()


@lru_cache(maxsize=1)
def viewer_js() -> str:
    """The source of meshcat's browser viewer, ``main.min.js`` (about 850 kB).

    >>> viewer_js().startswith("/*! For license information")
    True
    """
    return (VIEWER_DIR / "main.min.js").read_text(encoding="utf-8")


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>html, body {{ margin: 0; height: 100%; overflow: hidden; }}
#meshcat-pane {{ width: 100vw; height: 100vh; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer}
</script>
<script id="scene-commands" type="application/json">{commands}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
JSON.parse(document.getElementById("scene-commands").textContent).forEach(function (text) {{
  var raw = atob(text), bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}});
</script>
</body>
</html>
"""


def static_html(commands, title: str = "Teachmover") -> str:
    """One HTML page holding meshcat's viewer and ``commands``, which it plays on load.

    Needs no server and no network: open it in any browser. The same commands
    give the same page, byte for byte.

    >>> page = static_html([])
    >>> page.startswith("<!DOCTYPE html>"), "MeshCat.Viewer" in page, len(page) > 800_000
    (True, True, True)
    """
    # base64 in JSON has no '<', so nothing in it can end the script element.
    blobs = [base64.b64encode(c.data).decode("ascii") for c in commands]
    return _PAGE.format(title=escape(title), viewer=viewer_js(), commands=json.dumps(blobs))


class RecordingWindow:
    """A window that keeps what it is sent: ``commands`` (all of them, in order)
    and ``scene`` (what a viewer would now show).

    ``to_html`` writes the scene as a static page; it plays any animation.

    >>> from tmlib.viz import ArmView
    >>> view = ArmView(RecordingWindow())
    >>> kinds = [c.kind for c in view.window.commands]
    >>> kinds.count("set_transform") >= 8
    True
    """

    def __init__(self):
        self.commands = []
        self.scene = SceneState()

    def send_commands(self, commands) -> None:
        """Keep ``commands`` (a list of ``Command``).

        >>> from tmlib.viz.commands import delete
        >>> w = RecordingWindow()
        >>> w.send_commands([delete("/a"), delete("/b")])
        >>> [c.path for c in w.commands]
        ['/a', '/b']
        """
        self.commands.extend(commands)
        for c in commands:
            self.scene.apply(c)

    def clear(self) -> None:
        """Forget everything recorded so far.

        >>> from tmlib.viz.commands import delete
        >>> w = RecordingWindow()
        >>> w.send_commands([delete("/a")]); w.clear(); w.commands
        []
        """
        self.commands.clear()
        self.scene = SceneState()

    def to_html(self, path=None, title: str = "Teachmover") -> str:
        """The scene as one self-contained HTML page; also written to ``path`` if given.

        >>> from tmlib.viz import ArmView
        >>> page = ArmView(RecordingWindow()).window.to_html()
        >>> page.count("<script"), "<title>Teachmover</title>" in page
        (3, True)
        """
        page = static_html(self.scene.commands(), title=title)
        if path is not None:
            Path(path).write_text(page, encoding="utf-8")
        return page

    def __repr__(self):
        return (
            f"<RecordingWindow: {len(self.commands)} commands, {len(self.scene.paths())} objects>"
        )


# --- the server window -----------------------------------------------------------------

LOOPBACK = "127.0.0.1"


class ServerWindow:
    """meshcat's viewer in a separate browser tab, served from this machine only.

    Starts ``python -m tmlib.viz.server`` as a child process, listening on
    127.0.0.1 (meshcat-python's own server listens on every interface). The
    page is at ``url``; a tab opened later gets the scene so far. Commands go
    to the server over its standard input, so when this process ends, even
    abruptly, the server sees the pipe close and exits: it cannot be orphaned.
    ``close()`` (or leaving a ``with`` block) stops it and waits for it.

    ``port`` None tries 7000-7019 and then any free port; 0 asks for any.
    The tab must run on the kernel's machine: on JupyterHub, or with a remote
    kernel, use ``NotebookWindow``.

    >>> from tmlib.viz import ArmView
    >>> with ServerWindow(port=0) as server:
    ...     view = ArmView(server)
    ...     server.url.startswith("http://127.0.0.1:")
    True
    >>> server.closed
    True
    """

    def __init__(self, port=None, *, timeout: float = 30.0):
        if port is not None and (not isinstance(port, int) or not 0 <= port <= 65535):
            raise ValueError(f"port must be None or a whole number 0-65535, got {port!r}")
        args = [sys.executable, "-u", "-m", "tmlib.viz.server"]
        if port is not None:
            args += ["--port", str(port)]
        env = dict(os.environ)
        # The child must import this same tmlib, installed or not.
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join(p for p in [root, env.get("PYTHONPATH")] if p)
        self._proc = subprocess.Popen(
            args,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
            start_new_session=True,  # an interrupt (Ctrl-C) in the notebook leaves it running
        )
        self._stderr = collections.deque(maxlen=40)
        self._lines = queue.Queue()
        self._threads = [
            threading.Thread(
                target=_drain, args=(self._proc.stdout, self._lines.put, True), daemon=True
            ),
            threading.Thread(
                target=_drain, args=(self._proc.stderr, self._stderr.append), daemon=True
            ),
        ]
        for t in self._threads:
            t.start()
        self._finalizer = weakref.finalize(self, _stop, self._proc)
        self.url = self._wait_for_url(timeout)

    def _wait_for_url(self, timeout):
        try:
            line = self._lines.get(timeout=timeout)
        except queue.Empty:
            self.close()
            raise RuntimeError(f"the meshcat server did not start within {timeout:g} s") from None
        if line is None or not line.startswith("web_url="):
            self.close()  # also reads the rest of its error output
            raise RuntimeError(f"the meshcat server failed to start: {self._error_text()}")
        return line.removeprefix("web_url=")

    def _error_text(self):
        return " ".join(self._stderr) or "(no message)"

    @property
    def pid(self) -> int:
        """The server process' id."""
        return self._proc.pid

    @property
    def closed(self) -> bool:
        """Whether the server has stopped."""
        return self._proc.poll() is not None

    def send_commands(self, commands) -> None:
        """Send ``commands`` to the server, which passes them to every open tab."""
        if self.closed:
            raise RuntimeError(f"the meshcat server has stopped: {self._error_text()}")
        try:
            self._proc.stdin.write(b"".join(to_frame(c) for c in commands))
            self._proc.stdin.flush()
        except (BrokenPipeError, ValueError, OSError):
            raise RuntimeError(f"the meshcat server has stopped: {self._error_text()}") from None

    def open(self) -> ServerWindow:
        """Open the page in this machine's web browser."""
        import webbrowser

        webbrowser.open(self.url, new=2)
        return self

    def close(self) -> None:
        """Stop the server and wait for it (safe to call twice)."""
        self._finalizer()
        for t in self._threads:
            t.join(timeout=5)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _repr_html_(self):
        url = escape(self.url)
        return f'<a href="{url}" target="_blank">Teachmover 3D view: {url}</a>'

    def __repr__(self):
        state = "closed" if self.closed else f"pid {self.pid}"
        return f"<ServerWindow {self.url} ({state})>"


def _drain(stream, put, mark_end=False):
    """Read a child's output line by line, so it never blocks on a full pipe."""
    for raw in stream:
        put(raw.decode("utf-8", "replace").rstrip("\n"))
    stream.close()
    if mark_end:
        put(None)


def _stop(proc):
    """End the server: close its input (it exits on EOF), then insist."""
    if proc.stdin and not proc.stdin.closed:
        try:
            proc.stdin.close()
        except OSError:
            pass
    for signal_it in (None, proc.terminate, proc.kill):
        if signal_it is not None:
            signal_it()
        try:
            proc.wait(timeout=5)
            return
        except subprocess.TimeoutExpired:
            continue
