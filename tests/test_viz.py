"""tmlib.viz: the arm's meshcat commands, the three windows, repeatable output."""

from __future__ import annotations

import asyncio
import base64
import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import time
import urllib.request
import warnings
from pathlib import Path

import numpy as np
import psutil
import pytest
import umsgpack
from hypothesis import given, settings
from hypothesis import strategies as st

from tmlib import arm, dh, joints, kinematics
from tmlib.viz import PART_NAMES, ArmView, RecordingWindow, ServerWindow, arm_transforms
from tmlib.viz import commands as cmd
from tmlib.viz.describe import pose_text
from tmlib.viz.scene import INCH, PEN_CONTACT, ROOT, _quaternions
from tmlib.viz.windows import viewer_js

with warnings.catch_warnings():  # meshcat's own server module warns about pyzmq on import
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.commands
    import meshcat.path

ROOT_DIR = Path(__file__).resolve().parents[1]
PART = {name: k for k, name in enumerate(PART_NAMES)}

# Joint vectors over the arm's ranges (pitch and roll somewhat past them: it is a picture).
joint_vectors = st.tuples(
    st.floats(-math.pi / 2, math.pi / 2),
    st.floats(-0.6, 2.5),
    st.floats(-2.6, 0.0),
    st.floats(-math.pi, math.pi),
    st.floats(-2 * math.pi, 2 * math.pi),
    st.floats(0.0, 3.0),
).map(np.array)


def matrix_of(command):
    """The 4x4 matrix of a recorded set_transform command."""
    return np.array(command.unpack()["matrix"]).reshape(4, 4).T


def posed(window):
    """World matrices (metres) of every part, from the last transforms a window got."""
    last = {c.path: matrix_of(c) for c in window.commands if c.kind == "set_transform"}
    root = last[ROOT]
    return {name: root @ last[f"{ROOT}/arm/{name}"] for name in PART_NAMES}


# --- the command layer ---------------------------------------------------------------


def test_set_transform_bytes_are_meshcats():
    m = np.arange(16.0).reshape(4, 4) / 7
    ours = cmd.set_transform("/teachmover/arm/hand", m)
    theirs = meshcat.commands.SetTransform(m, meshcat.path.Path(("teachmover", "arm", "hand")))
    assert ours.data == umsgpack.packb(theirs.lower())


def test_packer_matches_one_by_one():
    paths = [f"/t/{k}" for k in range(5)]
    ms = np.random.default_rng(1).normal(size=(5, 4, 4))
    packed = cmd.TransformPacker(paths).pack(ms)
    assert packed == [cmd.set_transform(p, m) for p, m in zip(paths, ms, strict=True)]


def test_packer_refuses_bad_matrices():
    packer = cmd.TransformPacker(["/a"])
    with pytest.raises(ValueError, match="1 4x4"):
        packer.pack(np.eye(4))
    with pytest.raises(ValueError, match="finite"):
        packer.pack(np.full((1, 4, 4), np.nan))


def test_bad_paths_and_names():
    with pytest.raises(ValueError, match="starting with '/'"):
        cmd.set_transform("teachmover", np.eye(4))
    with pytest.raises(ValueError, match="property name"):
        cmd.set_property("/a", "", 1)
    with pytest.raises(ValueError, match="4x4"):
        cmd.set_transform("/a", np.eye(3))


def test_scene_state_keeps_the_latest_per_path():
    s = cmd.SceneState()
    first, last = cmd.set_transform("/a/b", np.eye(4)), cmd.set_transform("/a/b", 2 * np.eye(4))
    for c in [
        cmd.set_object("/a/b", {"n": 1}),
        first,
        cmd.set_property("/a/b", "visible", False),
        cmd.set_property("/a/b", "visible", True),
        cmd.set_object("/c", {"n": 2}),
        cmd.set_animation([]),
        last,
    ]:
        s.apply(c)
    kinds = [(c.kind, c.path) for c in s.commands()]
    assert kinds == [
        ("set_object", "/a/b"),
        ("set_property", "/a/b"),
        ("set_transform", "/a/b"),
        ("set_object", "/c"),
        ("set_animation", ""),
    ]
    assert s.commands()[2] == last
    assert s.commands()[1].unpack()["value"] is True


def test_scene_state_delete():
    s = cmd.SceneState()
    for path in ["/ink/a", "/ink/b", "/arm/hand"]:
        s.apply(cmd.set_object(path, {}))
    s.apply(cmd.delete("/ink"))
    assert s.paths() == ["/arm/hand"]
    s.apply(cmd.delete("/nothing/here"))  # deleting what is not there is no error
    s.apply(cmd.set_animation([]))
    s.apply(cmd.delete("/"))
    assert s.commands() == []


def test_scene_state_new_object_drops_the_old_ones_properties():
    s = cmd.SceneState()
    s.apply(cmd.set_object("/a", {"n": 1}))
    s.apply(cmd.set_property("/a/<object>", "color", [1, 0, 0, 1]))
    s.apply(cmd.set_property("/a", "visible", False))
    s.apply(cmd.set_object("/a", {"n": 2}))
    assert [(c.kind, c.path) for c in s.commands()] == [
        ("set_object", "/a"),
        ("set_property", "/a"),
    ]


def test_frames_round_trip():
    commands = [
        cmd.set_object("/a", {"x": [1, 2]}),
        cmd.set_property("/a", "visible", False),
        cmd.set_animation([], play=False),
        cmd.delete("/a"),
    ]
    stream = b"".join(cmd.to_frame(c) for c in commands)
    out, offset = [], 0
    while offset < len(stream):
        c, offset = cmd.from_frame(stream, offset)
        out.append(c)
    assert out == commands
    last = len(stream) - len(cmd.to_frame(commands[-1]))
    with pytest.raises(ValueError, match="cut short"):
        cmd.from_frame(stream[:-1], last)


# --- the model agrees with the kinematics ----------------------------------------------


@settings(max_examples=150, deadline=None)
@given(joint_vectors)
def test_parts_sit_where_the_kinematics_puts_them(q):
    T = arm_transforms(q)
    points = kinematics.joint_positions(q)
    tool = kinematics.forward(q)[:3]
    np.testing.assert_allclose(T[PART["pen"], :3, 3], tool, atol=1e-9)
    np.testing.assert_allclose(T[PART["upper_arm"], :3, 3], points[1], atol=1e-9)
    np.testing.assert_allclose(T[PART["forearm"], :3, 3], points[2], atol=1e-9)
    np.testing.assert_allclose(T[PART["hand"], :3, 3], points[3], atol=1e-9)
    # Each link's x axis runs to the next joint.
    up, fore, hand = T[PART["upper_arm"]], T[PART["forearm"]], T[PART["hand"]]
    np.testing.assert_allclose(up[:3, 3] + arm.L * up[:3, 0], points[2], atol=1e-9)
    np.testing.assert_allclose(fore[:3, 3] + arm.L * fore[:3, 0], points[3], atol=1e-9)
    ll = kinematics.hand_length(q[5])
    np.testing.assert_allclose(hand[:3, 3] + ll * hand[:3, 2], tool, atol=1e-9)
    for k in range(len(PART_NAMES)):
        r = T[k, :3, :3]
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


@settings(max_examples=100, deadline=None)
@given(joint_vectors)
def test_hand_frame_is_the_dh_end_frame(q):
    # tmlib.dh's T (Eqn 26) with the same hand length: the same frame, axis for axis.
    ll = float(kinematics.hand_length(q[5]))
    expected = dh.teachmover_numeric(ll)(dh.geometric_to_dh(q))
    np.testing.assert_allclose(arm_transforms(q)[PART["hand"], :3, :3], expected[:3, :3], atol=1e-9)
    np.testing.assert_allclose(arm_transforms(q)[PART["pen"], :3, 3], expected[:3, 3], atol=1e-9)


def test_fingers_open_along_the_hand_y_axis():
    q = np.array([0.2, 0.5, -1.0, -1.2, 0.4, 2.0])
    T = arm_transforms(q)
    apart = T[PART["finger_right"], :3, 3] - T[PART["finger_left"], :3, 3]
    y = T[PART["hand"], :3, 1]
    np.testing.assert_allclose(apart, (2.0 + 0.3) * y, atol=1e-12)  # G + a finger's thickness


def test_transforms_vectorise():
    q = np.random.default_rng(3).uniform(-1, 1, size=(4, 3, 6))
    T = arm_transforms(q)
    assert T.shape == (4, 3, len(PART_NAMES), 4, 4)
    np.testing.assert_allclose(T[2, 1], arm_transforms(q[2, 1]))


def test_transforms_refuse_bad_input():
    with pytest.raises(ValueError, match="6 numbers"):
        arm_transforms([0, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        arm_transforms([0, 0, np.nan, 0, 0, 0])


# --- the recorded commands pose the arm ---------------------------------------------


@settings(max_examples=60, deadline=None)
@given(joint_vectors)
def test_recorded_commands_pose_the_arm_where_fk_says(q):
    window = RecordingWindow()
    view = ArmView(window)
    view.show_pose(q)
    world = posed(window)
    fk = kinematics.forward(q)
    np.testing.assert_allclose(world["pen"][:3, 3], INCH * fk[:3], atol=1e-12)
    pts = kinematics.joint_positions(q)
    np.testing.assert_allclose(world["forearm"][:3, 3], INCH * pts[2], atol=1e-12)
    # The approach direction is the pitch: (cos P cos theta1, cos P sin theta1, sin P).
    t1, p = q[0], q[3]
    approach = world["hand"][:3, 2] / INCH
    np.testing.assert_allclose(
        approach, [np.cos(p) * np.cos(t1), np.cos(p) * np.sin(t1), np.sin(p)], atol=1e-9
    )


def test_show_steps_agrees_with_cart_disp():
    window = RecordingWindow()
    view = ArmView(window)
    steps = [327, -477, 1149, 455, 312, 1149]  # Table A-2's first row
    view.show_steps(steps)
    np.testing.assert_allclose(
        posed(window)["pen"][:3, 3] / INCH, kinematics.cart_disp(steps)[:3], atol=1e-9
    )
    np.testing.assert_allclose(view.pose, joints.steps_to_angles(steps))


@pytest.mark.parametrize("name", ["Home", "Cal Pt", "Cal Pt--"])
def test_named_poses(name):
    window = RecordingWindow()
    ArmView(window).show_named(name)
    tip = posed(window)["pen"][:3, 3] / INCH
    expected = kinematics.cart_disp(kinematics.named_pose_steps(name))[:3]
    np.testing.assert_allclose(tip, expected, atol=1e-9)
    if name != "Home":
        np.testing.assert_allclose(tip, arm.CARTESIAN_POSES[name][:3], atol=0.02)


def test_one_pose_is_one_transform_per_part():
    window = RecordingWindow()
    view = ArmView(window)
    before = len(window.commands)
    view.show_pose([0.1, 0.2, -0.3, -0.4, 0.5, 0.6])
    new = window.commands[before:]
    assert [c.kind for c in new] == ["set_transform"] * len(PART_NAMES)
    assert [c.path for c in new] == [f"{ROOT}/arm/{p}" for p in PART_NAMES]


def test_every_part_has_shapes_under_its_node():
    view = ArmView(pen=True)
    paths = view.scene.paths()
    for part in PART_NAMES:
        assert any(p.startswith(f"{ROOT}/arm/{part}/") for p in paths), part
    assert f"{ROOT}/sheet/paper" in paths and f"{ROOT}/table" in paths


def test_without_pen_the_pen_is_hidden():
    view = ArmView(pen=False)
    hidden = [c.unpack() for c in view.scene.commands() if c.kind == "set_property"]
    assert {
        "type": "set_property",
        "path": f"{ROOT}/arm/pen",
        "property": "visible",
        "value": False,
    } in hidden


def test_a_scene_shows_in_several_windows_at_once():
    a, b = RecordingWindow(), RecordingWindow()
    view = ArmView(a, b)
    view.show_pose([0.3, 0.4, -0.5, -0.6, 0.1, 1.0])
    assert a.commands == b.commands
    late = RecordingWindow()
    view.add_window(late)  # gets the scene so far, compacted
    assert late.scene.commands() == a.scene.commands()
    assert len(late.commands) < len(a.commands)


def test_show_pose_refuses_bad_input():
    view = ArmView()
    with pytest.raises(ValueError, match="one joint vector"):
        view.show_pose(np.zeros((2, 6)))
    with pytest.raises(ValueError, match="finite"):
        view.show_pose([0, 0, 0, np.inf, 0, 0])
    with pytest.raises(ValueError, match="6 motor registers"):
        view.show_steps([1, 2, 3])
    with pytest.raises(ValueError, match="unknown pose"):
        view.show_named("Park")


# --- ink and the sheet --------------------------------------------------------------


def ink_points(command):
    """The (N, 3) points of an ink object, inches."""
    geometry = command.unpack()["object"]["geometries"][0]
    raw = geometry["data"]["attributes"]["position"]["array"]
    return np.frombuffer(raw.data, dtype="<f4").reshape(-1, 3)


def test_add_ink_splits_strokes_at_nan():
    view = ArmView()
    path = view.add_ink([[5, -1], [5, 1], [np.nan, np.nan], [6, -1], [6, 0], [6, 1]])
    (obj,) = [c for c in view.scene.commands() if c.path == path]
    pts = ink_points(obj)
    assert len(pts) == 2 * 3  # three segments: none across the pen lift
    np.testing.assert_allclose(pts[:2, :2], [[5, -1], [5, 1]])
    assert (pts[:, 2] > 0).all() and (pts[:, 2] < 0.05).all()  # just above the paper
    assert view.add_ink([[1, 1, 0], [2, 2, 0]]) == f"{ROOT}/ink/stroke0001"
    view.clear_ink()
    assert not [p for p in view.scene.paths() if p.startswith(f"{ROOT}/ink")]


def test_add_ink_refuses_bad_input():
    view = ArmView()
    with pytest.raises(ValueError, match="N >= 2"):
        view.add_ink([[1, 2]])
    with pytest.raises(ValueError, match="pen down"):
        view.add_ink([[1, 2], [np.nan, np.nan], [3, 4]])
    with pytest.raises(ValueError, match="finite"):
        view.add_ink([[1, 2], [np.inf, 4]])


def trail_pieces(view):
    return [c for c in view.scene.commands() if c.kind == "set_object" and "/ink/trail" in c.path]


def test_moves_with_the_pen_down_leave_a_trail():
    view = ArmView()
    view.show_cart([6, -1, 0.5, -90, 0, 0])  # pen up: no ink yet
    view.show_cart([6, -1, 0, -90, 0, 0])  # pen down onto the paper: still none
    assert not trail_pieces(view)
    for y in np.linspace(-1, 1, 5)[1:]:
        view.show_cart([6, y, 0, -90, 0, 0])
    view.show_cart([6, 1, 1, -90, 0, 0])  # lifted: the line ends
    view.show_cart([7, 1, 1, -90, 0, 0])
    (piece,) = trail_pieces(view)
    pts = ink_points(piece)
    assert len(pts) == 2 * 4
    np.testing.assert_allclose(pts[:, 0], 6, atol=0.01)  # cart_cmd rounds to whole steps
    np.testing.assert_allclose([pts[:, 1].min(), pts[:, 1].max()], [-1, 1], atol=0.01)


def test_a_long_trail_comes_in_pieces_and_goes_with_clear_ink():
    view = ArmView()
    t = np.linspace(0, 2 * np.pi, 200)
    for x, y in zip(7 + np.cos(t), np.sin(t), strict=True):
        view.show_cart([x, y, 0, -90, 0, 0])
    pieces = trail_pieces(view)
    assert len(pieces) == 4  # 199 segments, 64 a piece
    assert sum(len(ink_points(c)) for c in pieces) == 2 * 199
    view.clear_ink()
    assert not trail_pieces(view)
    view.show_cart([7, 0, 0, -90, 0, 0])
    view.show_cart([7, 0.5, 0, -90, 0, 0])
    assert [c.path for c in trail_pieces(view)] == [f"{ROOT}/ink/trail0000"]


def test_no_trail_when_asked_or_without_a_pen():
    for view in [ArmView(trail=False), ArmView(pen=False)]:
        view.show_cart([6, 0, 0, -90, 0, 0])
        view.show_cart([6, 1, 0, -90, 0, 0])
        assert not trail_pieces(view)


def test_show_cart_refuses_what_cart_cmd_refuses():
    view = ArmView()
    before = len(view.window.commands)
    with pytest.raises(kinematics.Unreachable, match="out of reach"):
        view.show_cart([30, 0, 0, -90, 0, 0])
    assert len(view.window.commands) == before  # nothing was sent


def test_sheet_can_move_and_go():
    view = ArmView(sheet=False)
    assert f"{ROOT}/sheet/paper" not in view.scene.paths()
    view.show_sheet(center=(7, 1), size=(6, 4), grid=0.5)
    paper = next(c for c in view.scene.commands() if c.path == f"{ROOT}/sheet/paper")
    obj = paper.unpack()["object"]
    assert obj["geometries"][0]["width"] == 6 and obj["geometries"][0]["height"] == 4
    assert obj["object"]["matrix"][12:14] == [7, 1]
    view.hide_sheet()
    assert not [p for p in view.scene.paths() if "/sheet/" in p]
    with pytest.raises(ValueError, match="positive size"):
        view.show_sheet(size=(0, 4))


# --- animation ----------------------------------------------------------------------


def drawing_job():
    """Pen down along a 2 in line on the paper, then up: the frames and the tips."""
    t = np.linspace(0, 1, 41)
    on = np.column_stack([np.full_like(t, 6), -1 + 2 * t, 0 * t, -np.pi / 2 + 0 * t, 0 * t, 0 * t])
    up = on[-1:] + [0, 0, 1.5, 0, 0, 0]
    poses = np.vstack([on[:1] + [0, 0, 1.5, 0, 0, 0], on, up])
    return kinematics.inverse(poses), poses


def test_animation_tracks_follow_the_frames():
    q, _ = drawing_job()
    view = ArmView()
    seconds = view.animate(q, fps=20)
    assert seconds == pytest.approx((len(q) - 1) / 20)
    anim = view.scene.animation.unpack()
    assert anim["options"] == {"play": True, "repetitions": 1}
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    T = arm_transforms(q)
    for name in PART_NAMES[1:]:
        clip = clips[f"{ROOT}/arm/{name}"]
        assert clip["fps"] == 20
        tracks = {t["name"]: t for t in clip["tracks"]}
        times = np.frombuffer(tracks[".position"]["times"].data, dtype="<f4")
        np.testing.assert_array_equal(times, np.arange(len(q)))
        pos = np.frombuffer(tracks[".position"]["values"].data, dtype="<f4").reshape(-1, 3)
        np.testing.assert_allclose(pos, T[:, PART[name], :3, 3], atol=1e-4)
        quat = np.frombuffer(tracks[".quaternion"]["values"].data, dtype="<f4").reshape(-1, 4)
        np.testing.assert_allclose(
            np.abs(_quaternion_matrices(quat) - T[:, PART[name], :3, :3]).max(), 0, atol=1e-5
        )
        assert (np.sum(quat[1:] * quat[:-1], axis=1) > 0).all()  # no flips: smooth slerp
    # The arm is left at the last frame.
    np.testing.assert_allclose(view.pose, q[-1])


def _quaternion_matrices(quat):
    x, y, z, w = quat.astype(float).T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def test_quaternions_of_awkward_rotations():
    # Half turns about each axis and near them: every branch of the conversion.
    rs = [np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]), np.eye(3)]
    rs += list(arm_transforms(np.random.default_rng(5).uniform(-3, 3, (50, 6)))[:, 4, :3, :3])
    r = np.array(rs)
    q = _quaternions(r)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(_quaternion_matrices(q), r, atol=1e-12)


def test_animation_inks_only_where_the_pen_touches():
    q, poses = drawing_job()
    view = ArmView()
    view.animate(q, fps=30)
    ink = [c for c in view.scene.commands() if c.kind == "set_object" and "/ink/" in c.path]
    pts = np.vstack([ink_points(c) for c in ink])
    # Every inked point lies on the drawn line, and the line is covered end to end.
    np.testing.assert_allclose(pts[:, 0], 6, atol=1e-4)
    assert pts[:, 1].min() == pytest.approx(-1, abs=1e-4) and pts[:, 1].max() == pytest.approx(
        1, abs=1e-4
    )
    # Each piece shows up when the pen reaches it: later pieces appear later.
    clips = [a for a in view.scene.animation.unpack()["animations"] if "/ink/" in a["path"]]
    appear = [a["clip"]["tracks"][0]["keys"][1]["time"] for a in clips]
    assert appear == sorted(appear) and appear[0] >= 2  # not before the pen is down
    assert all(a["clip"]["tracks"][0]["keys"][0] == {"time": 0.0, "value": False} for a in clips)


def test_a_new_animation_shows_all_of_the_last_ones_ink():
    q, _ = drawing_job()
    view = ArmView()
    view.animate(q)
    first = [p.rsplit("/", 1)[0] for p in view.scene.paths() if "/ink/job0000/" in p]
    view.animate(q[::-1])
    shown = {
        c.path
        for c in view.scene.commands()
        if c.kind == "set_property" and c.key == "visible" and c.unpack()["value"] is True
    }
    assert first and shown == set(first)


def test_animation_with_the_pen_up_leaves_no_ink():
    q, _ = drawing_job()
    lifted = kinematics.forward(q)
    lifted[:, 2] += 2 * PEN_CONTACT + 0.5
    view = ArmView()
    view.animate(kinematics.inverse(lifted))
    assert not [p for p in view.scene.paths() if "/ink/" in p]


def test_long_jobs_ink_in_a_bounded_number_of_pieces():
    t = np.linspace(0, 2 * np.pi, 2000)
    poses = np.column_stack([7 + np.cos(t), 2 * np.sin(t), 0 * t, -np.pi / 2 + 0 * t, 0 * t, 0 * t])
    view = ArmView()
    view.animate(kinematics.inverse(poses), fps=60)
    pieces = [p for p in view.scene.paths() if "/ink/" in p]
    assert 50 <= len(pieces) <= 120


def test_animate_steps_between_moves_every_motor_in_proportion():
    a, b = kinematics.cart_cmd([[5, -2, 0, -90, 0, 0], [9, 2, 0, -90, 0, 0]])
    view = ArmView()
    view.animate_steps([a, b], fps=10, between=3)
    clip = next(
        x["clip"]
        for x in view.scene.animation.unpack()["animations"]
        if x["path"] == f"{ROOT}/arm/pen"
    )
    pos = np.frombuffer(clip["tracks"][0]["values"].data, dtype="<f4").reshape(-1, 3)
    assert len(pos) == 5
    halfway = joints.steps_to_angles((a + b) / 2)
    np.testing.assert_allclose(pos[2], arm_transforms(halfway)[PART["pen"], :3, 3], atol=1e-4)
    # A joint move does not draw a straight line: its middle is off the chord.
    chord = (pos[0] + pos[4]) / 2
    assert np.linalg.norm(pos[2] - chord) > 0.05
    with pytest.raises(ValueError, match="between"):
        view.animate_steps([a, b], between=-1)


def test_animate_steps_and_bad_input():
    q, _ = drawing_job()
    steps = np.rint(joints.angles_to_steps(q))
    a, b = ArmView(), ArmView()
    a.animate_steps(steps, fps=10)
    b.animate(joints.steps_to_angles(steps), fps=10)
    assert a.window.commands == b.window.commands
    with pytest.raises(ValueError, match="N >= 2"):
        a.animate(q[:1])
    with pytest.raises(ValueError, match="fps"):
        a.animate(q, fps=0)
    with pytest.raises(ValueError, match="fps"):
        a.animate(q, fps=float("nan"))
    assert a.animate(q, fps=np.float32(20)) == pytest.approx((len(q) - 1) / 20)
    with pytest.raises(ValueError, match="repetitions"):
        a.animate(q, repetitions=0)


# --- repeatable output and the static page --------------------------------------------

_SCENE_SCRIPT = textwrap.dedent(
    """
    import hashlib, sys
    import numpy as np
    from tmlib import kinematics
    from tmlib.viz import ArmView, RecordingWindow
    w = RecordingWindow()
    v = ArmView(w)
    v.show_named("Cal Pt")
    t = np.linspace(0, 2 * np.pi, 50)
    v.add_ink(np.column_stack([7 + np.cos(t), np.sin(t)]))
    poses = np.column_stack([6 + 0 * t, t / 3 - 1, 0 * t, -np.pi / 2 + 0 * t, 0 * t, 0 * t])
    v.animate(kinematics.inverse(poses), fps=25)
    stream = b"".join(c.data for c in w.commands)
    print(hashlib.sha256(stream).hexdigest(), hashlib.sha256(w.to_html().encode()).hexdigest())
    """
)


def test_two_runs_give_the_same_bytes():
    env = dict(os.environ, PYTHONPATH=str(ROOT_DIR), PYTHONHASHSEED="random")
    runs = [
        subprocess.run(
            [sys.executable, "-c", _SCENE_SCRIPT],
            capture_output=True,
            text=True,
            env=env,
            check=True,
            timeout=60,
        ).stdout
        for _ in range(2)
    ]
    assert runs[0] == runs[1] and len(runs[0].split()) == 2


def test_static_html_holds_the_viewer_and_the_scene(tmp_path):
    window = RecordingWindow()
    view = ArmView(window)
    view.show_named("Cal Pt")
    page = window.to_html(tmp_path / "arm.html", title="Cal <Pt>")
    assert (tmp_path / "arm.html").read_text(encoding="utf-8") == page
    assert viewer_js() in page and "<title>Cal &lt;Pt&gt;</title>" in page
    blobs = json.loads(re.search(r'type="application/json">(.*?)</script>', page, re.S).group(1))
    assert [base64.b64decode(b) for b in blobs] == [c.data for c in window.scene.commands()]
    assert page.count("<script") == 3  # nothing loaded from anywhere else
    assert (
        "http://" not in page.split(viewer_js())[1] and "https://" not in page.split(viewer_js())[1]
    )


# --- the server window: a real process, real sockets ----------------------------------


def listening(pid):
    return [
        c
        for c in psutil.Process(pid).net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    ]


def other_addresses():
    """This machine's IPv4 addresses that are not loopback."""
    return [
        a.address
        for addrs in psutil.net_if_addrs().values()
        for a in addrs
        if a.family == socket.AF_INET and not a.address.startswith("127.")
    ]


def gone(pid, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
            return True
        time.sleep(0.05)
    return False


async def open_tab(url):
    import tornado.websocket

    return await tornado.websocket.websocket_connect(url.replace("http://", "ws://") + "ws")


async def read_until_scene(tab, expected, timeout=10.0):
    """Read a tab's messages until they add up to the scene ``expected``.

    A tab that connects while the server is still reading earlier commands
    gets part of the scene at once and the rest as it comes: either way it
    must end up with the whole scene.
    """
    state, want = cmd.SceneState(), [c.data for c in expected]
    while [c.data for c in state.commands()] != want:
        data = await asyncio.wait_for(tab.read_message(), timeout)
        d = umsgpack.unpackb(data)
        state.apply(cmd.Command(d["type"], d.get("path", ""), d.get("property", ""), data))
    return state


def test_server_listens_on_loopback_only_and_closes_cleanly():
    with ServerWindow(port=0) as server:
        pid = server.pid
        assert server.url.startswith("http://127.0.0.1:")
        sockets = listening(pid)
        assert sockets and all(c.laddr.ip == "127.0.0.1" for c in sockets)
        port = int(server.url.rsplit(":", 1)[1].strip("/"))
        assert {c.laddr.port for c in sockets} == {port}
        for address in other_addresses():  # nobody else on the network gets in
            with pytest.raises(OSError), socket.create_connection((address, port), timeout=2):
                pass
        page = urllib.request.urlopen(server.url, timeout=10).read().decode()
        assert "MeshCat.Viewer" in page and '"ws://" + location.host + "/ws"' in page
        js = urllib.request.urlopen(server.url + "main.min.js", timeout=10).read().decode()
        assert js == viewer_js()
        assert not psutil.Process(pid).children(recursive=True)
    assert server.closed and gone(pid)
    server.close()  # twice is fine
    with pytest.raises(RuntimeError, match="stopped"):
        server.send_commands([cmd.delete("/a")])


def test_server_sends_the_scene_to_tabs_old_and_new():
    with ServerWindow(port=0) as server:
        record = RecordingWindow()
        view = ArmView(server, record, sheet=False)

        async def first_tab():
            tab = await open_tab(server.url)
            await read_until_scene(tab, view.scene.commands())  # a new tab gets the scene ...
            view.show_pose([0.2, 0.6, -0.9, -1.0, 0.3, 1.0])  # ... then each change as it comes
            return [await asyncio.wait_for(tab.read_message(), 10) for _ in PART_NAMES]

        assert asyncio.run(first_tab()) == [c.data for c in record.commands[-len(PART_NAMES) :]]

        async def later_tab():
            tab = await open_tab(server.url)
            await read_until_scene(tab, view.scene.commands())
            # ... and nothing more: the scene was all there was, so the next messages are
            # the next change's (a marker, where waiting for silence would guess a time).
            view.show_pose([0.0, 0.3, -0.5, 0.2, 0.0, 0.5])
            return [await asyncio.wait_for(tab.read_message(), 10) for _ in PART_NAMES]

        assert asyncio.run(later_tab()) == [c.data for c in record.commands[-len(PART_NAMES) :]]


def test_server_stops_when_its_parent_dies():
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import time; from tmlib.viz import ServerWindow; s = ServerWindow(port=0); "
            "print(s.pid, flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT_DIR)),
    )
    try:
        server_pid = int(child.stdout.readline())
        assert psutil.pid_exists(server_pid)
        child.send_signal(signal.SIGKILL)  # no atexit, no finaliser: only the pipe tells
        child.wait(timeout=10)
        assert gone(server_pid), "the server outlived its parent"
    finally:
        child.kill()
        child.wait()


def test_server_on_a_taken_port_says_so():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(RuntimeError, match="failed to start.*cannot listen"):
            ServerWindow(port=port)
    with pytest.raises(ValueError, match="port"):
        ServerWindow(port=-1)


# --- the notebook window (its Python side; the browser is another test's job) ---------


@pytest.fixture
def frontend(monkeypatch):
    """Comms that keep what the kernel sends, as a frontend would receive it."""
    import comm
    from comm.base_comm import BaseComm

    sent = []

    class KeptComm(BaseComm):
        def publish_msg(self, msg_type, data=None, metadata=None, buffers=None, **keys):
            sent.append((msg_type, data, [bytes(b) for b in buffers or []]))

    monkeypatch.setattr(comm, "create_comm", KeptComm)
    return sent


def custom(sent):
    return [
        (d["content"], b) for t, d, b in sent if t == "comm_msg" and d.get("method") == "custom"
    ]


def opened(sent, model_name):
    """What the kernel opened widgets of ``model_name`` with: (data, buffers) each."""
    return [
        (d, b) for t, d, b in sent if t == "comm_open" and d["state"]["_model_name"] == model_name
    ]


@pytest.fixture
def fresh_bundle():
    """The next NotebookWindow opens a new viewer bundle (through the test's comms)."""
    from tmlib.viz.notebook import viewer_bundle

    viewer_bundle().close()
    yield
    viewer_bundle().close()


def test_notebook_window_sends_command_bytes(frontend):
    from tmlib.viz import NotebookWindow

    window = NotebookWindow(height=320)
    ((data, _),) = opened(frontend, "AnyModel")
    assert data["state"]["height"] == 320
    assert "handle_command_bytearray" in data["state"]["_esm"]
    frontend.clear()
    view = ArmView(window, sheet=False)
    sent = custom(frontend)
    messages = [(m, b) for m, b in sent if m["type"] == "commands"]
    # Numbered batches, so a view knows which its starting scene already holds.
    seqs = [m.pop("seq") for m, _ in messages]
    assert seqs == list(range(1, len(messages) + 1))
    assert [m for m, _ in messages] == [{"type": "commands"}] * len(messages)
    assert [b for _, bufs in messages for b in bufs] == [c.data for c in _all(view)]
    # The rest is the text alternative: the pose at Home, in words, after its commands.
    assert sent[-1] == ({"type": "describe", "timeline": [[0.0, pose_text(np.zeros(6))]]}, [])
    frontend.clear()
    q = [0.1, 0.2, -0.3, -0.4, 0.5, 0.6]
    view.show_pose(q)
    (msg, bufs), said = custom(frontend)
    assert len(bufs) == len(PART_NAMES)
    assert msg == {"type": "commands", "seq": seqs[-1] + 1}
    assert said == ({"type": "describe", "timeline": [[0.0, pose_text(q)]]}, [])
    assert window._alt == pose_text(q)


def _all(view):
    rec = RecordingWindow()
    ArmView(rec, sheet=False)
    return rec.commands


def test_a_notebook_window_starts_small_and_the_viewer_goes_once(frontend, fresh_bundle):
    from tmlib.viz import NotebookWindow
    from tmlib.viz.notebook import viewer_bundle, viewer_key

    windows = [NotebookWindow(), NotebookWindow(height=200), NotebookWindow()]
    states = [d["state"] for d, _ in opened(frontend, "AnyModel")]
    assert len(states) == 3
    for window, state in zip(windows, states, strict=True):
        # anywidget drops a model that takes over 2 s to start: no megabytes in it.
        assert len(json.dumps(state)) < 20_000
        assert window._scene == {"seq": 0, "commands": []}
        assert state["_viewer"] == viewer_bundle().model_id
        assert state["_viewer_key"] == viewer_key()
    # meshcat's viewer goes once, as the one binary buffer of a shared plain model,
    # opened before the first window (so a page has it before a view renders).
    ((bundle, buffers),) = opened(frontend, "WidgetModel")
    assert bundle["buffer_paths"] == [["source"]]
    assert buffers == [viewer_js().encode("utf-8")]
    models = [d["state"]["_model_name"] for t, d, _ in frontend if t == "comm_open"]
    assert models.index("WidgetModel") < models.index("AnyModel")
    assert repr(viewer_bundle()) == f"<ViewerBundle: {len(buffers[0])} bytes>"
    # Closed (as Widget.close_all() does), it is opened again for the next window.
    viewer_bundle().close()
    frontend.clear()
    NotebookWindow()
    assert len(opened(frontend, "WidgetModel")) == 1


def updates(sent, key):
    """The state updates of ``key`` the kernel sent: (value without buffers, buffers)."""
    return [
        (d["state"][key], b)
        for t, d, b in sent
        if t == "comm_msg" and d.get("method") == "update" and key in d["state"]
    ]


def test_a_notebook_window_keeps_the_scene_in_its_state(frontend):
    """A view rendered later (while the kernel is busy) starts from the state: the
    scene goes there right after each batch, numbered as the batch (the batch goes
    first: it is what the views showing wait for), and a view that started between
    the two catches up from the state."""
    from tmlib.viz import NotebookWindow

    window = NotebookWindow()
    view = ArmView(window)
    view.show_named("Cal Pt")
    assert window._scene["seq"] == window._seq
    assert window._scene["commands"] == [c.data for c in view.scene.commands()]
    frontend.clear()
    view.show_named("Home")
    kinds = [(t, d.get("method")) for t, d, _ in frontend]
    # The batch, then the scene's state; then the pose in words, state and message.
    assert kinds == [("comm_msg", "custom"), ("comm_msg", "update")] + [
        ("comm_msg", "update"),
        ("comm_msg", "custom"),
    ]
    ((state, buffers),) = updates(frontend, "_scene")
    assert state["seq"] == custom(frontend)[0][0]["seq"]
    assert buffers == [c.data for c in view.scene.commands()]
    # Nothing asks the kernel for the scene any more; a view that missed a batch replays it.
    assert "model.send(" not in window._esm
    assert 'model.on("change:_scene", onScene)' in window._esm


def test_a_notebook_window_lays_out_beside_others():
    from tmlib.viz import NotebookWindow
    from tmlib.viz.notebook import MIN_WIDTH_PX

    window = NotebookWindow()
    assert window.layout.min_width == f"{MIN_WIDTH_PX}px" and window.layout.width == "100%"
    window.beside()
    assert (window.layout.flex, window.layout.width) == ("1 1 280px", "auto")
    assert window.layout.min_width == f"{MIN_WIDTH_PX}px"


def test_notebook_window_checks_its_height():
    from tmlib.viz import NotebookWindow

    with pytest.raises(ValueError, match="height"):
        NotebookWindow(height=10)


def node():
    """Node.js, which checks the widgets' JavaScript: a declared dependency of the tests
    (``.ci/run`` installs it), so a machine without it fails them and says how to get it."""
    path = shutil.which("node")
    if path is None:
        pytest.fail("these tests need Node.js to parse JavaScript: apt-get install nodejs")
    return path


def test_widget_javascript_parses(tmp_path):
    from tmlib.viz.notebook import _ESM

    module = tmp_path / "widget.mjs"
    module.write_text(_ESM, encoding="utf-8")
    done = subprocess.run([node(), "--check", str(module)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "export default { render }" in _ESM
    # The view says what it is doing until the viewer shows, and why if it cannot.
    for words in ("loading the 3D view", "The 3D view did not start: ", "Re-run the cell"):
        assert words in _ESM
    assert "__LOAD_TIMEOUT_S__" not in _ESM and "__MIN_WIDTH_PX__" not in _ESM
    # Zero sizes (a hidden tab) are never passed on to the viewer.
    assert "if (w > 0 && h > 0) fit(w, h)" in _ESM


def _fresh_python(code):
    """What ``code`` prints in a fresh interpreter, split into words."""
    env = dict(os.environ, PYTHONPATH=str(ROOT_DIR))
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    return run.stdout.split()


def test_import_tmlib_does_not_load_meshcat():
    code = "import sys, tmlib; print('meshcat' in sys.modules, 'tmlib.viz' in sys.modules)"
    assert _fresh_python(code) == ["False", "False"]
    code = "import sys, tmlib.viz; print('anywidget' in sys.modules)"
    assert _fresh_python(code) == ["False"]
