"""Numerical inverse kinematics: the Jacobian methods of Buss' survey (Appendix A).

The closed form of Chapter 4 exists because the Teachmover is simple. These
methods need nothing but forward kinematics, so they work for any chain; the
price is iteration. Both are vectorised over many targets at once:

* ``jacobian_transpose``: dq = alpha J^T e, with Buss' step alpha = <e, J J^T e>
  / <J J^T e, J J^T e> (Balestrino et al.; Wolovich and Elliot);
* ``damped_least_squares``: dq = J^T (J J^T + lambda^2 I)^-1 e (Levenberg-
  Marquardt, Wampler; Nakamura and Hanafusa), well behaved near singularities.

For the Teachmover the task is the pose ``[x, y, z, P, R]`` (inches, radians)
of ``tmlib.kinematics.forward`` and the unknowns the joint angles
``[theta1, theta2, theta3, P, R]``; the grip is held fixed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import kinematics

__all__ = [
    "Solution",
    "teachmover_task",
    "numerical_jacobian",
    "jacobian_transpose",
    "damped_least_squares",
]


class Solution(NamedTuple):
    """What a numerical solver returns for each of its N targets."""

    q: np.ndarray  #: (N, n) joint angles
    converged: np.ndarray  #: (N,) True where the error fell below the tolerance
    iterations: np.ndarray  #: (N,) iterations each target took
    error: np.ndarray  #: (N,) the final error norm


def teachmover_task(q, grip=0.0, hand_length=None):
    """The Teachmover's task vector [x, y, z, P, R] for joints (..., 5).

    >>> teachmover_task([0, 0, 0, 0, 0]).round(3)   # Home, hand closed
    array([17.928,  0.   ,  7.68 ,  0.   ,  0.   ])
    """
    q = np.asarray(q, dtype=float)
    full = np.concatenate([q, np.broadcast_to(grip, q.shape[:-1] + (1,))], axis=-1)
    return kinematics.forward(full, hand_length=hand_length)[..., :5]


def numerical_jacobian(task, q, step=1e-6):
    """Central-difference Jacobian d task / d q for joints q (N, n): (N, m, n).

    >>> J = numerical_jacobian(teachmover_task, np.zeros((1, 5)))
    >>> J[0, :3].round(3)   # at Home: x, y, z against each joint
    array([[ 0.   ,  0.   ,  0.   ,  0.   ,  0.   ],
           [17.928,  0.   ,  0.   ,  0.   ,  0.   ],
           [ 0.   ,  7.   ,  7.   ,  3.928,  0.   ]])
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = q.shape[-1]
    offsets = np.eye(n) * step  # (n, n): one column per joint
    plus = task(q[:, None, :] + offsets)  # (N, n, m)
    minus = task(q[:, None, :] - offsets)
    return np.swapaxes((plus - minus) / (2 * step), 1, 2) + 0.0


def _iterate(task, target, q0, update, tol, max_iter, jacobian):
    target = np.atleast_2d(np.asarray(target, dtype=float))
    q = np.array(np.broadcast_to(q0, (len(target), np.shape(q0)[-1])), dtype=float)
    iterations = np.zeros(len(target), dtype=int)
    active = np.ones(len(target), dtype=bool)
    error = np.full(len(target), np.inf)
    for _ in range(max_iter):
        e = target[active] - task(q[active])
        norms = np.linalg.norm(e, axis=1)
        error[active] = norms
        done = norms < tol
        idx = np.flatnonzero(active)
        active[idx[done]] = False
        if not active.any():
            break
        keep = ~done
        J = jacobian(task, q[active])
        q[active] += update(J, e[keep])
        iterations[active] += 1
    if active.any():
        error[active] = np.linalg.norm(target[active] - task(q[active]), axis=1)
    return Solution(q, error < tol, iterations, error)


def jacobian_transpose(task, target, q0, tol=1e-6, max_iter=2000, jacobian=numerical_jacobian):
    """Solve task(q) = target by the Jacobian transpose, for N targets at once.

    Slow to converge (it is gradient descent on the squared error), but it never
    inverts anything.

    >>> target = teachmover_task([[0.2, 0.5, -1.4, -1.5, 0.1]])
    >>> s = jacobian_transpose(teachmover_task, target, q0=[0, 0.3, -1.0, -1.0, 0])
    >>> bool(s.converged[0]), bool(s.error[0] < 1e-6)
    (True, True)
    """

    def update(J, e):
        jjte = np.einsum("nij,nkj,nk->ni", J, J, e)  # J J^T e
        alpha = np.einsum("ni,ni->n", e, jjte) / np.maximum(
            np.einsum("ni,ni->n", jjte, jjte), 1e-300
        )
        return alpha[:, None] * np.einsum("nij,ni->nj", J, e)

    return _iterate(task, target, q0, update, tol, max_iter, jacobian)


def damped_least_squares(
    task, target, q0, damping=0.05, tol=1e-9, max_iter=100, jacobian=numerical_jacobian
):
    """Solve task(q) = target by damped least squares, for N targets at once.

    >>> target = teachmover_task([[0.2, 0.5, -1.4, -1.5, 0.1]])
    >>> s = damped_least_squares(teachmover_task, target, q0=[0, 0.3, -1.0, -1.0, 0])
    >>> s.q.round(6) + 0, int(s.iterations[0]) < 20
    (array([[ 0.2,  0.5, -1.4, -1.5,  0.1]]), True)
    """
    if damping < 0:
        raise ValueError(f"damping must be >= 0, got {damping}")

    def update(J, e):
        m = J.shape[1]
        jjt = J @ np.swapaxes(J, 1, 2) + damping**2 * np.eye(m)
        return np.einsum("nij,ni->nj", J, np.linalg.solve(jjt, e[..., None])[..., 0])

    return _iterate(task, target, q0, update, tol, max_iter, jacobian)
