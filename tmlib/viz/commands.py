"""Meshcat commands, packed the way meshcat's browser viewer reads them.

The viewer (``meshcat/viewer/dist/main.min.js``) takes one msgpack-packed map
per command in ``viewer.handle_command_bytearray(bytes)``: ``set_object``,
``set_transform``, ``set_property``, ``set_animation`` or ``delete``, each with
a scene path such as ``/teachmover/arm/hand``. A ``Command`` keeps those bytes
together with the kind and path, so every window (widget, server, recording)
can forward the same bytes without unpacking them.

``SceneState`` is what a viewer holds after a stream of commands: the latest
object, transform and properties of each path. A window replays it to a viewer
that connects late, and the static HTML export is built from it.

>>> c = set_transform("/a", np.eye(4))
>>> c.kind, c.path, c.unpack()["matrix"][:5]
('set_transform', '/a', [1.0, 0.0, 0.0, 0.0, 0.0])
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
import umsgpack

__all__ = [
    "KINDS",
    "Command",
    "set_object",
    "set_transform",
    "set_property",
    "set_animation",
    "delete",
    "TransformPacker",
    "SceneState",
    "split_path",
    "float32_array",
]

KINDS = ("set_object", "set_transform", "set_property", "set_animation", "delete")


@dataclass(frozen=True, slots=True)
class Command:
    """One meshcat command: its kind, scene path, property name and packed bytes.

    ``data`` is exactly what ``viewer.handle_command_bytearray`` takes;
    ``key`` is the property name of a ``set_property`` (empty otherwise).

    >>> delete("/teachmover/ink")
    Command(kind='delete', path='/teachmover/ink', key='', data=b'...')
    """

    kind: str
    path: str
    key: str
    data: bytes

    def unpack(self) -> dict:
        """The command as the viewer sees it, a dict (for tests and debugging).

        >>> set_property("/Grid", "visible", False).unpack()
        {'type': 'set_property', 'path': '/Grid', 'property': 'visible', 'value': False}
        """
        return umsgpack.unpackb(self.data)

    def __repr__(self):  # the bytes are long and unreadable: show their size only
        return f"Command(kind={self.kind!r}, path={self.path!r}, key={self.key!r}, data=b'...')"


def split_path(path: str) -> tuple[str, ...]:
    """A scene path's names, as the viewer splits it (empty names dropped).

    >>> split_path("/teachmover/arm/hand")
    ('teachmover', 'arm', 'hand')
    >>> split_path("/")
    ()
    """
    if not isinstance(path, str) or not path.startswith("/"):
        raise ValueError(f"a scene path is a string starting with '/', got {path!r}")
    return tuple(name for name in path.split("/") if name)


def _command(kind, path, body, key=""):
    split_path(path)  # checks it
    return Command(kind, path, key, umsgpack.packb({"type": kind, "path": path, **body}))


def float32_array(values) -> umsgpack.Ext:
    """A flat Float32Array for the viewer (msgpack extension type 0x17).

    >>> float32_array([1.0, 2.0]).type
    23
    """
    a = np.ascontiguousarray(values, dtype="<f4").ravel()
    return umsgpack.Ext(0x17, a.tobytes())


def set_object(path: str, obj: dict) -> Command:
    """Put a three.js object (JSON, see ``tmlib.viz.threejs``) at ``path``.

    >>> set_object("/box", {"object": {}}).unpack()["type"]
    'set_object'
    """
    return _command("set_object", path, {"object": obj})


def _matrix_list(matrix):
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise ValueError(f"a transform is a finite 4x4 matrix, got shape {m.shape}")
    return m.T.ravel().tolist()  # the viewer takes matrices column by column


def set_transform(path: str, matrix) -> Command:
    """Set the 4x4 transform of the node at ``path`` (relative to its parent).

    >>> set_transform("/a", np.diag([2.0, 2, 2, 1])).unpack()["matrix"][:6]
    [2.0, 0.0, 0.0, 0.0, 0.0, 2.0]
    """
    return _command("set_transform", path, {"matrix": _matrix_list(matrix)})


def set_property(path: str, key: str, value) -> Command:
    """Set a property (``visible``, ``position``, ``color``...) of the object at ``path``.

    >>> set_property("/Axes", "visible", False).key
    'visible'
    """
    if not isinstance(key, str) or not key:
        raise ValueError(f"a property name is a non-empty string, got {key!r}")
    return _command("set_property", path, {"property": key, "value": value}, key=key)


def set_animation(clips: list, play: bool = True, repetitions: int = 1) -> Command:
    """Load animation clips (``[{"path": ..., "clip": ...}]``) into the viewer's player.

    >>> set_animation([], play=False).unpack()["options"]
    {'play': False, 'repetitions': 1}
    """
    if not isinstance(repetitions, int) or repetitions < 1:
        raise ValueError(f"repetitions must be a whole number >= 1, got {repetitions!r}")
    return Command(
        "set_animation",
        "",
        "",
        umsgpack.packb(
            {
                "type": "set_animation",
                "animations": clips,
                "options": {"play": bool(play), "repetitions": repetitions},
                "path": "",
            }
        ),
    )


def delete(path: str) -> Command:
    """Delete the node at ``path`` and everything under it.

    >>> delete("/a").unpack()
    {'type': 'delete', 'path': '/a'}
    """
    return _command("delete", path, {})


class TransformPacker:
    """``set_transform`` commands for a fixed list of paths, packed in one go.

    Posing the arm sends the same paths again and again, so the msgpack bytes
    before the matrix are built once per path and the 16 numbers of every
    matrix are packed together with numpy. The bytes are the same as
    ``set_transform(path, matrix)`` gives.

    >>> packer = TransformPacker(["/a", "/b"])
    >>> cs = packer.pack(np.stack([np.eye(4), 2 * np.eye(4)]))
    >>> cs[1] == set_transform("/b", 2 * np.eye(4))
    True
    """

    def __init__(self, paths):
        self.paths = tuple(paths)
        self._prefixes = []
        for path in self.paths:
            split_path(path)
            probe = umsgpack.packb({"type": "set_transform", "path": path, "matrix": [0.5] * 16})
            # The tail is 16 float64s, each a 0xcb marker and 8 bytes.
            self._prefixes.append(probe[: -16 * 9])
        self._cells = np.zeros((len(self.paths), 16), dtype=[("tag", "u1"), ("value", ">f8")])
        self._cells["tag"] = 0xCB

    def pack(self, matrices) -> list[Command]:
        """One command per path for matrices of shape (len(paths), 4, 4)."""
        m = np.asarray(matrices, dtype=float)
        if m.shape != (len(self.paths), 4, 4):
            raise ValueError(f"expected {len(self.paths)} 4x4 matrices, got shape {m.shape}")
        if not np.isfinite(m).all():
            raise ValueError("a transform must be finite numbers, got NaN or infinity")
        cells = self._cells
        cells["value"] = m.transpose(0, 2, 1).reshape(len(self.paths), 16)
        raw = cells.tobytes()
        step = 16 * 9
        return [
            Command("set_transform", path, "", prefix + raw[i * step : (i + 1) * step])
            for i, (path, prefix) in enumerate(zip(self.paths, self._prefixes, strict=True))
        ]


# --- the scene a viewer holds --------------------------------------------------------


class _Node:
    __slots__ = ("children", "object", "transform", "properties")

    def __init__(self):
        self.children: dict[str, _Node] = {}
        self.object: Command | None = None
        self.transform: Command | None = None
        self.properties: dict[str, Command] = {}


class SceneState:
    """The scene after a stream of commands, kept as the viewer keeps it.

    Each path holds its latest object, transform and properties; ``delete``
    drops a path with everything under it; the last animation is kept.
    ``commands()`` lists what rebuilds the scene in a fresh viewer: objects,
    properties and transforms path by path, in the order they first
    appeared, then the animation.

    >>> s = SceneState()
    >>> for c in [set_transform("/a", np.eye(4)), set_transform("/a", 2 * np.eye(4)),
    ...           set_property("/b", "visible", False), delete("/b")]:
    ...     s.apply(c)
    >>> [(c.kind, c.path) for c in s.commands()]
    [('set_transform', '/a')]
    """

    def __init__(self):
        self._root = _Node()
        self.animation: Command | None = None

    def apply(self, command: Command) -> None:
        """Update the scene with one command."""
        kind = command.kind
        if kind == "set_animation":
            self.animation = command
            return
        names = split_path(command.path)
        if kind == "delete":
            self._delete(names)
            return
        node = self._root
        for name in names:
            child = node.children.get(name)
            if child is None:
                child = node.children[name] = _Node()
            node = child
        if kind == "set_transform":
            node.transform = command
        elif kind == "set_object":
            node.object = command
            # The viewer puts the object at path/<object>: its old properties go with it.
            inner = node.children.get("<object>")
            if inner is not None:
                inner.properties.clear()
        elif kind == "set_property":
            node.properties[command.key] = command
        else:
            raise ValueError(f"unknown command kind {kind!r}: the kinds are {KINDS}")

    def _delete(self, names):
        if not names:
            self._root = _Node()
            self.animation = None
            return
        node = self._root
        for name in names[:-1]:
            node = node.children.get(name)
            if node is None:
                return
        node.children.pop(names[-1], None)

    def commands(self) -> list[Command]:
        """The commands that rebuild this scene, in replay order."""
        out = []
        stack = [self._root]
        while stack:
            node = stack.pop()
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties.values())
            if node.transform is not None:
                out.append(node.transform)
            stack.extend(reversed(node.children.values()))
        if self.animation is not None:
            out.append(self.animation)
        return out

    def paths(self) -> list[str]:
        """Paths that hold an object, in replay order.

        >>> s = SceneState(); s.apply(set_object("/a/b", {}))
        >>> s.paths()
        ['/a/b']
        """
        return [c.path for c in self.commands() if c.kind == "set_object"]


# --- frames for a byte stream (the server process reads them from its stdin) --------

_FRAME = struct.Struct(">BHHI")  # kind, path length, key length, data length


def to_frame(command: Command) -> bytes:
    """A command as bytes for a pipe: a fixed header, the path, the key, the data.

    >>> from_frame(to_frame(delete("/a")))[0] == delete("/a")
    True
    """
    path, key = command.path.encode(), command.key.encode()
    header = _FRAME.pack(KINDS.index(command.kind), len(path), len(key), len(command.data))
    return header + path + key + command.data


def from_frame(buffer: bytes, offset: int = 0) -> tuple[Command, int]:
    """The command at ``offset`` in ``buffer`` and the offset after it.

    >>> frame = to_frame(delete("/a"))
    >>> from_frame(frame + frame, len(frame))[1] == 2 * len(frame)
    True
    """
    kind, n_path, n_key, n_data = _FRAME.unpack_from(buffer, offset)
    start = offset + _FRAME.size
    path = buffer[start : start + n_path].decode()
    key = buffer[start + n_path : start + n_path + n_key].decode()
    data_start = start + n_path + n_key
    end = data_start + n_data
    if end > len(buffer):
        raise ValueError("the frame is cut short")
    return Command(KINDS[kind], path, key, bytes(buffer[data_start:end])), end


FRAME_HEADER_SIZE = _FRAME.size


def frame_lengths(header: bytes) -> int:
    """How many bytes follow a frame header (path, key and data together).

    >>> frame = to_frame(delete("/a"))
    >>> frame_lengths(frame[:FRAME_HEADER_SIZE]) == len(frame) - FRAME_HEADER_SIZE
    True
    """
    _, n_path, n_key, n_data = _FRAME.unpack(header)
    return n_path + n_key + n_data
