"""``ArmView``: the Teachmover on its table, posed, inking and animated.

An ``ArmView`` builds meshcat commands and hands the same commands to every
window it has: the in-notebook widget, the local server, a recording (see
``tmlib.viz.windows``). With no window given it records, so a notebook runs
headless. The scene is in inches under ``/teachmover``, scaled to metres for
meshcat's camera and lights; the arm's base is meshcat's origin.

>>> from tmlib.viz import ArmView
>>> view = ArmView()                          # a RecordingWindow
>>> view.show_named("Cal Pt")
>>> view.pose.round(3)
array([ 0.   ,  0.464, -1.751, -1.571,  0.   ,  0.   ])
>>> view.tool_point().round(2) + 0             # the pen's tip, on the paper
array([5., 0., 0.])
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .. import arm, joints, kinematics
from . import commands as cmd
from . import threejs
from .describe import motion_texts
from .model import PART_NAMES, arm_transforms, joint_vectors, part_shapes
from .windows import RecordingWindow

__all__ = ["ArmView", "ROOT", "INCH", "PEN_CONTACT", "SHEET_CENTER", "SHEET_SIZE"]

ROOT = "/teachmover"
INCH = 0.0254  #: metres per inch: meshcat's camera and lights are set up for metres
#: The pen's tip inks when it is this close to the paper (inches); the thesis'
#: pen is spring-loaded, so a tip a little below the paper still just touches it.
PEN_CONTACT = 0.02
#: The calibration sheet: US letter, long side across the arm, Cal Pt (5, 0) on it.
SHEET_CENTER = (6.25, 0.0)
SHEET_SIZE = (8.5, 11.0)
_INK_LIFT = 0.008  # ink and grid lines float this far above the paper, against z-fighting
_MAX_MOVE_FRAMES = 600  # a move longer than this many frames is shown at a lower rate
_MAX_INK_PIECES = 120  # an animated job's ink appears in at most this many pieces
_TRAIL_PIECE = 64  # segments in one piece of the live trail: a pose re-sends one piece only

_PEN = PART_NAMES.index("pen")
_CAMERA = "/Cameras/default/rotated/<object>"
# The camera's place in meshcat's y-up camera frame (metres): front right, above.
_CAMERA_POSITION = [0.55, 0.42, 0.6]


def _paths():
    return [f"{ROOT}/arm/{part}" for part in PART_NAMES]


class ArmView:
    """The arm in meshcat, shown in one or more windows at once.

    ``windows`` are ``NotebookWindow``, ``ServerWindow`` or ``RecordingWindow``
    objects (a ``RecordingWindow`` if none). ``pen`` puts the pen in the
    hand, ``sheet`` lays the calibration sheet on the table. With ``trail``,
    each move between two poses with the pen on the paper (``show_pose``,
    ``show_steps``...) leaves ink, as the real pen would. The arm starts at
    Home.

    >>> view = ArmView(pen=False, sheet=False)
    >>> len(view.window.commands) > 10
    True
    """

    def __init__(self, *windows, pen=True, sheet=True, trail=True):
        self.windows = list(windows) if windows else [RecordingWindow()]
        self.scene = cmd.SceneState()
        self.trail = bool(trail and pen)
        self._packer = cmd.TransformPacker(_paths())
        self._ink_count = self._job_count = self._trail_count = 0
        self._trail = []  # points of the trail piece being drawn, in pairs
        self._hidden_ink = []  # ink the last animation hides until the pen gets there
        self.pose = np.zeros(6)
        self._emit(self._setup(pen))
        if sheet:
            self.show_sheet()
        self.show_pose(self.pose)

    # --- windows -----------------------------------------------------------------------

    @property
    def window(self):
        """The first window (the one a notebook cell displays)."""
        return self.windows[0]

    def add_window(self, window) -> None:
        """Show this scene in one more window too (it gets the scene so far).

        >>> view = ArmView()
        >>> late = RecordingWindow()
        >>> view.add_window(late)
        >>> late.scene.commands() == view.window.scene.commands()
        True
        """
        window.send_commands(self.scene.commands())
        self.windows.append(window)
        if hasattr(window, "describe"):
            window.describe(motion_texts(self.pose[None], 1.0))

    def _emit(self, commands):
        for c in commands:
            self.scene.apply(c)
        for w in self.windows:
            w.send_commands(commands)

    def _describe(self, frames, fps=1.0):
        """Tell the windows with a text alternative (``describe``: a notebook view's)
        what the arm does: the poses ``frames`` at ``fps``, or None, it stopped."""
        speaking = [w for w in self.windows if hasattr(w, "describe")]
        if not speaking:
            return
        timeline = None if frames is None else motion_texts(frames, fps)
        for w in speaking:
            w.describe(timeline)

    def _ipython_display_(self):
        from IPython.display import display

        display(self.window)

    # --- the scene ---------------------------------------------------------------------

    def _setup(self, pen):
        out = [
            cmd.set_transform(ROOT, np.diag([INCH, INCH, INCH, 1.0])),
            # meshcat's 20 m grid and 0.5 m axes would cut through the table.
            cmd.set_property("/Grid", "visible", False),
            cmd.set_property("/Axes", "visible", False),
            cmd.set_property(_CAMERA, "position", _CAMERA_POSITION),
            cmd.set_object(f"{ROOT}/table", _table()),
            cmd.set_object(f"{ROOT}/axes", _triad(f"{ROOT}/axes", 4.0)),
        ]
        for part, path in zip(PART_NAMES, _paths(), strict=True):
            out += [cmd.set_object(p, obj) for p, obj in part_shapes(part, path)]
        if not pen:
            out.append(cmd.set_property(f"{ROOT}/arm/pen", "visible", False))
        return out

    def look_at(self, target, camera) -> None:
        """Point every window's camera at ``target`` from ``camera`` (inches, arm frame).

        The mouse then orbits the view about ``target``. A narrow window, such
        as the sketch pad's, needs the camera farther back than the default
        (front right of the base, about 35 in away, looking at the base).
        meshcat's camera always looks at meshcat's origin (this viewer has no
        command to move its target), so the scene is shifted to put ``target``
        there.

        >>> view = ArmView()
        >>> view.look_at(target=(8, 0, 4), camera=(30, -30, 24))
        >>> [c.unpack()["path"] for c in view.window.commands[-2:]]
        ['/teachmover', '/Cameras/default/rotated/<object>']
        >>> view.window.commands[-1].unpack()["value"]   # y up, metres, from the target
        [0.5588, 0.508, 0.762]
        """
        target, camera = (np.asarray(v, dtype=float) for v in (target, camera))
        if target.shape != (3,) or camera.shape != (3,):
            raise ValueError("target and camera are (x, y, z) points in inches")
        if not (np.isfinite(target).all() and np.isfinite(camera).all()):
            raise ValueError("target and camera must be finite")
        if np.allclose(target, camera):
            raise ValueError("the camera cannot be at the point it looks at")
        frame = np.diag([INCH, INCH, INCH, 1.0])
        frame[:3, 3] = -target * INCH
        x, y, z = (camera - target) * INCH
        self._emit(
            [
                cmd.set_transform(ROOT, frame),
                # the camera sits in meshcat's y-up frame: (x, y, z) -> (x, z, -y)
                cmd.set_property(_CAMERA, "position", [round(float(v), 6) for v in (x, z, -y)]),
            ]
        )

    def show_sheet(self, center=SHEET_CENTER, size=SHEET_SIZE, grid=1.0) -> None:
        """Lay the calibration sheet on the table: paper, an inch grid, Cal Pt marked.

        ``center`` (x, y) and ``size`` (along x, along y) in inches; ``grid``
        is the spacing of the grid lines (0 for none).

        >>> view = ArmView(sheet=False)
        >>> view.show_sheet(center=(8, 0), size=(6, 6))
        >>> [p for p in view.scene.paths() if "sheet" in p]
        ['/teachmover/sheet/paper', '/teachmover/sheet/grid', '/teachmover/sheet/cal_pt']
        """
        (cx, cy), (sx, sy) = _pair(center, "center"), _pair(size, "size")
        if sx <= 0 or sy <= 0 or grid < 0:
            raise ValueError(f"the sheet needs a positive size and grid >= 0, got {size}, {grid}")
        paper = threejs.mesh(
            f"{ROOT}/sheet/paper",
            threejs.box([sx, sy, 0.01]),
            threejs.phong(0xFAFAF5, shininess=5),
            _translation(cx, cy, -0.005),
        )
        lines = _grid_lines(cx, cy, sx, sy, grid)
        out = [cmd.set_object(f"{ROOT}/sheet/paper", paper)]
        if len(lines):
            out.append(
                cmd.set_object(f"{ROOT}/sheet/grid", _lines(f"{ROOT}/sheet/grid", lines, 0x90B8E0))
            )
        x0, y0 = arm.CAL_PT[:2]
        out.append(
            cmd.set_object(
                f"{ROOT}/sheet/cal_pt", _lines(f"{ROOT}/sheet/cal_pt", _mark(x0, y0), 0xD32F2F)
            )
        )
        self._emit(out)

    def hide_sheet(self) -> None:
        """Take the calibration sheet off the table.

        >>> view = ArmView()
        >>> view.hide_sheet()
        >>> [p for p in view.scene.paths() if "sheet" in p]
        []
        """
        self._emit([cmd.delete(f"{ROOT}/sheet")])

    # --- poses -------------------------------------------------------------------------

    def show_pose(self, q) -> None:
        """Pose the arm at the joint vector ``q`` = [theta1, theta2, theta3, P, R, G].

        Radians and inches as in ``tmlib.joints``; joint ranges are not
        checked, so a student can look at a pose the arm cannot take.

        >>> view = ArmView()
        >>> view.show_pose([0.3, 0.8, -0.6, -1.2, 0.5, 1.0])
        >>> [c.kind for c in view.window.commands[-2:]]
        ['set_transform', 'set_transform']
        """
        q = joint_vectors(q)
        if q.shape != (6,):
            raise ValueError(f"show_pose takes one joint vector (6 numbers), got shape {q.shape}")
        transforms = arm_transforms(q)
        before = self.tool_point()
        self.pose = q.copy()
        out = self._packer.pack(transforms)
        if self.trail:
            out += self._extend_trail(before, transforms[_PEN, :3, 3])
        self._emit(out)
        self._describe(q[None])

    def _extend_trail(self, a, b):
        """Ink from tip ``a`` to tip ``b`` if both touch the paper (re-sends one piece)."""
        if a[2] > PEN_CONTACT or b[2] > PEN_CONTACT:
            return []
        self._trail += [(a[0], a[1], 0.0), (b[0], b[1], 0.0)]
        path = f"{ROOT}/ink/trail{self._trail_count:04d}"
        out = [cmd.set_object(path, _ink(path, self._trail))]
        if len(self._trail) >= 2 * _TRAIL_PIECE:  # this piece is full: the next starts anew
            self._trail = []
            self._trail_count += 1
        return out

    def show_steps(self, steps) -> None:
        """Pose the arm at motor registers (half-steps from Home, motor order).

        >>> view = ArmView()
        >>> view.show_steps([0, -522, 1159, 384, 384, 1159])   # Cal Pt
        >>> view.tool_point().round(2) + 0
        array([5., 0., 0.])
        """
        s = np.asarray(steps, dtype=float)
        if s.shape != (6,):
            raise ValueError(f"show_steps takes 6 motor registers, got shape {s.shape}")
        self.show_pose(joints.steps_to_angles(s))

    def show_named(self, name: str) -> None:
        """Pose the arm at a named pose of Figure 6-16: "Home", "Cal Pt" or "Cal Pt--".

        >>> view = ArmView()
        >>> view.show_named("Home")
        >>> view.tool_point().round(3)       # stretched out, hand closed
        array([17.928,  0.   ,  7.68 ])
        """
        self.show_steps(kinematics.named_pose_steps(name))

    def show_cart(self, pos, roll_frame="arm") -> None:
        """Pose the arm at ``[x, y, z, pitch, roll, grip]`` (inches, degrees) as ``cart_cmd``
        would send it: the same checks, and ``Unreachable`` for a pose it refuses.

        >>> view = ArmView()
        >>> view.show_cart([8, 2, 0, -90, 0, 0])
        >>> view.tool_point().round(2) + 0
        array([8., 2., 0.])
        """
        self.show_steps(kinematics.cart_cmd(pos, roll_frame))

    def tool_point(self) -> np.ndarray:
        """Where the pen's tip (the tool point of ``forward``) is now, inches.

        >>> ArmView().tool_point().round(3)   # Home
        array([17.928,  0.   ,  7.68 ])
        """
        return kinematics.forward(self.pose)[:3]

    # --- ink ---------------------------------------------------------------------------

    def add_ink(self, points, name=None) -> str:
        """Draw an ink line through ``points`` on the paper; returns its scene path.

        ``points`` is (N, 2) on the paper or (N, 3), inches; a row of NaN lifts
        the pen (starts a new stroke).

        >>> view = ArmView()
        >>> view.add_ink([[5, -1], [5, 1], [np.nan, np.nan], [6, -1], [6, 1]])
        '/teachmover/ink/stroke0000'
        """
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] not in (2, 3) or len(p) < 2:
            raise ValueError(f"ink needs (N, 2) or (N, 3) points, N >= 2; got shape {p.shape}")
        if p.shape[1] == 2:
            p = np.column_stack([p, np.zeros(len(p))])
        gap = np.isnan(p).any(axis=1)
        if np.isinf(p).any():
            raise ValueError("ink points must be finite (NaN rows mark pen lifts)")
        keep = ~gap[:-1] & ~gap[1:]
        pairs = np.stack([p[:-1][keep], p[1:][keep]], axis=1).reshape(-1, 3)
        if not len(pairs):
            raise ValueError("ink needs two consecutive points with the pen down")
        if name is None:
            name = f"stroke{self._ink_count:04d}"
        self._ink_count += 1
        path = f"{ROOT}/ink/{name}"
        self._emit([cmd.set_object(path, _ink(path, pairs))])
        return path

    def clear_ink(self) -> None:
        """Remove every ink line (a fresh sheet).

        >>> view = ArmView()
        >>> view.add_ink([[5, 0], [6, 0]])
        '/teachmover/ink/stroke0000'
        >>> view.clear_ink()
        >>> [p for p in view.scene.paths() if "/ink/" in p]
        []
        """
        self._ink_count = self._job_count = self._trail_count = 0
        self._trail, self._hidden_ink = [], []
        self._emit([cmd.delete(f"{ROOT}/ink")])

    # --- animation ---------------------------------------------------------------------

    def animate(self, frames, fps=30.0, *, ink=True, play=True, repetitions=1) -> float:
        """Play joint vectors ``frames`` (N, 6) at ``fps`` frames a second; returns seconds.

        The viewer plays the animation itself (its Animations panel can pause,
        scrub and record it), so a window that connects later still gets it.
        With ``ink``, the pen leaves ink wherever its tip touches the paper
        (within ``PEN_CONTACT``), and the ink appears as the pen gets there.
        The arm is left at the last frame.

        >>> view = ArmView()
        >>> q = np.linspace(kinematics.inverse([5, -1, 0, -np.pi / 2, 0, 0]),
        ...                 kinematics.inverse([5, 1, 0, -np.pi / 2, 0, 0]), 31)
        >>> view.animate(q, fps=30)
        1.0
        >>> view.scene.paths()[-1]         # the last of 30 pieces of ink
        '/teachmover/ink/job0000/029/line'
        """
        q = joint_vectors(frames, "frames")
        if q.ndim != 2 or len(q) < 2:
            raise ValueError(f"an animation needs (N, 6) frames with N >= 2, got shape {q.shape}")
        if isinstance(fps, bool) or not isinstance(fps, numbers.Real) or not 0 < fps < math.inf:
            raise ValueError(f"fps must be a positive number, got {fps!r}")
        transforms = arm_transforms(q)
        times = cmd.float32_array(np.arange(len(q)))
        clips = []
        for k, path in enumerate(_paths()):
            if PART_NAMES[k] == "base":
                continue  # it never moves
            t = transforms[:, k]
            tracks = [
                {
                    "name": ".position",
                    "type": "vector3",
                    "times": times,
                    "values": cmd.float32_array(t[:, :3, 3]),
                },
                {
                    "name": ".quaternion",
                    "type": "quaternion",
                    "times": times,
                    "values": cmd.float32_array(_quaternions(t[:, :3, :3])),
                },
            ]
            clips.append(_clip(path, fps, tracks))
        # A new animation stops the last one, maybe before it showed all its ink.
        out = [cmd.set_property(p, "visible", True) for p in self._hidden_ink]
        self._hidden_ink = []
        if ink:
            ink_commands, ink_clips = self._job_ink(transforms[:, _PEN, :3, 3], fps)
            out += ink_commands
            clips += ink_clips
        self.pose = q[-1].copy()
        out += self._packer.pack(transforms[-1])
        out.append(cmd.set_animation(clips, play=play, repetitions=repetitions))
        self._emit(out)
        self._describe(q if play else q[-1:], fps)
        return (len(q) - 1) / fps

    def animate_steps(self, steps, fps=30.0, *, between=0, **options) -> float:
        """``animate`` for motor registers (N, 6), half-steps from Home.

        ``between`` puts that many frames between consecutive rows, every motor
        moving at once and in proportion, as ``@STEP`` moves them: the pen then
        draws the curve a joint move really draws, not a straight line.

        >>> view = ArmView()
        >>> a, b = kinematics.cart_cmd([[5, -2, 0, -90, 0, 0], [5, 2, 0, -90, 0, 0]])
        >>> view.animate_steps([a, b], fps=10, between=9)   # 11 frames
        1.0
        >>> kinematics.forward(view.pose)[:3].round(2) + 0
        array([5., 2., 0.])
        """
        s = np.asarray(steps, dtype=float)
        if s.ndim != 2 or s.shape[1] != 6:
            raise ValueError(f"animate_steps takes (N, 6) motor registers, got shape {s.shape}")
        if not isinstance(between, int) or between < 0:
            raise ValueError(f"between is a whole number of frames >= 0, got {between!r}")
        if between and len(s) > 1:
            t = np.arange(between + 1) / (between + 1)
            inner = s[:-1, None, :] + t[None, :, None] * (s[1:] - s[:-1])[:, None, :]
            s = np.vstack([inner.reshape(-1, 6), s[-1:]])
        return self.animate(joints.steps_to_angles(s), fps, **options)

    def animate_move(self, target, seconds, fps=30.0, *, start=None) -> None:
        """Show a move from motor registers ``start`` (None: the pose shown) to
        ``target`` as the arm makes it: all motors at once and in proportion (as
        ``@STEP``), over ``seconds``, at ``fps``. It leaves no ink (the arm's own
        ink comes after the move); a move too short for a frame is shown at once.

        >>> view = ArmView()
        >>> view.animate_move([0, -522, 1159, 384, 384, 1159], 1.0)   # to Cal Pt
        >>> view.tool_point().round(2) + 0
        array([5., 0., 0.])
        """
        target = np.asarray(target, dtype=float)
        if target.shape != (6,):
            raise ValueError(f"animate_move takes 6 motor registers, got shape {target.shape}")
        frames = min(int(seconds * fps), _MAX_MOVE_FRAMES)
        if frames < 1:
            self.show_steps(target)
            return
        here = joints.angles_to_steps(self.pose) if start is None else start
        self.animate_steps([here, target], frames / seconds, between=frames - 1, ink=False)

    def stop_animation(self) -> None:
        """Stop the animation playing (the arm stays where it got to in each window
        until the next pose is shown)."""
        self._emit([cmd.set_animation([], play=False)])
        self._describe(None)

    def _job_ink(self, tips, fps):
        """Ink objects of a job, each shown from the frame its first segment ends."""
        down = tips[:, 2] <= PEN_CONTACT
        inked = np.flatnonzero(down[:-1] & down[1:])  # segment i joins frames i and i + 1
        if not len(inked):
            return [], []
        job = f"{ROOT}/ink/job{self._job_count:04d}"
        self._job_count += 1
        per_piece = max(1, math.ceil(len(tips) / _MAX_INK_PIECES))
        on_paper = tips.copy()
        on_paper[:, 2] = 0.0
        out, clips = [], []
        for piece, start in enumerate(range(0, len(tips), per_piece)):
            seg = inked[(inked >= start) & (inked < start + per_piece)]
            if not len(seg):
                continue
            path = f"{job}/{piece:03d}"
            pairs = np.stack([on_paper[seg], on_paper[seg + 1]], axis=1).reshape(-1, 3)
            out.append(cmd.set_object(f"{path}/line", _ink(f"{path}/line", pairs)))
            appear = float(seg[0] + 1)
            keys = [{"time": 0.0, "value": False}, {"time": appear, "value": True}]
            track = {"name": ".visible", "type": "bool", "keys": keys}
            clips.append(_clip(path, fps, [track]))
            self._hidden_ink.append(path)
        return out, clips


# --- helpers ------------------------------------------------------------------------


def _pair(values, what):
    a = np.asarray(values, dtype=float)
    if a.shape != (2,) or not np.isfinite(a).all():
        raise ValueError(f"{what} is two finite numbers, got {values!r}")
    return float(a[0]), float(a[1])


def _translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def _table():
    return threejs.mesh(
        f"{ROOT}/table",
        threejs.box([30.0, 26.0, 0.75]),
        threejs.phong(0xC9A66B, shininess=10),
        _translation(6.0, 0.0, -0.01 - 0.375),
    )


def _lines(path, pairs, color):
    return threejs.mesh(
        path, threejs.segments(pairs), threejs.line_material(color), kind="LineSegments"
    )


def _ink(path, pairs):
    lifted = np.array(pairs, dtype=float)
    lifted[:, 2] += _INK_LIFT
    return _lines(path, lifted, 0x0D1B8C)


def _triad(path, length):
    ends = np.array(
        [[0, 0, 0], [length, 0, 0], [0, 0, 0], [0, length, 0], [0, 0, 0], [0, 0, length]]
    )
    colors = np.array([[1, 0, 0], [1, 0, 0], [0, 0.7, 0], [0, 0.7, 0], [0, 0, 1], [0, 0, 1]])
    return threejs.mesh(
        path,
        threejs.segments(ends, colors),
        threejs.line_material(0xFFFFFF, True),
        kind="LineSegments",
    )


def _grid_lines(cx, cy, sx, sy, step):
    if step == 0:
        return np.zeros((0, 3))
    x0, x1, y0, y1 = cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2
    xs = np.arange(math.ceil(x0 / step), math.floor(x1 / step) + 1) * step
    ys = np.arange(math.ceil(y0 / step), math.floor(y1 / step) + 1) * step
    z = _INK_LIFT / 2
    along_y = [[(x, y0, z), (x, y1, z)] for x in xs]
    along_x = [[(x0, y, z), (x1, y, z)] for y in ys]
    return np.array(along_y + along_x, dtype=float).reshape(-1, 3)


def _mark(x, y, r=0.3):
    """A cross in a circle at (x, y): the calibration point of Figure 4-1."""
    z = _INK_LIFT
    a = np.linspace(0, 2 * np.pi, 25)
    ring = np.column_stack([x + r * np.cos(a), y + r * np.sin(a), np.full_like(a, z)])
    circle = np.stack([ring[:-1], ring[1:]], axis=1).reshape(-1, 3)
    d = 1.6 * r
    cross = np.array([[x - d, y, z], [x + d, y, z], [x, y - d, z], [x, y + d, z]])
    return np.vstack([circle, cross])


def _clip(path, fps, tracks):
    return {"path": path, "clip": {"fps": float(fps), "name": "default", "tracks": tracks}}


def _quaternions(r):
    """Rotation matrices (N, 3, 3) -> unit quaternions (N, 4) as three.js orders them
    (x, y, z, w), each on the same side as the one before so the motion is smooth."""
    m00, m11, m22 = r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]
    diag = np.stack([m00 + m11 + m22, m00 - m11 - m22, m11 - m00 - m22, m22 - m00 - m11], axis=1)
    s = 2.0 * np.sqrt(np.maximum(1.0 + diag, 1e-12))  # one per case of Shepperd's method
    d21, d02, d10 = r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]
    s01, s02, s12 = r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]
    cases = np.stack(
        [
            np.stack([d21, d02, d10, s[:, 0] ** 2 / 4], axis=1) / s[:, :1],
            np.stack([s[:, 1] ** 2 / 4, s01, s02, d21], axis=1) / s[:, 1:2],
            np.stack([s01, s[:, 2] ** 2 / 4, s12, d02], axis=1) / s[:, 2:3],
            np.stack([s02, s12, s[:, 3] ** 2 / 4, d10], axis=1) / s[:, 3:4],
        ],
        axis=1,
    )
    best = np.argmax(diag, axis=1)  # the largest term divides best
    quats = cases[np.arange(len(r)), best]
    flips = np.concatenate([[0], np.cumsum(np.sum(quats[1:] * quats[:-1], axis=1) < 0)])
    return quats * np.where(flips % 2, -1.0, 1.0)[:, None]
