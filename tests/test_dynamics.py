"""tmlib.dynamics against roboticstoolbox (rne, inertia, gravload), energy, and its two forms."""

import subprocess
import sys

import numpy as np
import pytest

from tmlib import arm_data, dynamics

RNG = np.random.default_rng(15)
Q = RNG.uniform(-1.5, 1.5, (40, 5))
QD = RNG.uniform(-2.0, 2.0, (40, 5))
QDD = RNG.uniform(-5.0, 5.0, (40, 5))
LOADED = arm_data.DEFAULT.replace(payload=arm_data.RATED_PAYLOAD)


@pytest.fixture(scope="module", params=[arm_data.DEFAULT, LOADED], ids=["empty", "1 lb"])
def params(request):
    return request.param


@pytest.fixture(scope="module")
def robot(params):
    return dynamics.to_roboticstoolbox(params)


def test_inverse_dynamics_matches_rne(params, robot):
    ours = dynamics.inverse_dynamics(Q, QD, QDD, params)
    peer = robot.rne(Q, QD, QDD)
    np.testing.assert_allclose(ours, peer, rtol=0, atol=1e-9)


def test_mass_matrix_matches_inertia(params, robot):
    ours = dynamics.mass_matrix(Q[:10], params)
    peer = np.array([robot.inertia(q) for q in Q[:10]])
    np.testing.assert_allclose(ours, peer, rtol=0, atol=1e-9)


def test_gravity_matches_gravload(params, robot):
    ours = dynamics.gravity(Q, params)
    peer = np.array([robot.gravload(q) for q in Q])
    np.testing.assert_allclose(ours, peer, rtol=0, atol=1e-9)


def test_shapes_broadcast():
    tau = dynamics.inverse_dynamics(Q.reshape(4, 10, 5), QD[0], 0.0)
    assert tau.shape == (4, 10, 5)
    np.testing.assert_allclose(tau[1, 2], dynamics.inverse_dynamics(Q[12], QD[0], np.zeros(5)))


def test_bad_input_names_argument_and_range():
    with pytest.raises(ValueError, match="qdd must have 5 entries"):
        dynamics.inverse_dynamics(Q[0], QD[0], [1, 2])
    with pytest.raises(TypeError, match="params must be a tmlib.arm_data.ArmParams"):
        dynamics.gravity(Q[0], params={"payload": 1})
    with pytest.raises(ValueError, match="sp must be a whole number 0-245, got 300"):
        dynamics.step_move([0] * 6, [10] * 6, 300)
    with pytest.raises(ValueError, match="payload must be >= 0.0"):
        arm_data.ArmParams(payload=-0.1)


def test_energy_is_conserved_without_torque_or_damping():
    q0, qd0 = np.array([0.3, 0.8, -0.9, 0.4, 0.5]), np.array([1.0, -0.5, 0.7, 1.5, -2.0])
    sol = dynamics.simulate(q0, qd0, 0.5, rtol=1e-11, atol=1e-11, dense_output=False)
    assert sol.success
    e = dynamics.energy(sol.y[:5].T, sol.y[5:].T)
    assert np.ptp(e) < 1e-7 * max(1.0, abs(e[0]))
    assert np.ptp(sol.y[1]) > 0.1  # it did move


def test_forward_inverts_inverse():
    tau = dynamics.inverse_dynamics(Q[:5], QD[:5], QDD[:5])
    qdd = dynamics.forward_dynamics(Q[:5], QD[:5], tau)
    np.testing.assert_allclose(qdd, QDD[:5], atol=1e-9)


def test_absolute_and_dh_forms_agree_through_the_coupling():
    """Derived apart: the planar chain in absolute angles and in D-H angles, M_dh = A^T M_abs A."""
    import sympy

    absolute, dh = dynamics.planar_equations("absolute"), dynamics.planar_equations("dh")
    t2, t3, t44 = dh.q
    to_abs = dict(zip(absolute.q, (t2, t2 + t3, t2 + t3 + t44), strict=True))
    a = sympy.Matrix([[1, 0, 0], [1, 1, 0], [1, 1, 1]])
    diff = (a.T * absolute.M.subs(to_abs) * a - dh.M).applyfunc(
        lambda e: sympy.simplify(sympy.expand_trig(e))
    )
    assert diff == sympy.zeros(3, 3)
    assert sympy.simplify(sympy.expand_trig(absolute.V.subs(to_abs) - dh.V)) == 0
    # the cables' gift: in absolute angles gravity on phi_i depends on phi_i alone
    for i, qi in enumerate(absolute.q):
        g_i = absolute.V.diff(qi)
        assert g_i.free_symbols & set(absolute.q) == {qi}, i


def test_full_absolute_torques_transform_to_dh():
    """tau_dh = A^T tau_abs(A q, A qd, A qdd), numerically from the symbolic five-joint form."""
    import sympy

    eom = dynamics.equations_of_motion()
    values = dict(zip(eom.params, dynamics._param_values(arm_data.DEFAULT), strict=True))
    f = sympy.lambdify([*eom.q, *eom.qd, *eom.qdd], list(eom.tau.subs(values)), "numpy")
    a = dynamics.coupling_matrix()
    for q, qd, qdd in zip(Q[:5], QD[:5], QDD[:5], strict=True):
        tau_abs = np.array(f(*(a @ q), *(a @ qd), *(a @ qdd)))
        np.testing.assert_allclose(a.T @ tau_abs, dynamics.inverse_dynamics(q, qd, qdd), atol=1e-9)


def test_motor_torques_hold_the_same_power():
    ba = dynamics.motor_matrix() @ dynamics.coupling_matrix()
    tau_m = dynamics.motor_torques(Q[:5], QD[:5], QDD[:5], rotors=False)
    tau = dynamics.inverse_dynamics(Q[:5], QD[:5], QDD[:5])
    np.testing.assert_allclose(
        np.einsum("ni,ni->n", tau_m, QD[:5] @ ba.T), np.einsum("ni,ni->n", tau, QD[:5]), atol=1e-12
    )


def test_the_pullout_fit_reproduces_the_published_speeds():
    """Full-load and no-load shoulder and elbow speeds: the motor gives just the holding torque."""
    from tmlib import arm

    p = arm_data.DEFAULT
    home = np.zeros(5)
    for motor, k, full, free in ((1, "shoulder", 0.15, 0.36), (2, "elbow", 0.23, 0.82)):
        rate = arm.STEPS_PER_RAD[k]
        empty = abs(dynamics.motor_torques(home, home, home, p)[motor])
        loaded = abs(dynamics.motor_torques(home, home, home, LOADED)[motor])
        assert p.motor_torque_limit(free * rate) == pytest.approx(empty, rel=0.15)
        assert p.motor_torque_limit(full * rate) == pytest.approx(loaded, rel=0.15)


def test_no_ramp_loses_steps_at_the_start_not_on_the_way():
    calpt, up = [0, -522, 1159, 384, 384, 1159], [0, -300, 0, 0, 0, 0]
    fast = dynamics.step_move(calpt, up, 245)
    assert fast.margin.min() > 0 > fast.start_margin.min()
    assert not dynamics.step_move(calpt, up, 200).loses_steps
    # a ramped move of the same length under the torque limits beats the slow SP
    t = dynamics.shortest_time(calpt, up)
    assert t < dynamics.protocol.move_time(200, up)
    assert dynamics.shortest_time(calpt, up, profile="scurve") > t * 0.9


def test_a_trapezoids_worst_instant_is_not_missed_by_the_grid():
    # the end of a ramp (full rate, full acceleration) falls between grid points for most n:
    # the shortest time must not depend on how coarse the grid is, nor land on it (n = 201)
    calpt, up = [0, -522, 1159, 384, 384, 1159], [0, -300, 0, 0, 0, 0]
    fine = dynamics.shortest_time(calpt, up, n=20_001)
    for n in (50, 200, 201):
        assert dynamics.shortest_time(calpt, up, n=n) == pytest.approx(fine, rel=1e-6), n


def test_profiles_reach_the_end():
    for profile in (dynamics.trapezoid, dynamics.scurve):
        t = np.linspace(0, 2.0, 2001)
        s, sd, sdd = profile(t, 2.0)
        assert s[0] == 0 and s[-1] == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(np.trapezoid(sd, t), 1.0, atol=1e-6)
        assert sd.min() >= -1e-12


def test_import_dynamics_stays_light():
    code = "import sys, tmlib.dynamics; print('sympy' in sys.modules, 'scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_plan_margins_are_step_move_move_by_move():
    """The batch over a plan equals step_move from each move's own start; its SP scan agrees."""
    calpt = np.array([0, -522, 1159, 384, 384, 1159])
    deltas = np.array(
        [
            [0, -300, 0, 0, 0, 0],
            [120, 40, -200, 30, -30, -200],
            [0, 0, 0, 0, 0, 50],  # the hand alone: no arm motor moves
            [0, 0, 0, 0, 0, 0],  # no move at all
            [-120, 260, 200, -30, 30, 150],
        ]
    )
    for sp in (200, 240, 245):
        pm = dynamics.plan_margins(calpt, deltas, sp)
        here = calpt.astype(float)
        for k, d in enumerate(deltas):
            if np.any(d):
                m = dynamics.step_move(here, d, sp)
                np.testing.assert_allclose(pm.margin[k], m.margin.min(axis=0), rtol=0, atol=1e-12)
                np.testing.assert_allclose(pm.start_margin[k], m.start_margin, rtol=0, atol=1e-12)
                np.testing.assert_allclose(pm.rates[k], m.rates, rtol=0, atol=1e-9)
                assert pm.loses[k] == m.loses_steps
            else:
                assert np.isinf(pm.margin[k]).all() and np.isinf(pm.start_margin[k]).all()
            here = here + d
    best = dynamics.fastest_safe_speed(calpt, deltas)
    assert not dynamics.plan_margins(calpt, deltas, best).loses_steps
    assert dynamics.plan_margins(calpt, deltas, best + 1).loses_steps
    assert dynamics.plan_margins(calpt, np.zeros((0, 6)), 245).loses_steps is False
    with pytest.raises(ValueError, match="an \\(m, 6\\) array"):
        dynamics.plan_margins(calpt, [1, 2, 3, 4, 5, 6], 240)


# --- the fast path against the SymPy equations and roboticstoolbox --------------------------

BIG = np.random.default_rng(150)
QB = BIG.uniform(-4.0, 4.0, (3000, 5))
QDB = BIG.uniform(-3.0, 3.0, (3000, 5))
QDDB = BIG.uniform(-8.0, 8.0, (3000, 5))


def test_fast_path_equals_the_sympy_equations(params):
    fast = dynamics.inverse_dynamics(QB, QDB, QDDB, params)
    slow = dynamics._sympy_inverse_dynamics(QB, QDB, QDDB, params)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-9)


def test_fast_path_equals_rne_inertia_and_gravload(params, robot):
    q, qd, qdd = QB[:400], QDB[:400], QDDB[:400]
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(q, qd, qdd, params), robot.rne(q, qd, qdd), rtol=0, atol=1e-9
    )
    zero = np.zeros(5)
    for x in q[:20]:  # column j of M is tau(q, 0, e_j) - g(q); g is tau(q, 0, 0)
        g = dynamics.inverse_dynamics(x, zero, zero, params)
        np.testing.assert_allclose(g, robot.gravload(x), rtol=0, atol=1e-9)
        cols = dynamics.inverse_dynamics(np.broadcast_to(x, (5, 5)), zero, np.eye(5), params) - g
        np.testing.assert_allclose(cols.T, robot.inertia(x), rtol=0, atol=1e-9)


def test_fast_path_across_block_edges_and_odd_arms():
    """Batches that end inside a block, one configuration, none; an arm with every offset."""
    odd = arm_data.DEFAULT.replace(
        payload=0.2,
        upper_arm=arm_data.Body(0.4, (-0.08, 0.01, 0.02), (1e-4, 3e-4, 2e-4)),
        wrist=arm_data.Body(0.05, (0.003, -0.002, 0.01), (1.5e-5, 2e-5, 1e-5)),
        hand=arm_data.Body(0.15, (0.004, 0.006, -0.05), (3e-5, 4e-5, 5e-5)),
    )
    robot = dynamics.to_roboticstoolbox(odd)
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(QB[:50], QDB[:50], QDDB[:50], odd),
        robot.rne(QB[:50], QDB[:50], QDDB[:50]),
        rtol=0,
        atol=1e-9,
    )
    for n in (0, 1, dynamics._FAST_BLOCK + 3):
        q = np.resize(QB, (n, 5))
        fast = dynamics.inverse_dynamics(q, np.resize(QDB, (n, 5)), 0.5)
        assert fast.shape == (n, 5)
        slow = dynamics._sympy_inverse_dynamics(q, np.resize(QDB, (n, 5)), 0.5)
        np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "args, error, match",
    [
        ((Q[0], QD[0], [1, 2]), ValueError, "qdd must have 5 entries"),
        ((Q[0, :3], QD[0], QDD[0]), ValueError, "q must have 5 entries"),
        ((Q[0], [0, 0, 0, 0, np.nan], QDD[0]), ValueError, "qd must be finite"),
        ((Q[0], QD[0], QDD[0], {"payload": 1}), TypeError, "params must be a tmlib.arm_data"),
    ],
)
def test_fast_path_refuses_what_the_sympy_path_refuses(args, error, match):
    for fn in (dynamics.inverse_dynamics, dynamics._sympy_inverse_dynamics):
        with pytest.raises(error, match=match):
            fn(*args)


# --- the pen's force on the paper -------------------------------------------------------------

LBF = 4.4482216152605  # N per pound-force
CAL_PT = np.array([0, -522, 1159, 384, 384, 1159])
DRAW = np.array([0, 40, -60, 0, 0, -60])  # from Cal Pt along the sheet, the pen down
FORCES = [np.array([0.0, 0.0, -arm_data.DEFAULT.pen_force]), np.array([0.4, -0.3, -1.5])]


def rne_with_the_pen(robot, q, qd, qdd, force):
    """rne with the force the pen exerts as the end-effector wrench (rne takes it in the
    end-effector frame, frame 5 at the finger centre)."""
    wrench = np.r_[robot.fkine(q).R.T @ force, 0.0, 0.0, 0.0]
    return robot.rne(q, qd, qdd, fext=wrench)


def test_pen_torques_are_rne_with_the_pen_wrench(params, robot):
    for force in FORCES:
        for q, qd, qdd in zip(Q[:12], QD[:12], QDD[:12], strict=True):
            ours = dynamics.inverse_dynamics(q, qd, qdd, params) + dynamics.pen_torques(
                q, force, params
            )
            np.testing.assert_allclose(
                ours, rne_with_the_pen(robot, q, qd, qdd, force), rtol=0, atol=1e-9
            )
    default = dynamics.pen_torques(Q[:12], params=params)
    np.testing.assert_allclose(default, dynamics.pen_torques(Q[:12], FORCES[0], params), atol=0)


def test_pen_torques_are_the_virtual_work_of_the_force(robot):
    """tau_i = d(F . p(q))/dq_i, p the finger centre of roboticstoolbox's fkine, by central
    differences; and tau = J^T F of tmlib.velocity's own (inch, lbf) Jacobian."""
    from tmlib import velocity

    step = 1e-6
    for force in FORCES:
        for q in Q[:8]:
            work = [
                (force @ robot.fkine(q + step * e).t - force @ robot.fkine(q - step * e).t)
                / (2 * step)
                for e in np.eye(5)
            ]
            np.testing.assert_allclose(dynamics.pen_torques(q, force), work, rtol=0, atol=1e-8)
        inch_lbf = velocity.joint_torques(Q[:8], force / LBF, "dh")
        np.testing.assert_allclose(
            dynamics.pen_torques(Q[:8], force), inch_lbf * arm_data.INCH * LBF, atol=1e-12
        )


def test_the_pen_pushes_the_arm_up():
    """Pressing down, the paper pushes back: the D-H shoulder holds gravity minus the push."""
    q = dynamics.steps_to_dh(CAL_PT)
    push = dynamics.pen_torques(q)
    assert push[1] < 0 < dynamics.gravity(q)[1]
    none = dynamics.pen_torques(q, params=arm_data.DEFAULT.replace(pen_force=0.0))
    assert not none.any()
    np.testing.assert_allclose(
        dynamics.pen_torques(q, params=arm_data.DEFAULT.replace(pen_force=2.0)), 2 * push
    )


def test_step_move_carries_the_pen_force_where_the_tip_touches():
    """The torque along a drawing move is rne with the pen's wrench, through the cables and
    gears; dropping the force or turning its sign fails this."""
    robot = dynamics.to_roboticstoolbox()
    m = dynamics.step_move(CAL_PT, DRAW, 200)
    assert m.pen_down.all()
    q = dynamics.steps_to_dh(m.steps)
    qd = (dynamics.steps_to_dh(CAL_PT + DRAW) - dynamics.steps_to_dh(CAL_PT)) / (
        dynamics.protocol.move_time(200, DRAW)
    )
    tau = np.array([rne_with_the_pen(robot, x, qd, np.zeros(5), FORCES[0]) for x in q])
    ba = dynamics.motor_matrix() @ dynamics.coupling_matrix()
    expected = np.linalg.solve(ba.T, tau.T).T
    np.testing.assert_allclose(m.torque, expected, rtol=0, atol=1e-9)
    moving = np.isfinite(m.margin[0])
    np.testing.assert_allclose(
        m.margin[:, moving], (m.available - np.abs(expected))[:, moving], rtol=0, atol=1e-9
    )
    off = dynamics.step_move(CAL_PT, DRAW, 200, pen=False)
    assert not off.pen_down.any() and not off.pen_torque.any()
    np.testing.assert_allclose(m.torque - off.torque, m.pen_torque, atol=1e-15)
    assert (m.margin[:, 1] > off.margin[:, 1]).all()  # the push helps the shoulder hold the arm
    # the start: holding (gravity and the pen) plus the acceleration's share
    np.testing.assert_allclose(m.start_hold - off.start_hold, m.pen_torque[0], atol=1e-15)
    np.testing.assert_allclose(m.start_torque - off.start_torque, m.pen_torque[0], atol=1e-15)
    # in the air, nothing presses
    air = dynamics.step_move([0] * 6, [0, 100, -100, 0, 0, -100], 200)
    assert not air.pen_down.any() and not air.pen_torque.any()


def test_plan_margins_press_the_pen_on_the_drawing_moves():
    from tmlib.drawing import SHAPES, place, plan_drawing

    plan = plan_drawing(place(SHAPES["house"], center=(7.5, 0), size=4))
    deltas = plan.relative_steps()
    pm = dynamics.plan_margins(plan.start, deltas, 220)
    kinds = np.array([mv.kind for mv in plan.moves])
    assert pm.pen_down[plan.pen_down].all()  # every drawing move presses the pen
    assert not pm.pen_down[kinds == "travel"].any()  # a travel is in the air
    told = dynamics.plan_margins(plan.start, deltas, 220, pen=plan.pen_down)
    off = dynamics.plan_margins(plan.start, deltas, 220, pen=False)
    draw = plan.pen_down
    np.testing.assert_allclose(told.margin[~draw], off.margin[~draw], atol=0)
    shoulder = told.margin[draw][:, 1], off.margin[draw][:, 1]
    moved = np.isfinite(shoulder[1])
    assert moved.sum() > 10 and (shoulder[0][moved] > shoulder[1][moved]).all()  # helped
    starts = plan.start + np.vstack([np.zeros((1, 6)), np.cumsum(deltas, axis=0)[:-1]])
    for k in np.flatnonzero(draw)[:4]:  # the batch's pen is step_move's
        m = dynamics.step_move(starts[k], deltas[k], 220)
        np.testing.assert_allclose(pm.margin[k], m.margin.min(axis=0), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="pen must be None, True, False or 2 bools"):
        dynamics.plan_margins(CAL_PT, [DRAW, -DRAW], 200, pen=[True])
    with pytest.raises(TypeError, match="pen must be None"):
        dynamics.step_move(CAL_PT, DRAW, 200, pen="down")
    with pytest.raises(ValueError, match="force must be finite"):
        dynamics.pen_torques(np.zeros(5), [0, 0])


def test_sincos_equals_numpy_to_1e15():
    """The fast path's sines and cosines, at multiples of pi/4, near them, and up to 10^5 rad."""
    x = np.concatenate(
        [
            np.arange(-400, 401) * np.pi / 4,
            np.arange(-400, 401) * np.pi / 4 + 1e-9,
            np.linspace(-dynamics._SINCOS_LIMIT, dynamics._SINCOS_LIMIT, 100_001),
            RNG.uniform(-12, 12, 100_000),
            [0.0, -0.0, 1e-300, -1e-300],
        ]
    )
    s, c, *work = (np.empty_like(x) for _ in range(5))
    dynamics._sincos(x, s, c, *work)
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=1e-15)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=1e-15)


def test_fast_path_with_angles_beyond_the_sincos_range():
    """Angles past _sincos's reduction go through numpy's sin and cos: still rne's torques."""
    robot = dynamics.to_roboticstoolbox()
    far = QB[:20] + 4e5 * np.pi  # whole turns away
    np.testing.assert_allclose(
        dynamics.inverse_dynamics(far, QDB[:20], QDDB[:20]),
        robot.rne(far, QDB[:20], QDDB[:20]),
        rtol=0,
        atol=1e-8,
    )


# --- the simulated arm's physics slip model and the pen ---------------------------------------


def test_physics_slip_counts_the_pen_only_when_fitted_and_touching():
    """A World with pen=False slips as an arm with no pen (no mass, no push); with the pen, its
    push counts where the tip touches (Cal Pt) and not off the paper (Home), its mass always."""
    from tmlib.sim import world

    no_pen = arm_data.DEFAULT.replace(pen=0.0, pen_force=0.0)
    no_push = arm_data.DEFAULT.replace(pen_force=0.0)
    lift, drop = [0, -300, 0, 0, 0, 0], [0, -100, 0, 0, 0, 0]
    cases = [("Cal Pt", CAL_PT, lift), ("Home", np.zeros(6), drop)]
    for start, motors, move in cases:
        fitted = world.World(start=start, pen=True, slip_model="physics")
        bare = world.World(start=start, pen=False, slip_model="physics")
        np.testing.assert_array_equal(fitted.motors, motors)
        with_pen = fitted.lost_steps(move, 240)
        without = bare.lost_steps(move, 240)
        np.testing.assert_array_equal(without, world.physics_lost_steps(motors, move, 240, no_pen))
        assert without[1] != with_pen[1], (start, with_pen, without)  # the pen matters here
        push_ignored = world.physics_lost_steps(motors, move, 240, no_push)
        if start == "Cal Pt":  # the tip on the paper: the spring's push is in the sum
            assert with_pen[1] != push_ignored[1], (with_pen, push_ignored)
        else:  # in the air: only the pen's mass
            np.testing.assert_array_equal(with_pen, push_ignored)
