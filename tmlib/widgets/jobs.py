"""A drawing job in a background thread, so the widgets' STOP works while it runs.

``JobRunner`` plans the strokes (``tmlib.drawing.plan_drawing``) and runs them
with ``tmlib.drawing.job.DrawingJob`` in a thread of its own. The kernel stays
free to handle button clicks meanwhile: the pad's and the pendant's STOP call
``stop()``. While it runs it holds the arm (``tmlib.drawing.registry``): a
second runner on the same arm is refused (``ArmBusy``), the pendant refuses
to jog the arm under it and any pendant's STOP finds it.

The arm starts at once. Planning a picture takes a noticeable fraction of a
second (more on a busy machine), but the job's first move is known before the
plan is: from where the arm is, straight up if the pen is on the paper, else
to above the first stroke's start at the plan's clearance (``lead_in``). The
runner makes that move while the plan is computed beside it, and the job then
starts from where the move left the arm. Its animation goes to the view from
``start()`` itself, before the thread starts: on a busy machine the first thing
the page hears after the click is the first move.
"""

from __future__ import annotations

import inspect
import threading
import time

import numpy as np

from .. import arm as _arm
from .. import cart_disp
from ..drawing.registry import claim_arm, release_arm

__all__ = ["JobRunner", "STATES", "lead_in"]

#: What a runner is doing: ``state`` goes from "new" through "planning" and
#: "drawing" to one of the last three.
STATES = ("new", "planning", "drawing", "done", "stopped", "failed")


def _plan_settings(options):
    """``plan_drawing``'s settings: its defaults, with ``options`` over them."""
    from ..drawing.planning import plan_drawing

    settings = {
        name: p.default
        for name, p in inspect.signature(plan_drawing).parameters.items()
        if p.default is not inspect.Parameter.empty
    }
    settings.update(options)
    return settings


def lead_in(steps, strokes, **plan_options):
    """The first move a drawing job of ``strokes`` makes from motor registers ``steps``,
    known before the plan: registers, or None if there is none to make first (the hand
    holds the pen otherwise than the plan will, or the way is not clear: the job then
    says why).

    Straight up to the plan's clearance if the pen is lower than half of it (as
    ``DrawingJob`` starts), else to above the first stroke's start at the clearance.

    >>> lead_in([0, 0, 0, 0, 0, 0], [[(5, -1), (5, 1)]])     # from Home: above (5, -1)
    (-222, -626, 1119, 384, 385, 1119)
    >>> from tmlib.drawing import plan_drawing
    >>> plan_drawing([[(5, -1), (5, 1)]]).moves[0].registers   # the plan's first travel
    (-222, -626, 1119, 384, 385, 1119)
    >>> cart_disp(lead_in([0, -522, 1159, 384, 384, 1159], [[(6, 0)]])).round(1)[:3] + 0  # up
    array([5. , 0. , 0.5])
    """
    from ..drawing import nearest_registers, pen_poses
    from ..paths import joint_move_problem

    settings = _plan_settings(plan_options)
    here = np.asarray(steps, dtype=np.int64)
    opening = round(settings["grip"] * _arm.GRIP_STEPS_PER_INCH)
    if here[5] - here[2] != opening:
        return None
    clearance, frame = float(settings["clearance"]), settings["roll_frame"]
    pose = cart_disp(here, frame)
    if pose[2] < clearance / 2:  # the pen on or near the paper: lift it where it is
        pose[2] = clearance
    else:
        x, y = np.asarray(strokes[0], dtype=float)[0][:2]
        pose = pen_poses(np.array([[x, y, clearance]]), settings["roll"], settings["grip"])[0]
    try:
        target = np.asarray(nearest_registers(pose, frame), dtype=np.int64)
    except Exception:  # out of reach: planning will name the point
        return None
    within = settings["tolerance"] + _arm.RESOLUTION
    if np.array_equal(target, here) or joint_move_problem(here, target, within):
        return None
    return tuple(int(v) for v in target)


class JobRunner:
    """Plan ``strokes`` (inches, arm frame) and draw them on ``arm``, in a thread.

    ``viewer``, ``speed`` (one SP), ``controller`` (a speed controller of
    ``tmlib.speed``), ``use_approach`` and ``progress`` (called as
    ``progress(done, total)`` from the job's thread) go to ``DrawingJob``;
    ``plan_options`` to ``plan_drawing``; ``on_done(runner)`` is called from
    the thread at the end. Afterwards ``report`` is the job's ``JobReport``
    (None if it never ran), ``error`` a message if it failed, ``plan`` the plan.

    >>> from tmlib import Teachmover
    >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--") as arm:
    ...     runner = JobRunner(arm, [[(5, -1), (5, 1)]]).start()   # a 2 in line
    ...     runner.wait()
    >>> print(runner.summary())
    done: 7 moves, 4.2 s of arm time; the ink is within 0.0098 in of the picture, 100% of it drawn
    >>> runner = JobRunner(None, [[(5, 0), (14, 0)]])   # off the arm's reach
    >>> runner.start().wait(timeout=30)
    >>> runner.state, runner.error.split(":")[0]
    ('failed', 'Unreachable')
    """

    def __init__(
        self,
        arm,
        strokes,
        *,
        viewer=None,
        speed=None,
        controller=None,
        use_approach=False,
        progress=None,
        on_done=None,
        plan_options=None,
    ):
        self.arm = arm
        self.strokes = strokes
        self._job_options = dict(
            speed=speed,
            controller=controller,
            use_approach=use_approach,
            viewer=viewer,
            progress=progress,
        )
        self._plan_options = dict(plan_options or {})
        self._on_done = on_done
        self.state = "new"
        self.plan = self.report = self.error = None
        self.seconds = 0.0
        self.lead_moves, self.lead_seconds = 0, 0.0  # the lead-in move, made by the runner
        self._lead_target = None  # its registers, shown by start()
        self._job = None
        self._stop_asked = False
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._work, name="tmlib drawing job", daemon=True)

    @property
    def running(self) -> bool:
        """True from ``start()`` until the job has ended (done, stopped or failed)."""
        return self.state in ("planning", "drawing")

    def start(self) -> JobRunner:
        """Start the thread; returns the runner. The lead-in's animation is sent to
        the viewer first, from the caller's thread (see ``_show_lead_in``)."""
        if self.state != "new":
            raise RuntimeError("this job has been started already: make a new JobRunner")
        self.state = "planning"  # running from here on, so a rival's claim sees it
        if self.arm is not None:  # no arm: planning fails before there is a job
            try:
                claim_arm(self.arm, self)
            except Exception:
                self.state = "new"
                raise
            try:
                self._show_lead_in()
            except Exception:  # the view's trouble: the job still runs, and says what fails
                self._lead_target = None
        self._thread.start()
        return self

    def _speed(self):
        """The SP of the job's first move."""
        if self._job_options["controller"] is not None:
            return self._job_options["controller"].initial_speed
        speed = self._job_options["speed"]
        return self.arm.speed if speed is None else speed

    def _show_lead_in(self):
        """Find the lead-in (``lead_in``) and send its animation to the viewer, at once:
        in a thread it would wait for the thread to start and share the interpreter
        with the planner, and on a loaded machine the view would hear of it late."""
        try:
            target = lead_in(self.arm.steps, self.strokes, **self._plan_options)
        except Exception:  # bad strokes or options: planning says what is wrong
            target = None
        self._lead_target = target
        viewer = self._job_options["viewer"]
        if target is None or viewer is None or not hasattr(viewer, "animate_move"):
            return
        from ..protocol import move_time

        seconds = move_time(self._speed(), np.asarray(target) - self.arm.steps)
        seconds *= self.arm.clock.timescale  # wall seconds per arm second
        viewer.animate_move(target, seconds, start=self.arm.steps)

    def stop(self) -> None:
        """Ask the job to stop (thread-safe; it stops after, or in, the move it is on)."""
        with self._lock:
            self._stop_asked = True
            job = self._job
        if job is not None:
            job.stop()

    def wait(self, timeout=None) -> None:
        """Wait for the thread to end (at most ``timeout`` seconds)."""
        if self.state != "new":
            self._thread.join(timeout)

    def resume(self) -> JobRunner:
        """Carry on after a STOP, in a new thread (``DrawingJob.resume``: from wherever
        the arm is to the interrupted move's target, then the rest); returns the runner."""
        if self.state != "stopped" or self._job is None:
            why = "it stopped before its first move" if self.state == "stopped" else self.state
            raise RuntimeError(f"only a job stopped while drawing can resume ({why})")
        with self._lock:
            self._stop_asked = False
            self.state = "drawing"
        try:
            claim_arm(self.arm, self)
        except Exception:
            self.state = "stopped"
            raise
        self._thread = threading.Thread(
            target=self._work, args=(True,), name="tmlib drawing job", daemon=True
        )
        self._thread.start()
        return self

    def _work(self, resume=False):
        t0 = time.monotonic()
        try:
            if resume:
                self.report = self._job.resume()
            else:
                self.report = self._plan_and_run()
            if self.report is not None:
                self.state = "stopped" if self.report.stopped else "done"
        except Exception as e:  # the thread's end: everything is reported, nothing escapes
            self.error = f"{type(e).__name__}: {e}"
            self.state = "failed"
        finally:
            self.seconds += time.monotonic() - t0
            if self.arm is not None:
                release_arm(self.arm, self)
            if self._on_done is not None:
                self._on_done(self)

    def _plan_and_run(self):
        from ..drawing import plan_drawing
        from ..drawing.job import DrawingJob

        planned = {}

        def plan():
            try:
                planned["plan"] = plan_drawing(self.strokes, **self._plan_options)
            except Exception as e:  # raised below, in the job's thread
                planned["error"] = e

        planner = threading.Thread(target=plan, name="tmlib drawing plan", daemon=True)
        try:
            if self.arm is not None:
                self._lead_in(planner)
        finally:
            if planner.ident is None:  # no lead-in (or it failed before the move)
                planner.start()
            planner.join()
        if "error" in planned:
            raise planned["error"]
        self.plan = planned["plan"]
        options = dict(self._job_options)
        progress, lead = options["progress"], self.lead_moves
        if progress is not None and lead:
            options["progress"] = lambda done, total: progress(done + lead, total + lead)
        with self._lock:
            if self._stop_asked:
                self.state = "stopped"
                return None
            self._job = DrawingJob(self.arm, self.plan, **options)
            self.state = "drawing"
        return self._job.run()

    def _lead_in(self, planner):
        """The job's first move (found and shown by ``start()``), made while ``planner``
        computes the plan."""
        from ..client import Stopped

        target, viewer = self._lead_target, self._job_options["viewer"]
        if target is None:
            return
        if not self._stop_asked:
            planner.start()
            clock = self.arm.clock  # the simulator's model time, a real arm's wall clock
            t0 = clock.now()
            try:
                self.arm.pabs(target, speed=self._speed(), fresh=False)  # plans from the registers
                self.lead_moves = 1
            except Stopped:
                self._stop_asked = True
            self.lead_seconds = clock.now() - t0
        if viewer is None:
            return
        if self._stop_asked and hasattr(viewer, "stop_animation"):
            viewer.stop_animation()  # STOP came before the move's end: the view stops too
        viewer.show_steps(self.arm.steps)

    def summary(self) -> str:
        """One line for the student: what the job is doing, or how it ended.

        >>> JobRunner(None, [[(5, 0)]]).summary()
        'not started'
        """
        if self.state in ("new", "planning"):
            return {"new": "not started", "planning": "planning..."}[self.state]
        if self.state == "failed":
            return f"failed: {self.error}"
        r = self.report
        if r is None:
            return "stopped before the first move"
        lead = self.lead_moves  # the lead-in counts as the job's first move
        done, total = r.done + lead, r.total + lead
        if self.state == "drawing":
            return f"drawing: {done} of {total} moves"
        moves = f"{total} move" if total == 1 else f"{total} moves"
        if r.stopped:
            text = f"stopped by STOP after {done} of {moves}"
            if r.moves_sent > r.done:  # the move STOP cut short: resume makes it again
                text += f" (move {done + 1} cut short)"
        else:
            text = f"done: {moves}"
            again = r.moves_sent - r.total
            if again > 0:
                text += f" ({again} sent again after a STOP)"
        text += f", {r.seconds + self.lead_seconds:.1f} s of arm time"
        if r.ink_deviation is not None and r.ink_deviation == r.ink_deviation:  # not NaN
            text += (
                f"; the ink is within {r.ink_deviation:.4f} in of the picture, "
                f"{r.ink_coverage:.0%} of it drawn"
            )
        if r.lost_steps is not None and r.lost_steps.any():
            text += f"; {int(abs(r.lost_steps).sum())} half-steps lost"
        return text
