"""Numerical IK (Buss' Jacobian methods) against the closed form of Chapter 4."""

import numpy as np
import pytest

from tmlib import kinematics
from tmlib.numerical_ik import (
    damped_least_squares,
    jacobian_transpose,
    numerical_jacobian,
    teachmover_task,
)


def drawing_targets(n, seed=3):
    rng = np.random.default_rng(seed)
    poses = np.column_stack(
        [
            rng.uniform(5, 11, n),
            rng.uniform(-3, 3, n),
            rng.uniform(0, 2, n),
            np.full(n, -np.pi / 2),
            rng.uniform(-0.5, 0.5, n),
            np.zeros(n),
        ]
    )
    return poses[:, :5], kinematics.inverse(poses)[:, :5]


CAL_PT = kinematics.inverse([5, 0, 0, -np.pi / 2, 0, 0])[:5]


def test_the_numerical_jacobian_matches_the_derivatives_of_eqns_6_to_9():
    q = np.array([[0.3, 0.6, -1.2, -1.4, 0.2]])
    t1, t2, t3, p, _ = q[0]
    ll = kinematics.hand_length(0.0)
    rr = 7 * np.cos(t2) + 7 * np.cos(t3) + ll * np.cos(p)
    dx = [-rr * np.sin(t1), -7 * np.sin(t2) * np.cos(t1), -7 * np.sin(t3) * np.cos(t1)]
    dz = [0, 7 * np.cos(t2), 7 * np.cos(t3), ll * np.cos(p), 0]
    J = numerical_jacobian(teachmover_task, q)[0]
    np.testing.assert_allclose(J[0, :3], dx, atol=1e-7)
    np.testing.assert_allclose(J[2], dz, atol=1e-7)
    np.testing.assert_allclose(J[3:], [[0, 0, 0, 1, 0], [0, 0, 0, 0, 1]], atol=1e-7)


def test_damped_least_squares_finds_the_closed_form_solution():
    targets, closed = drawing_targets(300)
    s = damped_least_squares(teachmover_task, targets, q0=CAL_PT)
    assert s.converged.all()
    assert s.iterations.max() < 30
    np.testing.assert_allclose(s.q, closed, atol=1e-6)  # the elbow-up branch, from Cal Pt


def test_the_transpose_method_converges_too_but_takes_far_more_steps():
    targets, closed = drawing_targets(40)
    jt = jacobian_transpose(teachmover_task, targets, q0=CAL_PT, tol=1e-6)
    dls = damped_least_squares(teachmover_task, targets, q0=CAL_PT, tol=1e-6)
    assert jt.converged.mean() > 0.9
    ok = jt.converged
    np.testing.assert_allclose(teachmover_task(jt.q[ok]), targets[ok], atol=1e-5)
    assert np.median(jt.iterations) > 5 * np.median(dls.iterations)


def test_an_unreachable_target_does_not_converge_and_says_so():
    far = np.array([[25.0, 0, 0, 0, 0]])
    s = damped_least_squares(teachmover_task, far, q0=CAL_PT, max_iter=50)
    assert not s.converged[0] and s.error[0] > 1
    assert s.iterations[0] == 50


def test_negative_damping_is_refused():
    with pytest.raises(ValueError, match="damping"):
        damped_least_squares(teachmover_task, [[10, 0, 1, 0, 0]], q0=CAL_PT, damping=-1)
