"""The server behind ``ServerWindow``: meshcat's viewer for a browser tab, on 127.0.0.1.

Run by ``ServerWindow`` as ``python -m tmlib.viz.server [--port N]``. It
serves a page with meshcat's viewer at ``/`` and a websocket at ``/ws``, both
on 127.0.0.1 only, and prints ``web_url=...`` once it listens. Commands come
on standard input as frames (``tmlib.viz.commands.to_frame``); each goes to
every open tab, and a tab that connects later is sent the scene so far. When
standard input closes, because the window closed it or its process ended,
the server stops.

Why not meshcat-python's own server: it listens on every interface (its
``app.listen(port)`` has no address), so anyone on the network could watch or
drive the scene, and it is only stopped by an ``atexit`` hook.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
import threading

import tornado.httpserver
import tornado.netutil
import tornado.web
import tornado.websocket

from .commands import FRAME_HEADER_SIZE, SceneState, frame_lengths, from_frame
from .windows import LOOPBACK, VIEWER_DIR

_FIRST_PORT, _PORTS_TRIED = 7000, 20

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>Teachmover</title>
<style>html, body { margin: 0; height: 100%; overflow: hidden; }
#meshcat-pane { width: 100vw; height: 100vh; }</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script src="main.min.js"></script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
viewer.connect("ws://" + location.host + "/ws");
</script>
</body>
</html>
"""


class _Bridge:
    """The scene so far and the open tabs; runs on the event loop's thread only."""

    def __init__(self):
        self.scene = SceneState()
        self.sockets = set()

    def apply(self, command):
        self.scene.apply(command)
        for socket in list(self.sockets):
            _write(socket, command.data)

    def welcome(self, socket):
        self.sockets.add(socket)
        for command in self.scene.commands():
            _write(socket, command.data)


def _write(socket, data):
    try:
        socket.write_message(data, binary=True)
    except tornado.websocket.WebSocketClosedError:
        pass


class _Page(tornado.web.RequestHandler):
    def get(self):
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.set_header("Cache-Control", "no-store")
        self.write(_PAGE)


class _Socket(tornado.websocket.WebSocketHandler):
    # tornado's default check_origin refuses pages from other sites: kept on purpose.

    def initialize(self, bridge):
        self.bridge = bridge

    def open(self):
        self.bridge.welcome(self)

    def on_close(self):
        self.bridge.sockets.discard(self)


def _bind(port):
    """Listening sockets on 127.0.0.1: ``port``, or the first free one of 7000-7019, or any."""
    if port is not None:
        return tornado.netutil.bind_sockets(port, address=LOOPBACK)
    for candidate in range(_FIRST_PORT, _FIRST_PORT + _PORTS_TRIED):
        try:
            return tornado.netutil.bind_sockets(candidate, address=LOOPBACK)
        except OSError:
            continue
    return tornado.netutil.bind_sockets(0, address=LOOPBACK)


def _read_frames(stream, loop, bridge, done):
    """Read command frames until EOF (on a thread: reading a pipe blocks)."""
    try:
        while True:
            header = stream.read(FRAME_HEADER_SIZE)
            if len(header) < FRAME_HEADER_SIZE:
                break
            body = stream.read(frame_lengths(header))
            command, _ = from_frame(header + body)
            loop.call_soon_threadsafe(bridge.apply, command)
    except (ValueError, OSError) as e:
        print(f"tmlib.viz.server: bad input, stopping: {e}", file=sys.stderr)
    finally:
        loop.call_soon_threadsafe(done.set)


async def _serve(sockets, stream):
    bridge = _Bridge()
    app = tornado.web.Application(
        [
            (r"/", _Page),
            (r"/ws", _Socket, {"bridge": bridge}),
            (r"/(main\.min\.js)", tornado.web.StaticFileHandler, {"path": str(VIEWER_DIR)}),
        ]
    )
    server = tornado.httpserver.HTTPServer(app)
    server.add_sockets(sockets)
    port = sockets[0].getsockname()[1]
    done = asyncio.Event()
    loop = asyncio.get_running_loop()
    threading.Thread(target=_read_frames, args=(stream, loop, bridge, done), daemon=True).start()
    print(f"web_url=http://{LOOPBACK}:{port}/", flush=True)
    await done.wait()
    server.stop()
    for socket in list(bridge.sockets):
        socket.close()


def main(argv=None) -> None:
    """Serve until standard input closes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=None, help="port on 127.0.0.1")
    args = parser.parse_args(argv)
    try:
        sockets = _bind(args.port)
    except OSError as e:
        print(f"cannot listen on {LOOPBACK}:{args.port}: {e}", file=sys.stderr)
        sys.exit(2)
    asyncio.run(_serve(sockets, sys.stdin.buffer))


if __name__ == "__main__":
    main()
