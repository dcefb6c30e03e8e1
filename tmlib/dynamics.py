"""The Teachmover's dynamics: equations of motion, motor torque along a move, time scaling.

Everything here is SI (metres, kilograms, seconds, N m); the edges convert from
the library's half-steps and the simulator's SP. The inertial and motor data
are ``tmlib.arm_data.ArmParams`` (pass ``params=`` to use your own).

**Two sets of coordinates.** The D-H joint vector of Table A-1 is
``q = [theta1, theta2, theta3, theta44, theta5]`` (``tmlib.dh``): relative
angles. The cables make the motors set *absolute* angles,
``phi = [theta1, theta2, theta2 + theta3, theta2 + theta3 + theta44, theta5]``:
the upper arm's, the forearm's and the hand's angles above the horizontal
(Eqns 1-5). The map is linear, ``phi = A q`` (``coupling_matrix``), so the two
forms of the equations of motion are related by ``M_dh = A^T M_abs A`` and
``tau_dh = A^T tau_abs``: the same power, tau . qdot, either way.

**The derivation** (``equations_of_motion``) uses ``sympy.physics.mechanics``:
each link's frame is oriented from the turntable's by its absolute angle, the
kinetic energy is assembled from the partial velocities of the links' centres
and frames, and Lagrange's equations (``LagrangesMethod``) give
``M(phi) phi'' + C(phi, phi') phi' + g(phi) = tau``. In absolute angles
gravity decouples (each g_i depends on phi_i alone) and the shoulder-elbow
entry of M is ``k cos(phi2 - phi3)``. SymPy is imported only when a function
needs it; the numeric functions are compiled once per ``ArmParams`` and cached.

>>> q = np.zeros(5)                                  # Home: the arm stretched out
>>> gravity(q).round(3)                              # N m at each D-H joint
array([0.   , 2.07 , 0.815, 0.083, 0.   ])
>>> inverse_dynamics(q, q, q).round(3)               # standing still: the same
array([0.   , 2.07 , 0.815, 0.083, 0.   ])
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from . import arm, arm_data, joints, kinematics, protocol
from .errors import BadType, BadValue

__all__ = [
    "EquationsOfMotion",
    "equations_of_motion",
    "planar_equations",
    "coupling_matrix",
    "motor_matrix",
    "mass_matrix",
    "gravity",
    "coriolis",
    "inverse_dynamics",
    "forward_dynamics",
    "simulate",
    "energy",
    "motor_torques",
    "PEN_CONTACT",
    "pen_touches",
    "pen_torques",
    "steps_to_dh",
    "StepMove",
    "step_move",
    "PlanMargins",
    "plan_margins",
    "fastest_safe_speed",
    "trapezoid",
    "scurve",
    "shortest_time",
    "to_roboticstoolbox",
]

# --- coordinates ----------------------------------------------------------------------------


def coupling_matrix() -> np.ndarray:
    """A with phi = A q: D-H relative angles -> the cables' absolute angles.

    >>> coupling_matrix() @ [0.1, 0.5, -1.5, -0.5, 0.2]
    array([ 0.1,  0.5, -1. , -1.5,  0.2])
    """
    a = np.eye(5)
    a[2, 1] = a[3, 1] = a[3, 2] = 1.0
    return a


def motor_matrix(params=None) -> np.ndarray:
    """B with beta = B phi: absolute angles -> motor shaft angles (rad), motors 1-5.

    Eqns 1-5 in each motor's half-steps (Table 4-1), over the motor's own
    half-steps per radian: J1 = K theta1, J2 = -K phi2, J3 = -K phi3, and the
    differential wrist J4 = -Kw (P + R), J5 = Kw (R - P) with P = phi4 and
    R = -theta5 (``tmlib.dh``'s roll sign).

    >>> motor_matrix().round(2)
    array([[ 17.68,   0.  ,   0.  ,   0.  ,   0.  ],
           [  0.  , -17.68,   0.  ,   0.  ,   0.  ],
           [  0.  ,   0.  , -10.4 ,   0.  ,   0.  ],
           [  0.  ,   0.  ,   0.  ,  -3.84,   3.84],
           [  0.  ,   0.  ,   0.  ,  -3.84,  -3.84]])
    """
    n1, n2, n3, n4, n5 = _params(params).gear_ratios()
    b = np.zeros((5, 5))
    b[0, 0], b[1, 1], b[2, 2] = n1, -n2, -n3
    b[3, 3], b[3, 4] = -n4, n4
    b[4, 3], b[4, 4] = -n5, -n5
    return b


def steps_to_dh(steps) -> np.ndarray:
    """Motor half-steps from Home (..., 6) -> D-H joint angles (..., 5), radians.

    >>> steps_to_dh([0, -522, 1159, 384, 384, 1159]).round(3) + 0     # Cal Pt
    array([ 0.   ,  0.464, -2.215,  0.181,  0.   ])
    """
    g = joints.steps_to_angles(steps)
    t1, t2, t3, p, r = np.moveaxis(g[..., :5], -1, 0)
    return np.stack([t1, t2, t3 - t2, p - t3, -r], axis=-1)


# --- checks -----------------------------------------------------------------------------------


def _params(params):
    if params is None:
        return arm_data.DEFAULT
    if not isinstance(params, arm_data.ArmParams):
        raise BadType(f"params must be a tmlib.arm_data.ArmParams or None, got {params!r}")
    return params


def _joint_array(value, name):
    a = np.asarray(value, dtype=float)
    if a.shape[-1:] != (5,):
        raise BadValue(
            f"{name} must have 5 entries (the D-H joints of Table A-1) in its last axis, "
            f"got shape {a.shape}"
        )
    # a finite sum means every entry is finite (one pass, no temporary); an infinite one
    # may be an overflow of finite entries, so look
    if not (np.isfinite(a.sum()) or np.isfinite(a).all()):
        raise BadValue(f"{name} must be finite, got {value!r}")
    return a


# --- the derivation (SymPy, lazily) ---------------------------------------------------------


class EquationsOfMotion(NamedTuple):
    """A derivation's result: M q'' + forcing-side terms = tau.

    ``q``, ``qd``, ``qdd`` are plain SymPy symbols (coordinates, rates and
    accelerations), ``M`` the mass matrix, ``V`` the potential energy, ``T``
    the kinetic energy, ``tau`` the generalised forces M qdd + C qd + g, and
    ``params`` the parameter symbols in a fixed order (``_SYMBOL_ORDER``).
    """

    q: tuple
    qd: tuple
    qdd: tuple
    M: object
    V: object
    T: object
    tau: object
    params: tuple


def _symbols():
    import sympy

    names = ["h", "L", "LL", "g"]
    for i in range(1, 6):
        names += [f"m{i}", f"c{i}x", f"c{i}y", f"c{i}z", f"I{i}xx", f"I{i}yy", f"I{i}zz"]
    return sympy.symbols(names)


def _param_values(p: arm_data.ArmParams) -> list[float]:
    values = [p.h, p.L, p.LL, p.gravity]
    for b in p.links():
        values += [b.mass, *b.com, *b.inertia]
    return values


def _tidy(expr):
    import sympy
    from sympy.simplify.fu import TR10i

    return TR10i(sympy.expand(expr))


def _kinematics(coordinates, q, s, n_links=5):
    """Frames, link centres and their partial velocities for the chain (mechanics)."""
    import sympy
    from sympy.physics import mechanics as me

    h, L, LL = s[0], s[1], s[2]
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    F0 = N.orientnew("F0", "Axis", [q[0], N.z])  # the base turns about the vertical
    F1 = F0.orientnew("F1", "Axis", [sympy.pi / 2, F0.x])  # Table A-1 row 1: alpha = pi/2
    if coordinates == "absolute":  # each link oriented from the turntable by its own angle
        F2 = F1.orientnew("F2", "Axis", [q[1], F1.z])
        F3 = F1.orientnew("F3", "Axis", [q[2], F1.z])
        F4a = F1.orientnew("F4a", "Axis", [sympy.pi / 2 + q[3], F1.z])
    else:  # D-H: each link oriented from the one before by its relative angle
        F2 = F1.orientnew("F2", "Axis", [q[1], F1.z])
        F3 = F2.orientnew("F3", "Axis", [q[2], F2.z])
        F4a = F3.orientnew("F4a", "Axis", [sympy.pi / 2 + q[3], F3.z])
    F4 = F4a.orientnew("F4", "Axis", [sympy.pi / 2, F4a.x])
    F5 = F4.orientnew("F5", "Axis", [q[4], F4.z])
    P1 = O.locatenew("P1", h * N.z)
    P2 = P1.locatenew("P2", L * F2.x)
    P3 = P2.locatenew("P3", L * F3.x)
    P5 = P3.locatenew("P5", LL * F4.z)
    P1.set_vel(N, 0)
    P2.v2pt_theory(P1, N, F2)
    P3.v2pt_theory(P2, N, F3)
    P5.v2pt_theory(P3, N, F4)
    return N, O, [F1, F2, F3, F4, F5][:n_links], [P1, P2, P3, P3, P5][:n_links]


@lru_cache(maxsize=4)
def _derive(coordinates, links, n):
    """M, V and T of the chain's first ``links`` bodies in ``n`` coordinates, plus symbols."""
    import sympy
    from sympy.physics import mechanics as me

    s = _symbols()
    t = me.dynamicsymbols._t
    q = me.dynamicsymbols(" ".join(f"q{i}" for i in range(1, 6)))
    qd = [qi.diff(t) for qi in q]
    N, O, frames, points = _kinematics(coordinates, q, s)
    g = s[3]
    M = sympy.zeros(5, 5)
    V = sympy.Integer(0)
    for i in links:
        m, cx, cy, cz, ixx, iyy, izz = s[4 + 7 * i : 11 + 7 * i]
        F, P = frames[i], points[i]
        G = P.locatenew(f"G{i + 1}", cx * F.x + cy * F.y + cz * F.z)
        v = G.v2pt_theory(P, N, F)
        w = F.ang_vel_in(N)
        pv, pw = me.partial_velocity([v, w], qd, N)
        inertia = me.inertia(F, ixx, iyy, izz)
        for j in range(5):
            for k in range(j, 5):
                M[j, k] += m * pv[j].dot(pv[k]) + pw[j].dot(inertia.dot(pw[k]))
        V += m * g * G.pos_from(O).dot(N.z)
    keep = list(range(5)) if n == 5 else [1, 2, 3]
    M = M.extract(keep, keep)
    for j in range(len(keep)):
        for k in range(j, len(keep)):
            M[j, k] = _tidy(M[j, k])
            M[k, j] = M[j, k]
    qs = [q[i] for i in keep]
    sub = {qd[i]: 0 for i in range(5) if i not in keep}
    sub.update({q[i]: 0 for i in range(5) if i not in keep})
    M = M.subs(sub)
    V = _tidy(V.subs(sub))
    return M, V, qs, s


def _lagrange(M, V, qs, s, plain_names):
    """Lagrange's equations of L = 1/2 qd^T M qd - V (``LagrangesMethod``), on plain symbols."""
    import sympy
    from sympy.physics import mechanics as me

    t = me.dynamicsymbols._t
    qd = [qi.diff(t) for qi in qs]
    qdd = [qi.diff(t, 2) for qi in qs]
    vel = sympy.Matrix(qd)
    T = (vel.T * M * vel)[0] / 2
    lm = me.LagrangesMethod(T - V, qs)
    eqs = lm.form_lagranges_equations()
    Q = sympy.symbols(" ".join(f"{n}" for n in plain_names))
    QD = sympy.symbols(" ".join(f"{n}d" for n in plain_names))
    QDD = sympy.symbols(" ".join(f"{n}dd" for n in plain_names))
    sub = {**dict(zip(qdd, QDD, strict=True)), **dict(zip(qd, QD, strict=True))}
    sub.update(dict(zip(qs, Q, strict=True)))
    tau = sympy.Matrix(eqs).subs(sub)
    return EquationsOfMotion(
        tuple(Q), tuple(QD), tuple(QDD), M.subs(sub), V.subs(sub), T.subs(sub), tau, tuple(s)
    )


@lru_cache(maxsize=4)
def equations_of_motion(coordinates="absolute") -> EquationsOfMotion:
    """The five-joint equations of motion, symbolic in the arm's parameters (cached).

    Lagrange's equations of the kinetic energy assembled with
    ``sympy.physics.mechanics``, in closed form through M's Christoffel
    symbols (``LagrangesMethod`` forms the same equations; ``planar_equations``
    uses it, the tests compare). ``coordinates="absolute"``: phi1..phi5 =
    theta1, the upper arm's, the
    forearm's and the hand's angles above the horizontal, and the roll. The
    parameters are symbols: h, L, LL, g, then per link m, c (x, y, z), I (xx, yy, zz).

    >>> eom = equations_of_motion()
    >>> eom.q
    (phi1, phi2, phi3, phi4, phi5)
    >>> import sympy
    >>> sorted(map(str, eom.M[1, 2].atoms(sympy.cos, sympy.sin)))  # shoulder-elbow coupling
    ['cos(phi2 - phi3)', 'sin(phi2 - phi3)']
    >>> eom.tau[1].diff(eom.q[2]).subs(dict.fromkeys(eom.qd + eom.qdd, 0))   # gravity decoupled
    0
    """
    if coordinates != "absolute":
        raise BadValue(
            f"coordinates must be 'absolute' (the D-H form is A^T of it: see planar_equations "
            f"for a direct D-H derivation), got {coordinates!r}"
        )
    import sympy

    M, V, qs, s = _derive("absolute", tuple(range(5)), 5)
    q = sympy.symbols("phi1:6")
    qd = sympy.symbols("phi1d phi2d phi3d phi4d phi5d")
    qdd = sympy.symbols("phi1dd phi2dd phi3dd phi4dd phi5dd")
    plain = dict(zip(qs, q, strict=True))
    M, V = M.subs(plain), V.subs(plain)
    T = (sympy.Matrix(qd).T * M * sympy.Matrix(qd))[0] / 2
    tau = sympy.Matrix(_christoffel(M, V, q, qd, qdd))
    return EquationsOfMotion(q, qd, qdd, M, V, T, tau, tuple(s))


@lru_cache(maxsize=4)
def planar_equations(coordinates="absolute") -> EquationsOfMotion:
    """The shoulder-elbow-wrist chain in its vertical plane (base and roll held), symbolic.

    ``"absolute"``: coordinates phi2, phi3, phi4 (the cables' angles);
    ``"dh"``: theta2, theta3, theta44 (Table A-1's relative angles), derived
    directly from the chained D-H frames. The two agree through A:
    ``M_dh = A^T M_abs A`` (the test suite checks it symbolically).

    >>> planar_equations("dh").q
    (theta2, theta3, theta44)
    """
    if coordinates not in ("absolute", "dh"):
        raise BadValue(f"coordinates must be 'absolute' or 'dh', got {coordinates!r}")
    M, V, qs, s = _derive(coordinates, (1, 2, 3, 4), 3)
    names = (
        ["phi2", "phi3", "phi4"] if coordinates == "absolute" else ["theta2", "theta3", "theta44"]
    )
    return _lagrange(M, V, qs, s, names)


# --- numeric functions, compiled once per ArmParams --------------------------------------------

_BLOCK = 8192  # configurations per pass of the compiled functions (temporaries stay in cache)


class _Numeric(NamedTuple):
    tau: object  # (phi, phid, phidd) columns -> 5 columns
    M: object  # phi columns -> 15 upper-triangle entries
    g: object
    V: object


def _christoffel(M, V, q, qd, qdd):
    """Lagrange's equations in closed form, through the Christoffel symbols of M.

    tau_k = sum_j M_kj qdd_j + sum_ij Gamma_kij qd_i qd_j + dV/dq_k, with

    Gamma_kij = (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) / 2, the Christoffel
    symbols of M: the same equations ``LagrangesMethod`` forms, term by term.
    """
    import sympy

    n = len(q)
    dM = [M.diff(x) for x in q]
    tau = []
    for k in range(n):
        e = sum(M[k, j] * qdd[j] for j in range(n)) + sympy.diff(V, q[k])
        for i in range(n):
            for j in range(i, n):
                c = dM[i][k, j] + dM[j][k, i] - dM[k][i, j]
                c = c / 2 if i == j else c
                if c != 0:
                    e += c * qd[i] * qd[j]
        tau.append(e)
    return tau


@lru_cache(maxsize=8)
def _numeric(p: arm_data.ArmParams) -> _Numeric:
    import sympy

    M, V, qs, s = _derive("absolute", tuple(range(5)), 5)
    values = dict(zip(s, _param_values(p), strict=True))
    q = sympy.symbols("phi1:6")
    qd = sympy.symbols("phi1d phi2d phi3d phi4d phi5d")
    qdd = sympy.symbols("phi1dd phi2dd phi3dd phi4dd phi5dd")
    # numbers first: the zeros of this arm's parameters drop whole terms
    M = M.subs(dict(zip(qs, q, strict=True))).subs(values).applyfunc(_tidy)
    V = V.subs(dict(zip(qs, q, strict=True))).subs(values)
    tau = _christoffel(M, V, q, qd, qdd)
    upper = [M[j, k] for j in range(5) for k in range(j, 5)]
    gvec = [sympy.diff(V, qi) for qi in q]
    args = [*q, *qd, *qdd]
    eom = EquationsOfMotion(q, qd, qdd, M, V, None, tau, ())
    return _Numeric(
        sympy.lambdify(args, tau, "numpy", cse=True),
        sympy.lambdify(eom.q, upper, "numpy", cse=True),
        sympy.lambdify(eom.q, gvec, "numpy", cse=True),
        sympy.lambdify(eom.q, V, "numpy", cse=True),
    )


def _columns(fn, arrays, n_out, lead):
    """Run a compiled function on (K, 5) arrays in blocks: (K, n_out)."""
    k = len(arrays[0])
    out = np.empty((k, n_out))
    for start in range(0, k, _BLOCK):
        block = slice(start, start + _BLOCK)
        cols = [c for a in arrays for c in np.ascontiguousarray(a[block].T)]
        res = fn(*cols)
        if n_out == 1:
            res = [res]
        for j, r in enumerate(res):
            out[block, j] = r
    return out.reshape(*lead, n_out)


def _broadcast(*arrays):
    b = np.broadcast_arrays(*arrays)
    lead = b[0].shape[:-1]
    return lead, [x.reshape(-1, 5) for x in b]


# --- the fast path: the same equations as a straight-line program over (N,) columns ----------

_FAST_BLOCK = 8192  # configurations per pass: fewer passes, columns still in L2


class _Program(NamedTuple):
    run: object  # (s2, c2, ..., s5, c5, w1..w5, a1..a5, out rows, scratch rows) -> out
    n_ops: int  # numpy operations per call, besides the sines and cosines
    n_buffers: int  # scratch columns it needs
    source: str


def _trig_polynomials(p):
    """tau_abs as polynomials in s_i = sin(phi_i), c_i = cos(phi_i) (i = 2..5), rates and
    accelerations, collected by the accelerations and rate products: the program's input."""
    import sympy

    M, V, qs, s = _derive("absolute", tuple(range(5)), 5)
    values = dict(zip(s, _param_values(p), strict=True))
    q = sympy.symbols("phi1:6")
    w = sympy.symbols("w1:6")
    a = sympy.symbols("a1:6")
    sn = sympy.symbols("s2:6")
    cs = sympy.symbols("c2:6")
    M = M.subs(dict(zip(qs, q, strict=True))).subs(values)
    V = V.subs(dict(zip(qs, q, strict=True))).subs(values)
    tau = _christoffel(M, V, q, w, a)
    trig = {sympy.sin(q[i]): sn[i - 1] for i in range(1, 5)}
    trig.update({sympy.cos(q[i]): cs[i - 1] for i in range(1, 5)})
    pairs = [w[i] * w[j] for i in range(5) for j in range(i, 5)]
    out = []
    for e in tau:
        e = sympy.expand(sympy.expand(sympy.expand_trig(e)).subs(trig))
        for si, ci in zip(sn, cs, strict=True):  # c^2 = 1 - s^2: merges terms
            e = sympy.expand(e.subs(ci**2, 1 - si**2))
        out.append(sympy.collect(e, [*a, *pairs]))
    return out, (*[x for pair in zip(sn, cs, strict=True) for x in pair], *w, *a)


def _horner(e, rank):
    """e (a polynomial) with its most frequent variable factored out, recursively: x (P) + R.

    A greedy multivariate Horner form: fewer multiplications than the sum of
    monomials. ``rank`` maps each variable to (group, index): the lowest group
    goes first, then the most frequent variable, ties to the lowest index, so the
    form does not depend on the order SymPy happens to keep the terms in.

    >>> import sympy
    >>> x, y, z = sympy.symbols("x y z")
    >>> _horner(x * y + x * z + 2 * y * z, {x: (0, 0), y: (0, 1), z: (0, 2)})
    x*(y + z) + 2*y*z
    """
    import sympy

    e = sympy.expand(e)
    if not e.is_Add:
        return e
    count = {}
    for term in e.args:
        for x in term.free_symbols:
            count[x] = count.get(x, 0) + 1
    if not count or max(count.values()) < 2:
        return e
    x = min(count, key=lambda v: (rank[v][0], -count[v], rank[v][1]))
    with_x = sympy.Add(*[t for t in e.args if t.has(x)])
    rest = sympy.Add(*[t for t in e.args if not t.has(x)])
    return x * _horner(sympy.expand(with_x / x), rank) + _horner(rest, rank)


def _emit(exprs, inputs):
    """Straight-line numpy code for ``exprs`` (SymPy, after cse): one ufunc call per
    operation, its output passed by position (a keyword costs the call more), numbers as
    0-d float64 arrays ``k0, k1, ...`` (numpy converts a Python float on every call),
    scratch columns reused once their value is dead, the last operation of each result
    writing it. Returns (source, ops, buffers, constants)."""
    import sympy

    subs, reduced = sympy.cse(exprs, optimizations="basic")
    names = {x: f"x{i}" for i, x in enumerate(inputs)}
    lines, free, n_buf, ops = [], [], [0], [0]
    constants = {}
    uses = {}

    def count(e):
        for arg in sympy.preorder_traversal(e):
            if arg.is_Symbol:
                uses[arg] = uses.get(arg, 0) + 1

    for _, e in subs:
        count(e)
    for e in reduced:
        count(e)

    def buffer():
        if free:
            return free.pop()
        n_buf[0] += 1
        return f"b{n_buf[0] - 1}"

    def release(ref, temporary):
        if temporary:
            free.append(ref)

    def number(x):
        x = float(x)
        if x not in constants:
            constants[x] = f"k{len(constants)}"
        return constants[x]

    def op(fn, x, y, out):
        lines.append(f"{fn}({x}, {y}, {out})")
        ops[0] += 1

    def value(e):
        """(reference, is a temporary) for the value of e."""
        if e.is_Symbol:
            return names[e], False
        if e.is_Number:
            return number(e), False
        if e.is_Pow:
            base, k = e.args
            assert k.is_Integer and k > 1, e
            r, tmp = value(base)
            out = buffer()
            op("mul", r, r, out)
            for _ in range(int(k) - 2):
                op("mul", out, r, out)
            release(r, tmp)
            return out, True
        if e.is_Mul:
            coeff, factors = e.as_coeff_mul()
            refs = [value(f) for f in factors]
            r0, t0 = refs[0]
            out = r0 if t0 else buffer()
            if len(refs) == 1:
                op("mul", r0, number(coeff), out)
                return out, True
            r1, t1 = refs[1]
            op("mul", r0, r1, out)
            release(r1, t1)
            for r, t in refs[2:]:
                op("mul", out, r, out)
                release(r, t)
            if coeff != 1:
                op("mul", out, number(coeff), out)
            return out, True
        if e.is_Add:
            terms = sorted(e.args, key=lambda t: t.could_extract_minus_sign())
            first, rest = terms[0], terms[1:]
            out, tmp = value(first)
            if not tmp:  # the first sum goes straight into a temporary: no copy
                t, rest = rest[0], rest[1:]
                neg = t.could_extract_minus_sign()
                r, tt = value(-t if neg else t)
                new = r if tt else buffer()
                op("sub" if neg else "add", out, r, new)
                out = new
            for t in rest:
                neg = t.could_extract_minus_sign()
                r, tt = value(-t if neg else t)
                op("sub" if neg else "add", out, r, out)
                release(r, tt)
            return out, True
        raise RuntimeError(f"cannot emit {e!r}")

    for sym, e in subs:
        ref, tmp = value(e)
        if not tmp:
            new = buffer()
            lines.append(f"copyto({new}, {ref})")
            ref = new
        names[sym] = ref
    for k, e in enumerate(reduced):
        ref, tmp = value(e)
        if tmp:  # the last operation wrote the value: let it write the result instead
            assert lines[-1].endswith(f", {ref})"), lines[-1]
            lines[-1] = lines[-1][: -len(f"{ref})")] + f"out[{k}])"
        else:
            lines.append(f"copyto(out[{k}], {ref})")
            ops[0] += 1
        release(ref, tmp)
    # a cse value keeps its column to the end: a few dozen columns of one block
    args = ", ".join(f"x{i}" for i in range(len(inputs)))
    unpack = "".join(f"b{i}, " for i in range(n_buf[0]))
    body = "\n    ".join([f"{unpack}= b", *lines])
    source = f"def run({args}, out, b):\n    {body}\n    return out\n"
    return source, ops[0], n_buf[0], {name: x for x, name in constants.items()}


@lru_cache(maxsize=8)
def _fast(p: arm_data.ArmParams) -> _Program:
    """The fast path's program for this arm, compiled once (SymPy, a few seconds)."""
    exprs, inputs = _trig_polynomials(p)
    # the rates and accelerations first: each then multiplies a whole polynomial in s, c
    rank = {x: (int(i < 8), i) for i, x in enumerate(inputs)}
    exprs = [_horner(e, rank) for e in exprs]
    source, n_ops, n_buf, constants = _emit(exprs, inputs)
    namespace = {"mul": np.multiply, "add": np.add, "sub": np.subtract, "copyto": np.copyto}
    namespace.update({name: np.array(x) for name, x in constants.items()})
    exec(compile(source, f"<tmlib.dynamics fast path {id(p):x}>", "exec"), namespace)
    return _Program(namespace["run"], n_ops, n_buf, source)


def _pi_in_two():
    """pi = A + B to about 3e-26: A of 32 significant bits, so k A is exact for whole
    |k| < 2**21 and so is x - k A (Cody and Waite's reduction); B the rest, rounded."""
    from fractions import Fraction

    pi = Fraction("3.14159265358979323846264338327950288419716939937510582097494459")
    e = math.frexp(math.pi)[1]
    a = math.ldexp(math.floor(math.ldexp(math.pi, 32 - e)), e - 32)  # pi cut to 32 bits
    return a, float(pi - Fraction(a))


_PI_A, _PI_B = _pi_in_two()
#: Taylor coefficients of sin h / h - 1 in z = h^2, to h^15: on |h| <= pi/4 the first term
#: left out is below 5e-17.
_SIN_TAYLOR = tuple((-1) ** j / math.factorial(2 * j + 1) for j in range(1, 8))
_SINCOS_LIMIT = 1e5  # |x| up to which _sincos's reduction keeps 1e-15 (k < 2**21 / 60)
# _sincos's numbers as 0-d arrays: numpy converts a Python float operand on every call
_K = {
    name: np.array(x)
    for name, x in dict(
        inv_pi=1 / math.pi, a=_PI_A, b=_PI_B, half=0.5, one=1.0, two=2.0, four=4.0, eight=8.0
    ).items()
}
_K_TAYLOR = tuple(np.array(x) for x in _SIN_TAYLOR)


def _sincos(x, s, c, k, r, z):
    """s = sin x, c = cos x for |x| < _SINCOS_LIMIT, by 36 vectorised multiplications,
    additions and square roots (k, r, z are scratch arrays like x).

    numpy's sin and cos of float64 are scalar code on a CPU without AVX-512 (about
    11 ns an element each); these are SIMD, and IEEE arithmetic alone, so every CPU
    gives the same bits. x = k pi + 2 h with |h| <= pi/4; sin h by its Taylor series
    (to 5e-17), cos h = sqrt(1 - sin^2 h) (at least 0.7: no cancellation); then the
    double angle, sin 2h = 2 sin h cos h and cos 2h = 2 (1/2 - sin^2 h), and the sign
    (-1)^k.

    >>> x = np.linspace(-20, 20, 9)
    >>> s, c, k, r, z = (np.empty(9) for _ in range(5))
    >>> _sincos(x, s, c, k, r, z)
    >>> bool(np.abs(s - np.sin(x)).max() < 1e-15 and np.abs(c - np.cos(x)).max() < 1e-15)
    True
    """
    mul, add, sub, K = np.multiply, np.add, np.subtract, _K
    mul(x, K["inv_pi"], k)
    np.rint(k, k)
    mul(k, K["a"], r)
    sub(x, r, r)
    mul(k, K["b"], z)
    sub(r, z, r)
    mul(r, K["half"], r)  # h
    mul(r, r, z)
    mul(z, _K_TAYLOR[-1], s)  # Horner
    for a in _K_TAYLOR[-2::-1]:
        add(s, a, s)
        mul(s, z, s)
    add(s, K["one"], s)
    mul(s, r, s)  # sin h
    mul(s, s, c)
    sub(K["one"], c, r)
    np.sqrt(r, r)  # cos h
    mul(s, r, s)  # sin 2h / 2
    sub(K["half"], c, c)  # cos 2h / 2
    # 2 (-1)^k = 2 - 4 k + 8 floor(k / 2)
    mul(k, K["half"], z)
    np.floor(z, z)
    mul(z, K["eight"], z)
    add(z, K["two"], z)
    mul(k, K["four"], k)
    sub(z, k, z)
    mul(s, z, s)
    mul(c, z, c)


def _fast_inverse_dynamics(fq, fqd, fqdd, p):
    """tau_dh for (K, 5) D-H arrays through the straight-line program, block by block.

    The coupling is additions, not matrix products (on (K, 5) arrays a product
    by a 5 x 5 matrix costs more than the program's arithmetic): phi3 = q2 + q3,
    phi4 = phi3 + q4, likewise for the rates and accelerations, and tau_dh =
    A^T tau_abs is two suffix sums (each joint carries the torques beyond it).
    The absolute angles, rates and accelerations are formed straight from the
    inputs' columns into buffers reused from block to block (no transposed copies,
    no large temporaries to fault in).
    """
    prog = _fast(p)
    k = len(fq)
    tau = np.empty((5, k))
    size = min(_FAST_BLOCK, max(k, 1))
    w, acc = np.empty((5, size)), np.empty((5, size))
    angles = np.empty((4, size))  # phi2..phi5
    trig = np.empty((8, size))  # s2..s5, c2..c5
    interleaved = [trig[i] for i in (0, 4, 1, 5, 2, 6, 3, 7)]  # the program's s2, c2, s3, ...
    work = np.empty((3, 4, size))
    scratch = np.empty((prog.n_buffers, size))
    # phi3, phi4 are sums of up to three D-H angles
    small = k == 0 or 3 * max(fq.max(), -fq.min()) < _SINCOS_LIMIT
    add, copyto = np.add, np.copyto
    for start in range(0, k, size):
        n = min(size, k - start)
        b = slice(start, start + n)
        x = fq[b]
        ang = angles[:, :n]
        copyto(ang[0], x[:, 1])
        add(x[:, 1], x[:, 2], ang[1])
        add(ang[1], x[:, 3], ang[2])
        copyto(ang[3], x[:, 4])
        if small:
            _sincos(ang, trig[:4, :n], trig[4:, :n], *work[:, :, :n])
        else:
            np.sin(ang, out=trig[:4, :n])
            np.cos(ang, out=trig[4:, :n])
        for buf, src in ((w, fqd), (acc, fqdd)):  # the absolute rates and accelerations
            x, y = src[b], buf[:, :n]
            copyto(y[:2], x[:, :2].T)
            add(x[:, 1], x[:, 2], y[2])
            add(y[2], x[:, 3], y[3])
            copyto(y[4], x[:, 4])
        trig_n = [t[:n] for t in interleaved]
        prog.run(*trig_n, *w[:, :n], *acc[:, :n], list(tau[:, b]), list(scratch[:, :n]))
    add(tau[2], tau[3], tau[2])  # tau_dh = A^T tau_abs
    add(tau[1], tau[2], tau[1])
    return tau.T


def mass_matrix(q, params=None) -> np.ndarray:
    """M(q) in D-H joint angles (..., 5) -> (..., 5, 5), kg m^2 (links only, no rotors).

    >>> M = mass_matrix([0, 0, 0, 0, 0])
    >>> M.shape, bool(np.allclose(M, M.T)), bool(np.all(np.linalg.eigvalsh(M) > 0))
    ((5, 5), True, True)
    >>> mass_matrix([0, 0, 0])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: q must have 5 entries (the D-H joints of Table A-1) ..., got shape (3,)
    """
    q = _joint_array(q, "q")
    num = _numeric(_params(params))
    a = coupling_matrix()
    lead, (flat,) = _broadcast(q)
    upper = _columns(num.M, [flat @ a.T], 15, (len(flat),))
    m = np.empty((len(flat), 5, 5))
    iu = np.triu_indices(5)
    m[:, iu[0], iu[1]] = upper
    m[:, iu[1], iu[0]] = upper
    return (a.T @ m @ a).reshape(*lead, 5, 5)


def gravity(q, params=None) -> np.ndarray:
    """g(q): the torque each D-H joint must give to hold the arm still, (..., 5) N m.

    >>> gravity([0, np.pi / 2, 0, 0, 0]).round(6) + 0     # arm straight up: nothing to hold
    array([0., 0., 0., 0., 0.])
    """
    q = _joint_array(q, "q")
    num = _numeric(_params(params))
    a = coupling_matrix()
    lead, (flat,) = _broadcast(q)
    g_abs = _columns(num.g, [flat @ a.T], 5, (len(flat),))
    return (g_abs @ a).reshape(*lead, 5)


def inverse_dynamics(q, qd, qdd, params=None) -> np.ndarray:
    """tau = M(q) qdd + C(q, qd) qd + g(q): D-H joint torques (..., 5), N m.

    q, qd, qdd are the five D-H joint angles of Table A-1 (rad, rad/s, rad/s^2),
    broadcast against each other over leading axes. The torques are on the D-H
    joints (relative angles); ``motor_torques`` turns them into what the motors
    give through the cables. Links, pen and payload only (no motor rotors; the
    pen's force on the paper is ``pen_torques``).

    The numbers come from a straight-line program over (N,) columns, in blocks
    (``_fast``): the SymPy equations with this arm's numbers in, written in
    s_i = sin(phi_i), c_i = cos(phi_i) of the four absolute angles that matter
    (the base angle never enters), collected by accelerations and rate products,
    each polynomial in a greedy Horner form (``_horner``), common subexpressions
    shared, one numpy ufunc call into a reused buffer per operation. Per
    configuration: the sines and cosines of four angles by 36 SIMD operations
    (``_sincos``, for angles under 10^5 rad; numpy's sin and cos beyond) and 175
    ufunc calls, the last of each result writing it, where the lambdified
    equations took 14 sin/cos and 291 operations (SymPy's count after cse).
    Every operation is a correctly rounded IEEE one, so the result does not
    depend on the CPU's vector width or the BLAS. ``_sympy_inverse_dynamics`` is
    the lambdified form; the tests hold the two, and roboticstoolbox's ``rne``,
    to 1e-9.

    >>> tau = inverse_dynamics([0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 1, 0, 0, 0])
    >>> tau.round(3)          # accelerating the shoulder from rest at Home
    array([0.   , 2.136, 0.846, 0.086, 0.   ])
    >>> inverse_dynamics([0, 0, 0, 0, 0], [0, 0, 0, 0, np.nan], 0)
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: qd must be finite, got [0, 0, 0, 0, nan]
    """
    motion = _motion(q, qd, qdd)
    p = _params(params)
    lead, (fq, fqd, fqdd) = _broadcast(*motion)
    return _fast_inverse_dynamics(fq, fqd, fqdd, p).reshape(*lead, 5)


def _motion(q, qd, qdd):
    q = _joint_array(q, "q")
    qd = _joint_array(qd, "qd") if np.ndim(qd) else _joint_array(np.full(5, qd), "qd")
    qdd = _joint_array(qdd, "qdd") if np.ndim(qdd) else _joint_array(np.full(5, qdd), "qdd")
    return q, qd, qdd


def _sympy_inverse_dynamics(q, qd, qdd, params=None) -> np.ndarray:
    """``inverse_dynamics`` through the lambdified SymPy equations (the fast path's reference)."""
    motion = _motion(q, qd, qdd)
    num = _numeric(_params(params))
    a = coupling_matrix()
    lead, (fq, fqd, fqdd) = _broadcast(*motion)
    tau_abs = _columns(num.tau, [fq @ a.T, fqd @ a.T, fqdd @ a.T], 5, (len(fq),))
    return (tau_abs @ a).reshape(*lead, 5)


def coriolis(q, qd, params=None) -> np.ndarray:
    """C(q, qd) qd: the velocity-product torques (..., 5) N m (inverse dynamics minus gravity).

    >>> coriolis([0, 0, 0, 0, 0], [0, 0, 0, 0, 0]).round(6) + 0
    array([0., 0., 0., 0., 0.])
    """
    q = _joint_array(q, "q")
    return inverse_dynamics(q, qd, np.zeros(5), params) - gravity(q, params)


def energy(q, qd, params=None) -> np.ndarray:
    """Kinetic plus potential energy (J), potential zero with every centre at the table top.

    >>> float(energy([0, np.pi / 2, 0, 0, 0], [0, 0, 0, 0, 0]) > energy([0] * 5, [0] * 5))
    1.0
    """
    q = _joint_array(q, "q")
    qd = _joint_array(qd, "qd")
    m = mass_matrix(q, params)
    kinetic = 0.5 * np.einsum("...i,...ij,...j->...", qd, m, qd)
    num = _numeric(_params(params))
    lead, (flat,) = _broadcast(q)
    v = _columns(num.V, [flat @ coupling_matrix().T], 1, (len(flat),))[..., 0]
    return kinetic + v.reshape(lead)


def forward_dynamics(q, qd, tau, params=None) -> np.ndarray:
    """qdd = M(q)^-1 (tau - C(q, qd) qd - g(q)), D-H joints (..., 5), rad/s^2.

    >>> q = [0, 0.3, -1.0, 0.2, 0.0]
    >>> bool(np.allclose(forward_dynamics(q, [0] * 5, gravity(q)), 0))   # held still
    True
    """
    q = _joint_array(q, "q")
    tau = _joint_array(tau, "tau")
    bias = inverse_dynamics(q, qd, np.zeros(5), params)
    return np.linalg.solve(mass_matrix(q, params), (tau - bias)[..., None])[..., 0]


def simulate(q0, qd0, t_end, tau=None, params=None, **options):
    """Integrate the arm's motion from (q0, qd0) for ``t_end`` s (``scipy.integrate.solve_ivp``).

    ``tau(t, q, qd)`` gives the joint torques (None: no torque, the arm falls
    freely, undamped). Returns the solve_ivp result: ``t`` and ``y`` (10, n), q then qd.

    >>> sol = simulate([0, 0, 0, 0, 0], [0] * 5, 0.1, rtol=1e-10, atol=1e-10)
    >>> bool(sol.y[1, -1] < 0)     # the unheld shoulder drops
    True
    """
    from scipy.integrate import solve_ivp

    if not (isinstance(t_end, int | float) and t_end > 0 and math.isfinite(t_end)):
        raise BadValue(f"t_end must be a positive number of seconds, got {t_end!r}")
    p = _params(params)
    state0 = np.concatenate([_joint_array(q0, "q0"), _joint_array(qd0, "qd0")])

    def rhs(t, y):
        q, qd = y[:5], y[5:]
        torque = np.zeros(5) if tau is None else np.asarray(tau(t, q, qd), dtype=float)
        return np.concatenate([qd, forward_dynamics(q, qd, torque, p)])

    options.setdefault("method", "DOP853")
    return solve_ivp(rhs, (0.0, float(t_end)), state0, **options)


# --- motors -----------------------------------------------------------------------------------


def motor_torques(q, qd, qdd, params=None, rotors=True) -> np.ndarray:
    """The torque each motor's shaft gives (..., 5) N m for a D-H motion, through the cables.

    tau_dh = A^T tau_abs and tau_abs = B^T tau_motor (equal power through the
    gears and cables), so tau_motor = (B A)^-T tau_dh; with ``rotors`` each
    rotor's own inertia times its acceleration is added.

    >>> motor_torques([0, 0, 0, 0, 0], [0] * 5, [0] * 5).round(4) + 0   # Home, holding
    array([ 0.    , -0.071 , -0.0704, -0.0108, -0.0108])
    """
    p = _params(params)
    q = _joint_array(q, "q")
    qdd_a = _joint_array(qdd, "qdd") if np.ndim(qdd) else _joint_array(np.full(5, qdd), "qdd")
    tau = inverse_dynamics(q, qd, qdd_a, p)
    ba = motor_matrix(p) @ coupling_matrix()
    out = np.linalg.solve(ba.T, tau[..., None])[..., 0]
    if rotors:
        out = out + p.rotor_inertia * (qdd_a @ ba.T)
    return out


# --- the pen on the paper ---------------------------------------------------------------------

#: The pen's tip touches the paper when the finger centre is at most this high above the
#: table top (m): one step of the arm's resolution, as on the simulated arm (``tmlib.sim``).
PEN_CONTACT = arm.RESOLUTION * arm_data.INCH


def _pen_jacobian(q, p):
    """d(finger centre)/d(absolute angles), (..., 3, 5): the point of the D-H chain, LL out."""
    phi = q @ coupling_matrix().T
    s, c = np.sin(phi), np.cos(phi)
    lengths = np.array([0.0, p.L, p.L, p.LL, 0.0])  # the links that carry the point
    reach = (lengths * c).sum(axis=-1)  # from the base axis, in the arm's vertical plane
    c1, s1 = c[..., :1], s[..., :1]
    jac = np.stack([-lengths * s * c1, -lengths * s * s1, lengths * c], axis=-2)
    jac[..., 0, 0] = -reach * s1[..., 0]  # the base swings the point round
    jac[..., 1, 0] = reach * c1[..., 0]
    return jac


def pen_touches(steps) -> np.ndarray:
    """Does the pen's tip touch the paper, for motor registers (..., 6)? (...,) bool.

    The tip is at the finger centre of ``kinematics.cart_disp`` (with the hand
    length of the fingers' opening, Eqn 22), and touches when that is at most
    ``PEN_CONTACT`` above the table top: the simulated arm's rule for its ink.

    >>> pen_touches([[0, -522, 1159, 384, 384, 1159], [0] * 6]).tolist()   # Cal Pt, Home
    [True, False]
    """
    z = kinematics.cart_disp(np.asarray(steps, dtype=float))[..., 2] * arm_data.INCH
    return z <= PEN_CONTACT


def pen_torques(q, force=None, params=None) -> np.ndarray:
    """tau = J(q)^T F: the D-H joint torques (..., 5) N m that hold a force F at the pen's tip.

    ``force`` (..., 3) N is what the pen exerts on what it touches, in the base
    frame (x forward at theta1 = 0, z up); by default the pen pressing on the
    paper, ``(0, 0, -params.pen_force)``: the spring pushes the paper down and
    the paper pushes the arm up, so on the paper the joints hold the arm
    against gravity *minus* the pen's push. J is the finger centre's Jacobian
    against the joints (the virtual work of F is F . dp = tau . dq), the point
    the D-H chain's finger centre (``params.LL`` beyond the wrist); the roll
    (theta5) does not move it. Add it to ``inverse_dynamics`` for an arm
    drawing; ``step_move`` and ``plan_margins`` do, where the tip touches.

    >>> calpt = steps_to_dh([0, -522, 1159, 384, 384, 1159])
    >>> pen_torques(calpt).round(4) + 0            # 1 N down at Cal Pt: the shoulder is helped
    array([ 0.    , -0.1271,  0.0319,  0.    ,  0.    ])
    >>> round(float((gravity(calpt) + pen_torques(calpt))[1]), 3)   # the D-H shoulder, drawing
    0.864
    """
    p = _params(params)
    q = _joint_array(q, "q")
    if force is None:
        force = np.array([0.0, 0.0, -p.pen_force])
    f = np.asarray(force, dtype=float)
    if f.shape[-1:] != (3,) or not np.all(np.isfinite(f)):
        raise BadValue(f"force must be finite [Fx, Fy, Fz] in N in its last axis, got {force!r}")
    jac = _pen_jacobian(q, p)
    tau_abs = np.einsum("...ij,...i->...j", jac, f)
    return tau_abs @ coupling_matrix() + 0.0


def _pen_in_contact(pen, steps):
    """(...,) bool for registers (..., 6): where the pen presses, by ``pen_touches`` (pen=None)
    or everywhere / nowhere (pen=True / False)."""
    if pen is None:
        return pen_touches(steps)
    if isinstance(pen, bool | np.bool_):
        return np.full(steps.shape[:-1], bool(pen))
    raise BadType(f"pen must be None (where the tip touches), True or False, got {pen!r}")


def _pen_motor_torques(q, contact, p):
    """The motor shafts' share (..., 5) N m of pressing the pen, where ``contact``."""
    if p.pen_force == 0 or not np.any(contact):
        return np.zeros(q.shape)
    ba = motor_matrix(p) @ coupling_matrix()
    tau = np.where(contact[..., None], pen_torques(q, params=p), 0.0)
    return np.linalg.solve(ba.T, tau[..., None])[..., 0]


class StepMove(NamedTuple):
    """A ``@STEP`` move at a constant rate, and what its motors need and have (``step_move``).

    ``t`` (n,) s; ``steps`` (n, 6) motor half-steps from Home along the move;
    ``rates`` (5,) half-steps/s of motors 1-5; ``torque`` (n, 5) N m the
    motors give while stepping at those rates; ``available`` (5,) their
    pull-out torque at those rates; ``margin`` (n, 5) = available - |torque|
    (for motors that move; inf for a motor that stands still); ``start_torque``
    (5,) what each motor needs in the first instants, catching up with its
    rate from rest; ``start_margin`` (5,) = available - |start_torque|;
    ``pen_down`` (n,) where the pen presses on the paper; ``pen_torque`` (n, 5)
    the share of ``torque`` that presses it (``pen_torques`` at the motors, 0
    off the paper); ``start_hold`` (5,) the part of ``start_torque`` that holds
    the start pose (gravity and the pen), the rest is the acceleration's.
    """

    t: np.ndarray
    steps: np.ndarray
    rates: np.ndarray
    torque: np.ndarray
    available: np.ndarray
    margin: np.ndarray
    start_torque: np.ndarray
    start_margin: np.ndarray
    pen_down: np.ndarray
    pen_torque: np.ndarray
    start_hold: np.ndarray

    @property
    def loses_steps(self) -> bool:
        """True if some moving motor's torque exceeds its pull-out torque (start or run)."""
        return bool(min(self.margin.min(), self.start_margin.min()) < 0)


def step_move(start, delta, sp, params=None, n=50, pen=None) -> StepMove:
    """The torques along ``@STEP sp,delta`` from motor half-steps ``start`` (the simulator's model).

    Every motor steps at a constant rate, all finishing together
    (``protocol.move_time``), with no ramp: the D-H angles move linearly in
    time, so along the move the motors carry gravity and the velocity terms,
    and, where the pen's tip touches the paper (``pen_touches``; ``pen=True``
    or ``False`` to say so instead), the pen's force (``pen_torques``).
    At the start each rotor must jump from rest to its rate; a rotor that
    accelerates uniformly falls behind the commanded steps by rate^2 / (2 a),
    so staying within ``params.lag_limit`` half-steps needs a = rate^2 /
    (2 lag_limit): that inertial torque is ``start_torque``.

    Raising the arm from Cal Pt on the shoulder motor alone:

    >>> calpt, up = [0, -522, 1159, 384, 384, 1159], [0, -300, 0, 0, 0, 0]
    >>> m = step_move(calpt, up, 240)
    >>> round(float(m.rates[1]), 1), bool(m.loses_steps), bool(m.margin.min() > 0)
    (444.4, True, True)
    >>> bool(step_move(calpt, up, 220).loses_steps)    # slower: it keeps up from the start
    False

    Drawing along the sheet, the pen's push takes some of the shoulder's load:

    >>> draw = step_move(calpt, [0, 40, -60, 0, 0, -60], 200)
    >>> bool(draw.pen_down.all()), draw.pen_torque[0].round(4) + 0
    (True, array([ 0.    ,  0.009 , -0.0031,  0.    ,  0.    ]))
    >>> step_move([0] * 6, [1] * 6, 246)
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: sp must be a whole number 0-245, got 246
    """
    p = _params(params)
    if isinstance(sp, bool) or not isinstance(sp, int | np.integer) or not 0 <= sp <= 245:
        raise BadValue(f"sp must be a whole number 0-245, got {sp!r}")
    start = np.asarray(start, dtype=float)
    delta = np.asarray(delta, dtype=float)
    if start.shape != (6,) or delta.shape != (6,):
        raise BadValue(f"start and delta are six half-step counts, got {start!r} and {delta!r}")
    if not (isinstance(n, int) and n >= 2):
        raise BadValue(f"n must be a whole number >= 2, got {n!r}")
    duration = protocol.move_time(sp, delta)
    if duration == 0:
        raise BadValue("delta moves no motor: there is no move to analyse")
    f = np.linspace(0.0, 1.0, n)
    steps = start + f[:, None] * delta
    q = steps_to_dh(steps)
    qd = (steps_to_dh(start + delta) - steps_to_dh(start)) / duration
    rates = np.abs(delta[:5]) / duration
    contact = _pen_in_contact(pen, steps)
    pen_torque = _pen_motor_torques(q, contact, p)
    torque = motor_torques(q, qd, np.zeros(5), p) + pen_torque
    available = p.motor_torque_limit(rates)
    moving = rates > 0
    margin = np.where(moving, available - np.abs(torque), np.inf)
    # catching up from rest: each motor's acceleration in its half-steps/s^2
    accel_steps = np.sign(delta[:5]) * rates**2 / (2 * p.lag_limit)
    accel_motor = accel_steps * (2 * math.pi / p.motor_half_steps)  # rad/s^2 at the shaft
    ba = motor_matrix(p) @ coupling_matrix()
    qdd0 = np.linalg.solve(ba, accel_motor)
    start_hold = motor_torques(q[0], np.zeros(5), np.zeros(5), p) + pen_torque[0]
    start_torque = motor_torques(q[0], np.zeros(5), qdd0, p) + pen_torque[0]
    start_margin = np.where(moving, available - np.abs(start_torque), np.inf)
    return StepMove(
        f * duration,
        steps,
        rates,
        torque,
        available,
        margin,
        start_torque,
        start_margin,
        contact,
        pen_torque,
        start_hold,
    )


class PlanMargins(NamedTuple):
    """``step_move``'s margins for every move of a plan at one SP (``plan_margins``).

    ``rates`` (m, 5) half-steps/s of motors 1-5 in each move; ``margin`` (m, 5)
    the worst margin along each move; ``start_margin`` (m, 5) the margin at its
    start; inf for a motor that stands still in that move (or a move of no steps);
    ``pen_down`` (m,) whether the pen presses on the paper somewhere along the move.
    """

    rates: np.ndarray
    margin: np.ndarray
    start_margin: np.ndarray
    pen_down: np.ndarray

    @property
    def loses(self) -> np.ndarray:
        """(m,) bool: does each move lose steps (at its start or along it)?"""
        return np.minimum(self.margin, self.start_margin).min(axis=1) < 0

    @property
    def loses_steps(self) -> bool:
        """True if some move of the plan loses steps."""
        return bool(self.loses.any())


def plan_margins(start, deltas, sp, params=None, n=50, pen=None) -> PlanMargins:
    """``step_move`` for a whole sequence of ``@STEP`` moves at ``sp``, in one batch.

    ``start`` (6,) the registers before the first move, ``deltas`` (m, 6) each
    move's relative half-steps (``Plan.start`` and ``Plan.relative_steps()``
    of ``tmlib.drawing``). Move k's margins equal ``step_move`` from
    ``start + deltas[:k].sum(0)``. ``pen`` as in ``step_move`` (None: the pen
    presses where its tip touches the paper), or (m,) bools, one per move (a
    plan's ``pen_down``, say).

    >>> calpt = [0, -522, 1159, 384, 384, 1159]
    >>> pm = plan_margins(calpt, [[0, -300, 0, 0, 0, 0], [0, 300, 0, 0, 0, 0]], 240)
    >>> pm.loses.tolist()                   # lifting from Cal Pt slips; lowering back does not
    [True, False]
    >>> m = step_move(calpt, [0, -300, 0, 0, 0, 0], 240)
    >>> bool(np.allclose(pm.start_margin[0], m.start_margin))
    True
    """
    p = _params(params)
    if isinstance(sp, bool) or not isinstance(sp, int | np.integer) or not 0 <= sp <= 245:
        raise BadValue(f"sp must be a whole number 0-245, got {sp!r}")
    start = np.asarray(start, dtype=float)
    deltas = np.asarray(deltas, dtype=float)
    if start.shape != (6,) or deltas.ndim != 2 or deltas.shape[1] != 6:
        raise BadValue(
            f"start is six half-step counts and deltas an (m, 6) array, got shapes "
            f"{start.shape} and {deltas.shape}"
        )
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(deltas))):
        raise BadValue("start and deltas must be finite half-step counts")
    if not (isinstance(n, int) and n >= 2):
        raise BadValue(f"n must be a whole number >= 2, got {n!r}")
    m = len(deltas)
    if not (pen is None or isinstance(pen, bool | np.bool_)):
        flags = np.asarray(pen)
        if flags.shape != (m,) or flags.dtype != bool:
            raise BadValue(
                f"pen must be None, True, False or {m} bools (one per move), got {pen!r}"
            )
    inf = np.full((m, 5), np.inf)
    if m == 0:
        return PlanMargins(np.zeros((0, 5)), inf, inf, np.zeros(0, dtype=bool))
    starts = start + np.vstack([np.zeros((1, 6)), np.cumsum(deltas, axis=0)[:-1]])
    duration = np.abs(deltas).max(axis=1) * protocol.step_period(int(sp))
    go = duration > 0
    safe = np.where(go, duration, 1.0)
    f = np.linspace(0.0, 1.0, n)
    steps = starts[:, None, :] + f[None, :, None] * deltas[:, None, :]  # (m, n, 6)
    q = steps_to_dh(steps)
    qd = (steps_to_dh(starts + deltas) - steps_to_dh(starts)) / safe[:, None]
    rates = np.abs(deltas[:, :5]) / safe[:, None]
    if pen is None or isinstance(pen, bool | np.bool_):
        contact = _pen_in_contact(pen, steps)  # (m, n)
    else:
        contact = np.repeat(flags[:, None], n, axis=1)
    pen_torque = _pen_motor_torques(q, contact, p)
    torque = motor_torques(q, qd[:, None, :], np.zeros(5), p) + pen_torque  # (m, n, 5)
    available = p.motor_torque_limit(rates)
    moving = (rates > 0) & go[:, None]
    margin = np.where(moving, available - np.abs(torque).max(axis=1), np.inf)
    accel_steps = np.sign(deltas[:, :5]) * rates**2 / (2 * p.lag_limit)
    accel_motor = accel_steps * (2 * math.pi / p.motor_half_steps)
    ba = motor_matrix(p) @ coupling_matrix()
    qdd0 = np.linalg.solve(ba, accel_motor.T).T
    start_torque = motor_torques(q[:, 0], np.zeros(5), qdd0, p) + pen_torque[:, 0]
    start_margin = np.where(moving, available - np.abs(start_torque), np.inf)
    pen_down = contact.any(axis=1) & go
    return PlanMargins(np.where(go[:, None], rates, 0.0), margin, start_margin, pen_down)


def fastest_safe_speed(start, deltas, params=None, n=50) -> int | None:
    """The highest SP (0-245) at which no move of the sequence loses steps; None if none.

    Scans down from SP 245 with ``plan_margins`` (the start of a move counts,
    as along it).

    >>> calpt = [0, -522, 1159, 384, 384, 1159]
    >>> fastest_safe_speed(calpt, [[0, -300, 0, 0, 0, 0]])   # the lift of step_move's example
    236
    """
    for sp in range(245, -1, -1):
        if not plan_margins(start, deltas, sp, params, n).loses_steps:
            return sp
    return None


# --- time scaling -----------------------------------------------------------------------------


def _profile_args(duration, ramp):
    if not (isinstance(duration, int | float) and duration > 0 and math.isfinite(duration)):
        raise BadValue(f"duration must be a positive number of seconds, got {duration!r}")
    if not (isinstance(ramp, int | float) and 0 < ramp <= 0.5):
        raise BadValue(f"ramp must be a fraction of the duration in (0, 0.5], got {ramp!r}")


def trapezoid(t, duration, ramp=0.25):
    """Trapezoidal time scaling s(t) of a move: (s, ds/dt, d2s/dt2), s from 0 to 1.

    Constant acceleration for ``ramp`` of the ``duration``, cruise, constant
    deceleration. Peak rate 1 / (duration (1 - ramp)).

    >>> [round(float(x), 4) for x in trapezoid(0.5, 1.0)]
    [0.5, 1.3333, 0.0]
    >>> trapezoid(0.5, 1.0, ramp=0.7)
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: ramp must be a fraction of the duration in (0, 0.5], got 0.7
    """
    _profile_args(duration, ramp)
    t = np.clip(np.asarray(t, dtype=float), 0.0, duration)
    ta = ramp * duration
    v = 1.0 / (duration - ta)
    a = v / ta
    s = np.where(
        t < ta,
        0.5 * a * t**2,
        np.where(t <= duration - ta, v * (t - ta / 2), 1.0 - 0.5 * a * (duration - t) ** 2),
    )
    sd = np.where(t < ta, a * t, np.where(t <= duration - ta, v, a * (duration - t)))
    sdd = np.where(t < ta, a, np.where(t <= duration - ta, 0.0, -a))
    return s, sd, sdd


def scurve(t, duration, ramp=0.25):
    """S-curve time scaling: the ramps' acceleration rises and falls as sin^2 (no jerk jumps).

    Same ramp fractions and peak rate as ``trapezoid``; the peak acceleration is twice as large.

    >>> [round(float(x), 4) for x in scurve(0.5, 1.0)]
    [0.5, 1.3333, 0.0]
    >>> round(float(scurve(0.125, 1.0)[2]), 4)      # mid-ramp: the peak acceleration
    10.6667
    """
    _profile_args(duration, ramp)
    t = np.clip(np.asarray(t, dtype=float), 0.0, duration)
    ta = ramp * duration
    v = 1.0 / (duration - ta)

    def up(u):  # u in [0, ta]: rate v (u/ta - sin(2 pi u/ta)/(2 pi)), its integral and slope
        x = u / ta
        sd = v * (x - np.sin(2 * np.pi * x) / (2 * np.pi))
        s = v * ta * (x**2 / 2 + (np.cos(2 * np.pi * x) - 1) / (4 * np.pi**2))
        sdd = (v / ta) * (1 - np.cos(2 * np.pi * x))
        return s, sd, sdd

    s1, sd1, sdd1 = up(np.minimum(t, ta))
    s3, sd3, sdd3 = up(np.minimum(duration - t, ta))
    s = np.where(t < ta, s1, np.where(t <= duration - ta, v * (t - ta / 2), 1.0 - s3))
    sd = np.where(t < ta, sd1, np.where(t <= duration - ta, v, sd3))
    sdd = np.where(t < ta, sdd1, np.where(t <= duration - ta, 0.0, -sdd3))
    return s, sd, sdd


def _profile_margin(start, delta, duration, profile, ramp, p, n):
    # n even samples, and the last instant inside each ramp: there a trapezoid's rate is at
    # its peak while its acceleration is still whole, the worst instant, which a grid misses
    ta = ramp * duration
    corners = [np.nextafter(ta, 0.0), np.nextafter(duration - ta, duration)]
    t = np.sort(np.concatenate([np.linspace(0.0, duration, n), corners]))
    s, sd, sdd = profile(t, duration, ramp)
    steps = start + s[:, None] * delta
    q0, q1 = steps_to_dh(start), steps_to_dh(start + delta)
    q = steps_to_dh(steps)
    dq = q1 - q0
    torque = motor_torques(q, sd[:, None] * dq, sdd[:, None] * dq, p)
    rates = np.abs(sd[:, None] * delta[:5])
    return p.motor_torque_limit(rates) - np.abs(torque)


def shortest_time(start, delta, params=None, profile="trapezoid", ramp=0.25, n=200):
    """The shortest duration (s) of a move with a ramped profile under the motors' torque limits.

    Bisection on the duration: along the profile every motor's torque must stay
    within its pull-out torque at its instantaneous rate. ``profile`` is
    ``"trapezoid"`` or ``"scurve"``.

    >>> calpt = [0, -522, 1159, 384, 384, 1159]
    >>> t = shortest_time(calpt, [300, 0, 0, 0, 0, 0])
    >>> t < protocol.move_time(200, [300, 0, 0, 0, 0, 0])   # faster than SP 200's constant rate
    True
    """
    p = _params(params)
    shape = {"trapezoid": trapezoid, "scurve": scurve}
    if profile not in shape:
        raise BadValue(f"profile must be 'trapezoid' or 'scurve', got {profile!r}")
    start = np.asarray(start, dtype=float)
    delta = np.asarray(delta, dtype=float)
    if not np.any(delta[:5]):
        raise BadValue("delta moves no arm motor: there is no move to time")

    def ok(duration):
        return _profile_margin(start, delta, duration, shape[profile], ramp, p, n).min() >= 0

    hi = 1.0
    while not ok(hi):
        hi *= 2
        if hi > 1e4:
            raise BadValue("no duration under 10^4 s keeps the torques within the motors'")
    lo = 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


# --- the peer -------------------------------------------------------------------------------


def to_roboticstoolbox(params=None):
    """Table A-1 as a ``roboticstoolbox.DHRobot`` with these link lengths (m) and inertias.

    No motor rotors (Jm = 0, G = 1) and no friction: the same model as
    ``inverse_dynamics``. Gravity is ``params.gravity`` along -z.

    >>> robot = to_roboticstoolbox()
    >>> robot.n, round(robot.links[1].a, 4), round(robot.links[1].m, 2)
    (5, 0.1778, 0.4)
    """
    from roboticstoolbox import DHRobot, RevoluteDH

    p = _params(params)
    geometry = [
        dict(d=p.h, a=0.0, alpha=math.pi / 2),
        dict(d=0.0, a=p.L, alpha=0.0),
        dict(d=0.0, a=p.L, alpha=0.0),
        dict(d=0.0, a=0.0, alpha=math.pi / 2, offset=math.pi / 2),
        dict(d=p.LL, a=0.0, alpha=0.0),
    ]
    links = [
        RevoluteDH(
            **geo, m=b.mass, r=list(b.com), I=list(b.inertia), Jm=0.0, G=1.0, B=0.0, Tc=[0, 0]
        )
        for geo, b in zip(geometry, p.links(), strict=True)
    ]
    return DHRobot(links, name="Teachmover", gravity=[0.0, 0.0, -p.gravity])
