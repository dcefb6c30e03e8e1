"""The sketch pad and the teach pendant: their logic over plain data, the widgets driven
from code, and the arm they drive (the real client on the real simulator)."""

import contextlib
import math
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmlib import Teachmover, cart_disp, joints, kinematics
from tmlib.drawing import LETTER, MENU, SHAPES, Sheet, parse_points, place, plan_drawing
from tmlib.drawing.job import DrawingJob
from tmlib.drawing.strokes import resample
from tmlib.sim import Simulator
from tmlib.sim.pty import PtyServer
from tmlib.viz import ArmView, RecordingWindow
from tmlib.viz.scene import ROOT
from tmlib.widgets import (
    JOG_KEYS,
    SPEEDS,
    JobRunner,
    PendantModel,
    SketchModel,
    SketchPad,
    TeachPendant,
    follow_frames,
    jog_steps,
    route_event,
    running_job,
)
from tmlib.widgets.canvas import CANVAS_ESM, SketchCanvas
from tmlib.widgets.jobs import lead_in
from tmlib.widgets.sketch import EVENT_TYPES, FOLLOW_CLEARANCE, FOLLOW_SPACING

ROOT_DIR = Path(__file__).resolve().parents[1]
SIM = "teachmover://sim?timescale=0"


def events(*points, end=True):
    """Pointer events of one stroke through ``points`` (pad pixels)."""
    (x0, y0), rest = points[0], points[1:]
    out = [{"type": "down", "x": x0, "y": y0}]
    out += [{"type": "move", "x": x, "y": y} for x, y in rest]
    if end:
        out.append({"type": "up"})
    return out


def readout_cells(pendant):
    """The pendant's readout as the browser shows it: name -> text of its cell."""
    return dict(re.findall(r'data-tm="readout-(\w+)">([^<]*)<', pendant.readout.value))


def received(sim):
    return sim.firmware._rx_free  # when the last character from the host arrived


# --- pointer events -> strokes ---------------------------------------------------------


def test_pointer_events_make_strokes_and_thin_close_points():
    pad = SketchModel(min_distance=2.0)
    pad.pointer_down(100, 100)
    kept = [pad.pointer_move(x, 100) for x in (100.5, 101.9, 102.0, 103.0, 104.5, 110)]
    assert kept == [False, False, True, False, True, True]
    assert pad.current == [(100, 100), (102, 100), (104.5, 100), (110, 100)]
    stroke = pad.pointer_up(110.5, 100)  # too close to 110 to add
    assert stroke == [(100, 100), (102, 100), (104.5, 100), (110, 100)]
    assert pad.strokes == [stroke] and pad.current is None
    # Every kept point is at least min_distance from the one before.
    gaps = np.linalg.norm(np.diff(np.array(stroke), axis=0), axis=1)
    assert gaps.min() >= 2.0


def test_moves_without_a_stroke_are_hovering_and_dots_are_strokes():
    pad = SketchModel()
    assert pad.pointer_move(10, 10) is False and pad.pointer_up() is None
    pad.pointer_down(20, 30)
    assert pad.pointer_up() == [(20, 30)]
    pad.pointer_down(1, 1)
    pad.pointer_down(50, 50)  # a down before the up finishes the first stroke
    pad.pointer_up()
    assert pad.strokes == [[(20, 30)], [(1, 1)], [(50, 50)]]


def test_points_off_the_pad_are_moved_onto_its_edge():
    pad = SketchModel(width=550)
    for e in events((-40, 10), (600, 500)):
        route_event(pad, e)
    assert pad.strokes == [[(0, 10), (550, 425)]]
    assert LETTER.contains(pad.to_sheet(pad.strokes[0])).all()


def test_undo_takes_back_the_stroke_in_progress_then_finished_ones_and_clear_empties():
    pad = SketchModel()
    for e in events((10, 10), (40, 10)) + events((10, 50), (40, 50)) + events((5, 5), end=False):
        route_event(pad, e)
    assert pad.undo() == [(5, 5)] and len(pad.strokes) == 2
    route_event(pad, {"type": "undo"})
    assert pad.strokes == [[(10, 10), (40, 10)]]
    route_event(pad, {"type": "clear"})
    assert pad.strokes == [] and pad.undo() is None


@pytest.mark.parametrize(
    "event, message",
    [
        ({"type": "down", "x": 1}, "needs y"),
        ({"type": "move", "x": "left", "y": 2}, "two numbers"),
        ({"type": "down", "x": math.nan, "y": 2}, "finite"),
        ({"type": "draw"}, "unknown pad event 'draw'"),
        (["down", 1, 2], "a dict"),
    ],
)
def test_bad_events_are_refused_with_a_reason(event, message):
    pad = SketchModel()
    with pytest.raises(ValueError, match=message):
        route_event(pad, event)
    assert pad.strokes == []


def test_pixels_map_onto_the_letter_sheet_as_seen_from_behind_the_arm():
    pad = SketchModel(width=550)
    assert pad.ppi == 50 and pad.height == 425
    corners = pad.to_sheet([(0, 0), (550, 0), (550, 425), (0, 425)])
    # top left of the pad = far edge, arm's left; bottom right = near edge, arm's right
    assert corners.tolist() == [[10.5, 5.5], [10.5, -5.5], [2.0, -5.5], [2.0, 5.5]]
    assert pad.to_sheet([(275, 275)]).tolist() == [[5.0, 0.0]]  # Cal Pt
    a4 = SketchModel(width=600, sheet=Sheet("A4", 297 / 25.4, 210 / 25.4, 2.0))
    assert np.allclose(a4.to_sheet([(600, 0)]), [[2 + 210 / 25.4, -297 / 50.8]])


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.lists(
            st.tuples(st.floats(0, 550), st.floats(0, 425)),
            min_size=1,
            max_size=8,
        ),
        min_size=1,
        max_size=4,
    )
)
def test_place_puts_the_pad_strokes_where_the_pixel_mapping_says(strokes):
    pad = SketchModel()
    pad.load_strokes(strokes)
    placed = pad.sheet_strokes()  # through tmlib.drawing.place, checked on the sheet
    for s, p in zip(pad.strokes, placed, strict=True):
        assert np.allclose(p, pad.to_sheet(s), atol=1e-9)
        assert np.allclose(pad.to_pixels(p), s, atol=1e-6)


def test_a_saved_sketch_stands_in_for_the_mouse():
    pad = SketchModel()
    for e in events((100, 100), (150, 120), (200, 100)) + events((300, 300)):
        route_event(pad, e)
    again = SketchModel()
    again.load_strokes(parse_points(pad.points_text()))
    assert again.strokes == pad.strokes
    with pytest.raises(ValueError, match="units"):
        again.load_strokes(pad.strokes, units="cm")
    with pytest.raises(ValueError, match=r"stroke 1, point 0 at \(600, 10\) px is off the pad"):
        again.load_strokes([[(1, 1)], [(600, 10)]])
    with pytest.raises(ValueError, match=r"point 1 at \(1, 0\) in is off the pad's sheet"):
        again.load_strokes([[(5, 0), (1, 0)]], units="in")
    assert again.strokes == pad.strokes  # a refused load changes nothing


# --- the arm follows a stroke ------------------------------------------------------------


def _pen_track(window):
    """The pen's positions (frames, 3) in the last animation a window was sent."""
    anim = [c for c in window.commands if c.kind == "set_animation"][-1].unpack()
    (clip,) = [a for a in anim["animations"] if a["path"] == f"{ROOT}/arm/pen"]
    (track,) = [t for t in clip["clip"]["tracks"] if t["name"] == ".position"]
    return np.frombuffer(track["values"].data, dtype="<f4").reshape(-1, 3)


def test_a_new_stroke_poses_the_arm_where_cart_cmd_and_forward_say():
    window = RecordingWindow()
    pad = SketchPad(view=ArmView(window))
    for e in events((275, 275), (325, 275), (325, 225)):  # Cal Pt, 1 in right, 1 in up
        pad.handle_event(e)
    inches = pad.model.to_sheet(pad.model.strokes[0])
    assert inches.tolist() == [[5, 0], [5, -1], [6, -1]]
    frames = pad.last_frames
    # The frames are cart_cmd of the pen straight down over the stroke, resampled.
    along = resample(inches, FOLLOW_SPACING)[0]
    on_paper = kinematics.cart_disp(frames)
    down = np.abs(on_paper[:, 2]) < 0.012  # on the paper, to the arm's resolution
    assert np.allclose(on_paper[down][:, :2], along, atol=0.012)  # the arm's resolution
    assert np.allclose(on_paper[:, 3], -90, atol=0.2)
    # The view animated exactly those frames: the pen's track is forward() of them.
    tips = kinematics.forward(joints.steps_to_angles(frames))[:, :3]
    assert np.allclose(_pen_track(window), tips, atol=1e-4)
    # It ends with the pen lifted above the stroke's end.
    end = kinematics.cart_cmd([6, -1, FOLLOW_CLEARANCE, -90, 0, 0])
    assert np.allclose(pad.view.pose, joints.steps_to_angles(end))
    assert np.allclose(pad.view.tool_point(), [6, -1, FOLLOW_CLEARANCE], atol=0.012)
    assert any(p.startswith(f"{ROOT}/ink/job") for p in pad.view.scene.paths())
    assert pad.last_message == "stroke 1: 3 points, 2.00 in long"


def test_an_unreachable_stroke_is_a_message_in_the_widget_not_an_exception():
    far = Sheet("far away", width=6.0, depth=6.0, x_near=10.0)  # beyond 14 in is out of reach
    pad = SketchPad(view=ArmView(), sheet=far)
    pose_before = pad.view.pose.copy()
    for e in events((150, 250), (150, 10)):
        pad.handle_event(e)
    assert len(pad.model.strokes) == 1  # the stroke is kept: the student sees it
    assert "cannot draw it" in pad.last_message and "out of reach" in pad.last_message
    assert "b00020" in pad.message.value  # shown in red
    assert np.array_equal(pad.view.pose, pose_before)
    with pytest.raises(kinematics.Unreachable, match="stroke 0"):
        follow_frames(pad.model.to_sheet(pad.model.strokes[0]))


def test_a_click_is_a_dot_the_arm_dabs():
    pad = SketchPad(view=ArmView())
    for e in events((275, 275)):
        pad.handle_event(e)
    assert pad.model.strokes == [[(275, 275)]]
    on_paper = kinematics.cart_disp(pad.last_frames)
    assert np.abs(on_paper[:, :2] - [5, 0]).max() < 0.012  # straight down and up at Cal Pt
    assert on_paper[:, 2].min() == pytest.approx(0, abs=0.012)
    assert pad.last_message == "stroke 1: a dot"


def test_undo_and_clear_redraw_the_view_ink_and_the_canvas():
    pad = SketchPad(view=ArmView())
    for e in events((100, 100), (200, 100)) + events((100, 200), (200, 200)):
        pad.handle_event(e)
    assert pad.canvas.strokes == [[[100, 100], [200, 100]], [[100, 200], [200, 200]]]
    pad.undo_button.click()
    assert pad.canvas.strokes == [[[100, 100], [200, 100]]]
    ink = [p for p in pad.view.scene.paths() if "/ink/" in p]
    assert ink == [f"{ROOT}/ink/stroke0000"]
    pad.clear_button.click()
    assert pad.model.strokes == [] and pad.canvas.strokes == []
    assert not [p for p in pad.view.scene.paths() if "/ink/" in p]
    pad.undo_button.click()
    assert pad.last_message == "nothing to undo"


def test_after_clear_the_same_picture_loads_again():
    pad = SketchPad(view=ArmView())
    pad.menu.value = "heart"
    pad.clear()
    assert pad.menu.value == "(pick a picture)" and pad.model.strokes == []
    pad.menu.value = "heart"
    assert len(pad.model.strokes) == len(SHAPES["heart"])


# --- the picture menu ----------------------------------------------------------------------


@pytest.mark.parametrize("name", MENU)
def test_the_menu_loads_each_shape_into_the_pad_and_the_view(name):
    pad = SketchPad(view=ArmView())
    pad.menu.value = name
    assert len(pad.model.strokes) == len(SHAPES[name])
    expected = place(SHAPES[name])
    for got, want in zip(pad.model.sheet_strokes(), expected, strict=True):
        assert np.allclose(got, want, atol=1e-6)
    n = len(SHAPES[name])
    assert pad.last_message == f"{name}: {n} stroke{'' if n == 1 else 's'}"  # "1 stroke"
    assert [p for p in pad.view.scene.paths() if "/ink/" in p]
    first = expected[0][0]
    assert np.allclose(pad.view.tool_point(), [*first, FOLLOW_CLEARANCE], atol=0.012)


def test_the_menu_lists_the_pictures_of_figure_6_1():
    pad = SketchPad(view=ArmView())
    assert list(pad.menu.options[1:]) == list(MENU)


# --- the teach pendant: keys -> step vectors ---------------------------------------------


@pytest.mark.parametrize("key", JOG_KEYS)
def test_each_joint_key_moves_its_own_joint_and_nothing_else(key):
    joint = {"B": 0, "S": 1, "E": 2, "P": 3, "R": 4, "G": 5}[key]
    start = kinematics.cart_cmd([8, 1, 3, -45, 10, 1.0])
    for direction in (1, -1):
        steps = jog_steps(key, direction, degrees=5, inches=0.25)
        dq = joints.steps_to_angles(start + steps) - joints.steps_to_angles(start)
        want = 0.25 if key == "G" else math.radians(5)
        # Its joint moves by the press (to within one half-step of its motor) ...
        assert dq[joint] == pytest.approx(direction * want, rel=0.02)
        # ... and the coupled ones hold: the forearm's and hand's angles, the opening.
        others = np.delete(dq, joint)
        assert np.abs(others).max() < 1e-12


def test_the_documented_step_vectors():
    assert jog_steps("B", 1).tolist() == [98, 0, 0, 0, 0, 0]
    assert jog_steps("S", 1).tolist() == [0, -98, 0, 0, 0, 0]
    assert jog_steps("E", -1).tolist() == [0, 0, 58, 0, 0, 58]  # the hand motor follows
    assert jog_steps("P", 1).tolist() == [0, 0, 0, -21, -21, 0]
    assert jog_steps("R", 1).tolist() == [0, 0, 0, -21, 21, 0]
    assert jog_steps("G", 1).tolist() == [0, 0, 0, 0, 0, 93]
    assert jog_steps("B", 1, degrees=1).tolist() == [20, 0, 0, 0, 0, 0]
    with pytest.raises(ValueError, match="direction"):
        jog_steps("B", 2)
    with pytest.raises(ValueError, match="positive"):
        jog_steps("B", 1, degrees=0)


# --- the teach pendant on the simulated arm --------------------------------------------------


def test_jog_keys_move_the_simulated_arm_and_the_readout_follows():
    with Teachmover(SIM) as arm:
        arm.pabs(kinematics.cart_cmd([8, 0, 4, -45, 0, 1.0]))
        view = ArmView()
        pendant = TeachPendant(arm, view)
        sim = arm.simulator
        for key in JOG_KEYS:
            for sign in "+-":
                before = np.array(arm.registers)
                text = pendant.press(key + sign)
                step = jog_steps(key, 1 if sign == "+" else -1)
                assert text == f"{key}{sign}: moved {step.tolist()} half-steps"
                assert np.array_equal(np.array(arm.registers) - before, step)
                assert sim.registers == list(arm.registers)
                readout = pendant.model.readout()
                assert list(readout.values()) == pytest.approx(arm.cart_disp().tolist())
                assert np.allclose(view.pose, joints.steps_to_angles(arm.steps))
                shown = readout_cells(pendant)
                assert [float(shown[n]) for n in "x y z".split()] == pytest.approx(
                    arm.cart_disp()[:3], abs=5e-4
                )
                assert [float(shown[n]) for n in ("pitch", "roll")] == pytest.approx(
                    arm.cart_disp()[3:5], abs=0.05
                )
        # The buttons call the same handlers.
        pendant.buttons["B+"].click()
        assert arm.registers[0] == jog_steps("B", 1)[0]
        assert "B+: moved" in pendant.last_message


def test_an_out_of_range_jog_is_refused_with_a_message_and_nothing_is_sent():
    with Teachmover(SIM) as arm:  # Home: the arm stretched out
        pendant = TeachPendant(arm)
        sim = arm.simulator
        sent = received(sim)
        text = pendant.press("S-")  # the elbow would bend backwards past straight
        assert text.startswith("S-: refused, nothing moved.") and "elbow bend" in text
        assert "b00020" in pendant.message.value
        assert received(sim) == sent and sim.registers == [0] * 6 == list(arm.registers)
        # The base goes to its 90 degree stop and no further.
        presses = [pendant.press("B+") for _ in range(19)]
        assert all("moved" in t for t in presses[:18])
        assert "refused" in presses[18] and "base" in presses[18]
        assert arm.registers[0] == 18 * 98 == sim.registers[0]


def test_speed_cycles_through_the_named_speeds_and_is_used_for_moves():
    with Teachmover(SIM, speed=240) as arm:
        pendant = TeachPendant(arm)
        seen = [pendant.press("SPEED") for _ in range(4)]
        assert seen == [
            "SPEED: slow (SP 140)",
            "SPEED: medium (SP 190)",
            "SPEED: fast (SP 240)",
            "SPEED: slow (SP 140)",
        ]
        assert arm.speed == 140 and readout_cells(pendant)["sp"] == "140"
        with pytest.raises(ValueError, match="speed"):
            pendant.model.set_speed(300)
        assert [sp for _, sp in SPEEDS] == [140, 190, 240]


def test_grip_closes_on_a_block_and_reports_its_width():
    url = "teachmover://sim?timescale=0&pen=0&pose=Cal+Pt"
    with Teachmover(url, pose="Cal Pt") as arm:
        arm.prel_cart([0, 0, 0.5, 0, 0, 2])
        arm.simulator.place_block(1.25, 5, 0)
        pendant = TeachPendant(arm)
        text = pendant.press("GRIP")
        assert text.startswith("GRIP: holding 1.2")
        width = float(text.split()[2])
        assert width == pytest.approx(1.25, abs=0.01)
        assert readout_cells(pendant)["grip"] == f"{arm.cart_disp()[5]:.3f}"


def test_free_on_the_simulator_turns_the_motors_off_and_sets_the_arm_at_cal_pt():
    with Teachmover(SIM) as arm:
        pendant = TeachPendant(arm, free_at="Cal Pt")
        pendant.press("B+")
        text = pendant.press("FREE")
        sim = arm.simulator
        assert text == (
            "FREE: motors off, registers zeroed, and the simulated arm moved to Cal Pt, "
            "where its pen left a dot that drawing reports leave out"
        )
        assert sim.firmware.motor_current is False and sim.registers == [0] * 6
        [dot] = arm.ink.strokes  # the pen landed on the paper at Cal Pt: one point
        assert dot.shape == (1, 2) and np.allclose(dot[0], [5, 0], atol=0.01)
        assert arm.pose == "Cal Pt"
        assert np.allclose(arm.cart_disp(), [5, 0, 0, -90, 0, 0], atol=0.012)
        assert np.allclose(sim.world.pose(), arm.cart_disp())
        assert pendant.press("S+").startswith("S+: moved")  # the motors come on again
        assert sim.firmware.motor_current is True


def test_free_says_when_the_pen_lands_in_the_air():
    with Teachmover(SIM) as arm:
        text = TeachPendant(arm, free_at="Cal Pt--").press("FREE")
        assert text == (
            "FREE: motors off, registers zeroed, and the simulated arm moved to Cal Pt--"
        )
        assert arm.ink.strokes == []  # Cal Pt-- holds the pen 3 in above the paper


def test_free_between_stop_and_resume_keeps_its_dot_out_of_the_report():
    # The student stops the house before its last stroke, presses FREE (the arm is
    # set at Cal Pt, the pen on the paper) and resumes: the job goes up from there.
    plan = plan_drawing(place(SHAPES["house"], size=3, center=(8, 0)))
    with Teachmover(SIM) as arm:
        job = None

        def stop_before_the_last_stroke(done, total):
            if job.moves[done].kind == "travel" and job.moves[done].stroke == 2:
                job.progress = None
                job.stop()

        job = DrawingJob(arm, plan, progress=stop_before_the_last_stroke)
        assert job.run().stopped
        pendant = TeachPendant(arm)
        assert "left a dot" in pendant.press("FREE")
        report = job.resume()
        assert job.finished and not report.stopped
        assert report.ink_deviation <= report.within  # the dot 1.5 in away is not counted
        assert report.ink_coverage == 1.0
        assert report.ink_gap <= report.within
        dots = [s for s in arm.ink.strokes if np.allclose(s[0], [5, 0], atol=0.01)]
        assert len(dots) == 1  # it is on the paper, all the same
        assert not any(np.allclose(s[0], [5, 0], atol=0.01) for s in job.ink())
        # a fresh job after another FREE leaves it out too
        pendant.press("FREE")
        again = DrawingJob(arm, plan).run()
        assert again.ink_deviation <= again.within and again.ink_coverage == 1.0


@contextlib.contextmanager
def arm_on_pty(**options):
    """A client on a pseudo-terminal: to it, a real arm (no simulator to press keys on)."""
    sim = Simulator(timescale=0, **options)
    with PtyServer(sim) as server, Teachmover(server.device) as arm:
        assert arm.simulator is None
        yield arm, sim


def test_free_on_a_real_arm_warns_first_and_then_resets():
    with arm_on_pty() as (arm, sim):
        pendant = TeachPendant(arm)
        pendant.press("B+")
        sent = received(sim)
        text = pendant.press("FREE")
        assert "the arm falls" in text and "press FREE again" in text
        assert received(sim) == sent and sim.registers[0] == 98  # nothing sent yet
        pendant.press("B-")  # another key first: FREE warns again
        assert "the arm falls" in pendant.press("FREE")
        assert sim.registers[0] == 0 and sim.firmware.motor_current is True
        text = pendant.press("FREE")
        assert text.startswith("FREE: motors off; set the arm by hand at Cal Pt")
        assert sim.registers == [0] * 6 and sim.firmware.motor_current is False
        assert arm.pose == "Cal Pt"


# --- "draw it" and STOP ------------------------------------------------------------------------


def test_draw_it_runs_the_sketch_on_the_simulated_arm():
    url = "teachmover://sim?timescale=0&pose=Cal+Pt--"
    with Teachmover(url, pose="Cal Pt--") as arm:
        pad = SketchPad(arm, ArmView())
        for e in events((250, 200), (300, 200), (300, 250)):
            pad.handle_event(e)
        runner = pad.draw_it(wait=True)
        report = runner.report
        assert runner.state == "done" and not report.stopped
        # The runner made the first move (the lead-in) while it planned: it counts.
        assert runner.lead_moves == 1
        total = report.total + runner.lead_moves
        assert pad.progress.value == pad.progress.max == total
        assert report.moves_sent == report.total
        assert report.ink_coverage == 1.0 and report.ink_deviation <= 0.011
        assert pad.last_message.startswith(f"done: {total} moves, ")
        assert running_job(arm) is None
        # The simulator's ink is the sketch, on the sheet where the pad shows it.
        ink = np.vstack(arm.simulator.ink)
        placed = pad.model.to_sheet(pad.model.strokes[0])
        assert np.abs(ink.min(axis=0) - placed.min(axis=0)).max() < 0.02
        assert np.abs(ink.max(axis=0) - placed.max(axis=0)).max() < 0.02


def test_draw_it_without_an_arm_or_a_sketch_says_why():
    pad = SketchPad(view=ArmView())
    pad.draw_button.click()
    assert pad.last_message.startswith("no arm to draw on")
    with Teachmover(SIM) as arm:
        pad = SketchPad(arm, ArmView())
        assert pad.draw_it() is None
        assert pad.last_message == "the pad is blank: draw something first"


def moves_made(pad, n):
    """An event set once ``pad``'s job has made ``n`` moves (its progress says so)."""
    reached = threading.Event()
    progress = pad._progress

    def watch(done, total):
        progress(done, total)
        if done >= n:
            reached.set()

    pad._progress = watch
    return reached


# Real time: the house is ~12 s of arm time, so a STOP after a few moves lands while
# it draws however busy the machine is (the tests wait on the job's progress).
REAL_TIME = "teachmover://sim?timescale=1&pose=Cal+Pt--"


def test_stop_during_a_drawing_job_in_its_thread_stops_it():
    with Teachmover(REAL_TIME, pose="Cal Pt--") as arm:
        pad = SketchPad(arm, ArmView())
        pendant = TeachPendant(arm)
        pad.load_shape("house")
        reached = moves_made(pad, 3)
        runner = pad.draw_it()
        assert runner.running and running_job(arm) is runner
        # While it runs, "draw it" and "resume" are off and say why.
        for button in (pad.draw_button, pad.resume_button):
            assert button.disabled and button.tooltip.startswith("the arm is busy")
        assert reached.wait(timeout=60), pad.last_message
        # A stroke drawn meanwhile is kept, and the view is left to the job.
        frames = pad.last_frames
        pad.draw_stroke([(20, 20), (60, 20)])
        assert pad.last_frames is frames and len(pad.model.strokes) == 4
        # While it draws, the pendant may not move the arm under it.
        assert "a drawing job is running" in pendant.press("B+")
        assert pendant.press("STOP") == "STOP: stopped"  # presses the simulator's STOP key
        runner.wait(timeout=10)
        assert runner.state == "stopped" and runner.report.stopped
        assert runner.report.done < runner.report.total
        done = runner.report.done + runner.lead_moves
        total = runner.report.total + runner.lead_moves
        assert pad.last_message.startswith(f"stopped by STOP after {done} of {total} moves")
        assert not pad.draw_button.disabled and not pad.resume_button.disabled
        assert running_job(arm) is None
        # The pendant's readout shows where the arm stopped, not where its last key left it.
        x = f"{pendant.model.readout()['x']:.3f}"
        assert f'<td data-tm="readout-x">{x}</td>' in pendant.readout.value
        assert f"{cart_disp(arm.steps)[0]:.3f}" == x
        assert arm.simulator.registers == list(arm.registers)
        # The arm stopped mid-drawing, not at the plan's end.
        assert tuple(arm.steps) != runner.plan.moves[-1].registers
        assert pendant.press("B+").startswith("B+: moved")


def test_resume_after_stop_finishes_the_picture():
    with Teachmover(REAL_TIME, pose="Cal Pt--") as arm:
        pad = SketchPad(arm, ArmView())
        assert pad.resume() is None and pad.last_message == "nothing to resume: press draw it"
        pad.load_shape("square", size=2)
        reached = moves_made(pad, 4)
        runner = pad.draw_it()
        assert reached.wait(timeout=60), pad.last_message
        pad.stop_button.click()
        assert runner.state == "stopped" and runner.report.done < runner.report.total
        pad.resume_button.click()
        runner.wait(timeout=30)
        report = runner.report
        assert runner.state == "done" and report.done == report.total
        assert report.ink_coverage == 1.0 and report.ink_deviation <= 0.011
        assert pad.progress.value == pad.progress.max == report.total + runner.lead_moves
        assert pad.last_message.startswith("done")


def test_clear_after_stop_leaves_nothing_to_resume():
    with Teachmover(REAL_TIME, pose="Cal Pt--") as arm:
        pad = SketchPad(arm, ArmView())
        pad.load_shape("house")
        reached = moves_made(pad, 3)
        runner = pad.draw_it()
        assert reached.wait(timeout=60), pad.last_message
        pad.stop_button.click()
        assert runner.state == "stopped"
        pad.clear_button.click()
        steps = arm.steps.copy()
        assert pad.resume() is None and pad.last_message == "nothing to resume: press draw it"
        assert running_job(arm) is None and (arm.steps == steps).all()  # nothing drawn


def test_draw_it_starts_moving_while_it_plans():
    """The lead-in (to above the first stroke) is under way before the plan is made:
    here the planner waits for the simulated motors to leave where they started,
    which they would never do if the job waited for the plan."""
    import tmlib.drawing

    plan_drawing_now, seen = tmlib.drawing.plan_drawing, {}
    with Teachmover(REAL_TIME, pose="Cal Pt--") as arm:
        sim, start = arm.simulator, arm.steps.copy()

        def plan_once_the_arm_moves(strokes, **options):
            end = time.monotonic() + 60
            while (sim.true_steps == start).all() and time.monotonic() < end:
                time.sleep(0.005)
            seen["moved"] = not (sim.true_steps == start).all()
            return plan_drawing_now(strokes, **options)

        pad = SketchPad(arm, ArmView(), follow=False)
        pad.load_shape("house")
        lead = lead_in(arm.steps, pad.model.sheet_strokes())
        tmlib.drawing.plan_drawing = plan_once_the_arm_moves
        try:
            reached = moves_made(pad, 2)
            runner = pad.draw_it()
            assert reached.wait(timeout=60), pad.last_message
            pad.stop()
        finally:
            tmlib.drawing.plan_drawing = plan_drawing_now
        assert seen["moved"], "the arm did not move before the plan was made"
        # The lead-in was the plan's first move, and it counts as one: the job does not
        # make it again.
        assert lead == runner.plan.moves[0].registers and runner.lead_moves == 1
        assert runner.report.total + runner.lead_moves == len(runner.plan.moves)


def test_stop_from_the_pad_while_planning_or_drawing_ends_the_job():
    url = "teachmover://sim?timescale=0.1&pose=Cal+Pt--"
    with Teachmover(url, pose="Cal Pt--") as arm:
        pad = SketchPad(arm, ArmView())
        pad.load_shape("square")
        runner = pad.draw_it()
        pad.stop_button.click()  # at once: most likely still planning
        runner.wait(timeout=20)
        assert runner.state == "stopped"
        assert pad.last_message.startswith("stopped")


def test_a_failed_plan_is_reported_in_the_widget():
    far = Sheet("far away", width=6.0, depth=6.0, x_near=10.0)
    with Teachmover(SIM) as arm:
        pad = SketchPad(arm, ArmView(), sheet=far, follow=False)
        for e in events((150, 250), (150, 10)):
            pad.handle_event(e)
        runner = pad.draw_it(wait=True)
        assert runner.state == "failed" and runner.error.startswith("Unreachable")
        assert pad.last_message.startswith("failed: Unreachable") and "b00020" in pad.message.value


def test_job_runner_runs_a_plan_without_widgets():
    url = "teachmover://sim?timescale=0&pose=Cal+Pt--"
    seen = []
    with Teachmover(url, pose="Cal Pt--") as arm:
        runner = JobRunner(
            arm, place(SHAPES["circle"], size=2), progress=lambda d, t: seen.append(d)
        )
        runner.start().wait(timeout=60)
        assert runner.state == "done", runner.error
        lead = runner.lead_moves  # the move made while it planned
        assert seen[0] == lead and seen[-1] == runner.report.total + lead
        assert len(runner.plan) == len(plan_drawing(place(SHAPES["circle"], size=2)))
        with pytest.raises(RuntimeError, match="started already"):
            runner.start()


# --- the browser side --------------------------------------------------------------------------


def test_canvas_javascript_parses(tmp_path):
    module = tmp_path / "canvas.mjs"
    module.write_text(CANVAS_ESM, encoding="utf-8")
    node = shutil.which("node")
    if node is None:  # a declared dependency of the tests (.ci/run installs it)
        pytest.fail("this test needs Node.js to parse JavaScript: apt-get install nodejs")
    done = subprocess.run([node, "--check", str(module)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    for hook in ('dataset.tm = "sketch-canvas"', "export default { render }"):
        assert hook in CANVAS_ESM
    # Every message the canvas sends is one the kernel routes.
    sent = set(re.findall(r'model\.send\(\{ type: "(\w+)"', CANVAS_ESM))
    assert sent == {"down", "move", "up"} and sent <= set(EVENT_TYPES)


def test_canvas_messages_reach_the_pad():
    pad = SketchPad(view=ArmView())
    canvas = pad.canvas
    for e in events((100, 100), (140, 100)):
        canvas._on_browser_message(canvas, e, [])  # what a browser's model.send arrives as
    assert pad.model.strokes == [[(100, 100), (140, 100)]]
    assert canvas.strokes == [[[100, 100], [140, 100]]]
    canvas._on_browser_message(canvas, {"type": "nonsense"}, [])
    assert "unknown pad event" in pad.last_message
    assert isinstance(SketchCanvas(), SketchCanvas)


def test_every_control_has_a_stable_class_for_browser_tests():
    with Teachmover(SIM) as arm:
        pendant = TeachPendant(arm)
        pad = SketchPad(arm, ArmView())
    classes = {name: b._dom_classes for name, b in pendant.buttons.items()}
    for key in JOG_KEYS:
        assert f"tm-jog-{key}-plus" in classes[f"{key}+"]
        assert f"tm-jog-{key}-minus" in classes[f"{key}-"]
    for label in ("SPEED", "GRIP", "FREE", "STOP"):
        assert f"tm-{label.lower()}" in classes[label]
    assert "tm-readout" in pendant.readout._dom_classes
    for widget, name in [
        (pad.resume_button, "resume"),
        (pad.undo_button, "undo"),
        (pad.clear_button, "clear"),
        (pad.draw_button, "draw"),
        (pad.stop_button, "stop"),
        (pad.menu, "menu"),
    ]:
        assert f"tm-{name}" in widget._dom_classes
    assert "tm-message" in pad.message._dom_classes


def test_a_pad_made_without_a_view_shows_the_3d_view_in_the_widget():
    from tmlib.viz import NotebookWindow

    pad = SketchPad()
    assert isinstance(pad.view.window, NotebookWindow)
    assert pad.view.window in pad.children[1].children


def _seen_in_pane(view, width, height, points):
    """Which arm-frame points (inches) meshcat's default camera (75 deg high) shows in a
    width x height pane, from the scene's own root transform and camera position."""
    for c in view.scene.commands():  # the scene always sets both up
        u = c.unpack()
        if u["type"] == "set_transform" and u["path"] == ROOT:
            root = np.array(u["matrix"], dtype=float).reshape(4, 4).T  # column-major
        if u["type"] == "set_property" and u["path"].startswith("/Cameras/"):
            eye = np.array(u["value"], dtype=float)
    world = points @ root[:3, :3].T + root[:3, 3]
    world = world[:, [0, 2, 1]] * [1, 1, -1]  # z up -> meshcat's y-up camera frame
    forward = -eye / np.linalg.norm(eye)  # the camera looks at the origin, y up
    right = np.cross(forward, [0, 1, 0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = world - eye
    depth = rel @ forward
    half_h = math.tan(math.radians(75 / 2))
    x = (rel @ right) / depth / (half_h * width / height)
    y = (rel @ up) / depth / half_h
    return (depth > 0) & (np.abs(x) < 1) & (np.abs(y) < 1)


@pytest.mark.parametrize("pose", ["Home", "Cal Pt", "Cal Pt--"])
def test_the_pads_narrow_3d_view_shows_the_whole_arm(pose):
    pad = SketchPad()
    q = joints.steps_to_angles(kinematics.named_pose_steps(pose))
    points = kinematics.joint_positions(q)
    pane = (300, pad.model.height)  # the pad's 3D view beside the 550 px canvas on a laptop
    seen = _seen_in_pane(pad.view, *pane, points)
    assert seen.all(), f"{pose}: joints {np.flatnonzero(~seen)} are outside the pad's view"
    # meshcat's default camera, which a wide view keeps, would cut the arm at Home
    if pose == "Home":
        assert not _seen_in_pane(ArmView(), *pane, points).all()


def test_import_tmlib_widgets_loads_no_widget_library():
    code = (
        "import sys, tmlib.widgets; "
        "print('ipywidgets' in sys.modules, 'anywidget' in sys.modules, 'meshcat' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT_DIR)),
    )
    assert out.stdout.split() == ["False", "False", "False"]


def test_pendant_refuses_while_another_thread_draws_on_the_same_arm():
    # Two pendants on one arm share its job: either one's STOP ends it.
    with Teachmover(REAL_TIME, pose="Cal Pt--") as arm:
        first, second = PendantModel(arm), PendantModel(arm)
        started = threading.Event()
        runner = JobRunner(
            arm, place(SHAPES["fish"]), progress=lambda d, t: d >= 2 and started.set()
        )
        runner.start()
        assert started.wait(timeout=30)
        assert "refused" in first.jog("B", 1)
        assert second.stop() == "STOP: stopped"
        assert runner.state == "stopped"
