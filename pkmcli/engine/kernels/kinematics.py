"""The joint-coordinate equations of :class:`~pkmcli.model.kinematics.TreeKinematics`
compiled to machine code (numba), one pose after the other: the body
placements along the spanning tree, the coordinates' twists, the residuals
and Jacobian of the loop-closing joints, and the TCP with its Jacobian.

These are the numbers of ``TreeKinematics.grounded_placements``, ``twists``,
``closure`` and ``tcp`` (the NumPy reference, tested equal to round-off),
for the evaluations that Newton's method repeats many times per pose, and
that method itself (:func:`newton`), its end (:func:`finish`: actuated
values, regularity certificates, kinematic condition), and the linear
algebra they share (Cholesky and LU solves, the Gram matrices' eigenvalues
by Householder tridiagonalisation and QL or Laguerre's method). Mimic
couplings are left to the reference (:func:`supports`).

The kernel reads the model only through its table view
(:class:`~pkmcli.model.kinematics_table.KinematicsTable`), passed to the
compiled functions as one named tuple (:class:`Arrays`: the same machine
code as the positional tuple it replaces, its dispatch a few microseconds
a call, docs/kinematics_speed.md); the state update's columns and the
actuated joints reach :func:`_newton` and :func:`_finish` as arguments of
their own.

Imported only through :func:`pkmcli.engine.kernels.load` (the compiled
robot: maps, benchmarks, the real-time API), never on the path of
``pkm solve``.

Why one module: numba's cache of a compiled function is checked against
its own file only (the file's modification time and size), not against
the files of the compiled functions it calls, whose machine code it
holds inlined, nor the constants it reads from other modules. Split over
several files, an edit of the shared linear algebra would leave Newton's
cached machine code running the old version (numba 0.68 does so) until
the cache is cleared. So the compiled functions that call each other live
in this one file, and another module's constants are passed as arguments
(``near_half_turn``); each kernel module is self-contained in the same
way (its small helpers such as :func:`_fill` are its own).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pkmcli.fem import frames
from pkmcli.model.kinematics import TreeKinematics
from pkmcli.model.kinematics_table import KinematicsTable


def supports(tk: TreeKinematics) -> bool:
    """Whether the kernel evaluates these kinematics (no mimic couplings)."""
    return not tk.mimics


class Arrays(NamedTuple):
    """The :class:`~pkmcli.model.kinematics_table.KinematicsTable` as the
    compiled functions' one argument ``tb`` (numba passes a named tuple as
    one struct: no copies, fields by name), with the constant
    ``near_half_turn`` (:data:`pkmcli.fem.frames.NEAR_HALF_TURN`)."""

    nb: int
    j_parent: np.ndarray
    j_child: np.ndarray
    j_forward: np.ndarray
    j_o: np.ndarray
    j_first: np.ndarray
    j_ntrans: np.ndarray
    j_trans: np.ndarray
    j_nrot: np.ndarray
    j_rot: np.ndarray
    j_ball: np.ndarray
    c_carrier: np.ndarray
    c_axis: np.ndarray
    c_sign: np.ndarray
    c_body2: np.ndarray
    c_pivot: np.ndarray
    c_rot: np.ndarray
    moves: np.ndarray
    k_a: np.ndarray
    k_b: np.ndarray
    k_pa: np.ndarray
    k_pb: np.ndarray
    k_frame: np.ndarray
    k_full: np.ndarray
    k_trans: np.ndarray
    k_rots: np.ndarray
    rows: int
    tcp_body: int
    tcp_point: np.ndarray
    near_half_turn: float


def _arrays(t: KinematicsTable) -> Arrays:
    """The table as the compiled functions' argument."""
    return Arrays(t.nb, t.j_parent, t.j_child, t.j_forward, t.j_o, t.j_first, t.j_ntrans, t.j_trans, t.j_nrot,
                  t.j_rot, t.j_ball, t.c_carrier, t.c_axis, t.c_sign, t.c_body2, t.c_pivot, t.c_rot, t.moves,
                  t.k_a, t.k_b, t.k_pa, t.k_pb, t.k_frame, t.k_full, t.k_trans, t.k_rots, t.rows, t.tcp_body,
                  t.tcp_point,
                  frames.NEAR_HALF_TURN)  # read here: numba would freeze another module's constant in its cache


def evaluate(t: KinematicsTable, theta: np.ndarray, balls: np.ndarray, target: np.ndarray | None):
    """For a batch of states (``theta`` (P, m), ``balls`` (P, k, 3, 3)):
    placements ``R`` (P, nb + 1, 3, 3), ``t`` (P, nb + 1, 3) with the ground
    last; the closure residuals (P, e) and Jacobian (P, e, n), followed,
    with a TCP ``target`` (P, 6) (position, rotation vector), by the six
    rows of the inverse kinematics: the TCP's position error and rotation
    error (:func:`~pkmcli.model.kinematics.rotation_error`) and their
    Jacobian (``TreeKinematics.tcp``)."""
    tcp = target is not None
    goal = np.zeros((theta.shape[0], 6)) if target is None else np.ascontiguousarray(target, dtype=float)
    return _evaluate(np.ascontiguousarray(theta, dtype=float), np.ascontiguousarray(balls, dtype=float), tcp, goal,
                     _arrays(t))


def newton(t: KinematicsTable, theta, balls, target, start, iterations: int, tolerance: float, length: float,
           row_scale, col_scale, damping: float):
    """Newton's method on the inverse kinematic equations of each pose,
    the steps of ``BatchPoseSolver._newton`` (damped normal equations, up
    to four halvings of the step, the same convergence test; the step
    solved by Cholesky rather than LU, equal to round-off) but pose by pose
    in machine code. ``start``: the poses solved before (a BatchPose of
    the inverse kinematics, or evaluations with an ``index``: each pose's
    row) whose placements, scaled Jacobian and closure residuals are the
    first evaluation, the TCP rows taken against the new target
    (``BatchPoseSolver._warm``), or None; poses of one start share the
    factor of its first step. Returns theta,
    balls, which poses converged, and the last scaled evaluation (R, t
    with the ground appended, Js, rs)."""
    P = theta.shape[0]
    warm = start is not None
    if warm:
        R0, t0, J0, r0 = (np.ascontiguousarray(a, dtype=float) for a in (start.R, start.t, start.jacobian, start.closure))
        index = getattr(start, "index", None)
        source = np.arange(P) if index is None else np.asarray(index, dtype=np.int64)
        # poses of one start next to each other (a projection of its Jacobian as the key), so that they
        # share its first step's factor (the kernel compares the Jacobians themselves)
        key = (J0.reshape(len(J0), -1) @ np.sin(np.arange(J0[0].size) + 1.0))[source]
        order = np.argsort(key, kind="stable")
    else:
        R0, t0, J0, r0 = np.zeros((P, 0, 3, 3)), np.zeros((P, 0, 3)), np.zeros((P, 0, 0)), np.zeros((P, 0))
        source = order = np.arange(P)
    return _newton(np.array(theta, dtype=float), np.array(balls, dtype=float), np.ascontiguousarray(target, dtype=float),
                   warm, R0, t0, J0, r0, source, order, iterations, tolerance, length, np.asarray(row_scale, dtype=float),
                   np.asarray(col_scale, dtype=float), damping, t.u_theta, t.u_coords, t.b_index, t.b_col,
                   t.b_frame, _arrays(t))


def clearly_regular(Js: np.ndarray, gap: float) -> np.ndarray:
    """:func:`pkmcli.engine.certificates.clearly_regular`: (P,) the scaled Jacobians
    (P, e, n) are certainly of full column rank, by the bound
    ``λ_min ≥ 1 / trace(G⁻¹)`` on their Gram matrices scaled to unit
    diagonal, against ``gap`` times n."""
    return _clearly_regular(np.ascontiguousarray(Js, dtype=float), gap)


@njit(cache=True)
def _clearly_regular(Js, gap):
    P, e, n = Js.shape
    out = np.zeros(P, dtype=np.bool_)
    G, Li, s = np.empty((n, n)), np.empty((n, n)), np.empty(n)
    for p in range(P):
        out[p] = _regular(Js[p], e, gap, G, Li, s)
    return out


@njit(cache=True)
def _regular(J, e, gap, G, Li, s):
    """Whether the first ``e`` rows of J (·, n) are certainly of full
    column rank (see :func:`clearly_regular`); G, Li (n, n), s (n,) scratch."""
    _fill(G, 0.0)
    _add_rows(G, J, 0, e)
    return _certainly_regular(G, gap, Li, s, np.nan)


@njit(cache=True)
def _add_rows(G, J, start, stop):
    """G (n, n) += J[k]ᵀ J[k] for rows k in [start, stop), in order (one
    accumulation order wherever the same rows are added), skipping zeros:
    the whole square, whose fixed-length inner loop vectorises (the upper
    triangle alone would not)."""
    n = J.shape[1]
    for k in range(start, stop):
        for i in range(n):
            f = J[k, i]
            if f != 0.0:
                for j in range(n):
                    G[i, j] += f * J[k, j]


@njit(cache=True)
def _cholesky(G, s):
    """The Cholesky factor L of S G S, S = diag(s), G read from its upper
    triangle, into G's lower triangle and diagonal (in place); False at a
    pivot that is not positive (G is then left half factored)."""
    n = G.shape[0]
    for j in range(n):
        d = G[j, j] * s[j] * s[j]
        for q in range(j):
            d -= G[j, q] * G[j, q]
        if not d > 0.0:
            return False
        lj = np.sqrt(d)
        G[j, j] = lj
        for i in range(j + 1, n):
            acc = G[j, i] * s[i] * s[j]
            for q in range(j):
                acc -= G[i, q] * G[j, q]
            G[i, j] = acc / lj
    return True


@njit(cache=True)
def _certify(G, gap, Li, s):
    """:func:`clearly_regular` of the Gram matrix G, read from its upper
    triangle (its diagonal and lower triangle are overwritten)."""
    n = G.shape[0]
    for i in range(n):
        if not G[i, i] > 0.0:
            return False
        s[i] = 1.0 / np.sqrt(G[i, i])
    if not _cholesky(G, s):  # of the unit-diagonal G
        return False
    # trace(G⁻¹) = ‖L⁻¹‖²_F, column by column of L⁻¹
    trace = 0.0
    for c in range(n):
        for i in range(n):
            if i < c:
                Li[i, c] = 0.0
                continue
            acc = 1.0 if i == c else 0.0
            for q in range(c, i):
                acc -= G[i, q] * Li[q, c]
            Li[i, c] = acc / G[i, i]
            trace += Li[i, c] * Li[i, c]
    return 1.0 / trace > gap * n


@njit(cache=True)
def _certainly_regular(G, gap, Li, s, lowest):
    """:func:`_certify`'s verdict, mostly without L⁻¹: where ``lowest``,
    λ_min(G) if known (to within 64ε λ_max, the Gram condition's; else
    NaN), exceeds 2 gap n² max G_ii, λ_min(S G S) ≥ λ_min(G) / max G_ii
    (S G S the unit-diagonal G) puts trace((S G S)⁻¹) below half the
    bound's threshold; else where
    S G S − μ I (μ = 2 gap n²) has a Cholesky factor, λ_min(S G S) > μ
    does (half the work of the bound). Otherwise (or to within round-off
    of it) :func:`_certify` decides. G read from its upper triangle and
    left alone unless :func:`_certify` runs; Li (n, n) scratch."""
    n = G.shape[0]
    top = 0.0
    for i in range(n):
        if not G[i, i] > 0.0:
            return False
        s[i] = 1.0 / np.sqrt(G[i, i])
        top = max(top, G[i, i])
    mu = 2.0 * gap * n * n
    if lowest > mu * top:  # (not for NaN)
        return True
    for i in range(n):  # S (G − μ diag(G)) S = S G S − μ I
        Li[i, i] = G[i, i] * (1.0 - mu)
        for j in range(i + 1, n):
            Li[i, j] = G[i, j]
    if mu < 1.0 and _cholesky(Li, s):
        return True
    return _certify(G, gap, Li, s)


def clearly_definite(K: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """(P,) the symmetric matrices K (P, m, m) scaled to unit diagonal
    certainly have their smallest eigenvalue above ``threshold``: by the
    bound ``λ_min ≥ 1 / trace(K⁻¹)`` of :func:`clearly_regular` (False
    says only "not certain"); and, where certain, their inverses
    (P, m, m) from the same Cholesky factor (exactly symmetric; NaN
    elsewhere)."""
    return _clearly_definite(np.ascontiguousarray(K, dtype=float), threshold)


@njit(cache=True)
def _clearly_definite(K, threshold):
    P, m = K.shape[0], K.shape[1]
    out = np.zeros(P, dtype=np.bool_)
    inverse = np.full((P, m, m), np.nan)
    G, Li, s = np.empty((m, m)), np.empty((m, m)), np.empty(m)
    for p in range(P):
        _copy(G, K[p])
        out[p] = _certify(G, threshold / m, Li, s)
        if out[p]:  # K⁻¹ = S L⁻ᵀ L⁻¹ S, S = diag(s), L⁻¹ lower triangular
            for i in range(m):
                for j in range(i, m):
                    acc = 0.0
                    for k in range(j, m):
                        acc += Li[k, i] * Li[k, j]
                    inverse[p, i, j] = inverse[p, j, i] = s[i] * s[j] * acc
    return out, inverse


def gram_eigenvalues(J: np.ndarray) -> np.ndarray:
    """(P, n) ascending eigenvalues of the Gram matrices JᵀJ of a batch of
    Jacobians (P, e, n): Householder tridiagonalisation and the implicit QL
    method (as LAPACK's dsterf; accurate to ε·λ_max), pose by pose."""
    return _gram_eigenvalues(np.ascontiguousarray(J, dtype=float))


@njit(cache=True)
def _gram_eigenvalues(Js):
    P, e, n = Js.shape
    out = np.empty((P, n))
    A, d, off, v, w = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for p in range(P):
        _fill(A, 0.0)
        _add_rows(A, Js[p], 0, e)
        _eig(A, d, off, v, w)
        for i in range(n):
            out[p, i] = d[i]
    return out


@njit(cache=True)
def _eig(A, d, off, v, w):
    """Ascending eigenvalues into ``d`` of the symmetric A (both triangles,
    overwritten); off, v, w (n,) scratch."""
    _tridiagonal(A, d, off, v, w)
    _ql_eigenvalues(d, off)
    _sort(d)


@njit(cache=True)
def _sort(d):
    """Sort the few entries of ``d`` in place, ascending, NaN last (insertion
    sort: numba's sort has a fixed cost out of scale with a few entries)."""
    for i in range(1, d.size):
        x = d[i]
        j = i - 1
        while j >= 0 and (d[j] > x or (d[j] != d[j] and x == x)):
            d[j + 1] = d[j]
            j -= 1
        d[j + 1] = x


@njit(cache=True)
def _condition_of(d, null, limit):
    """The condition number from ascending Gram eigenvalues ``d`` without
    the ``null`` smallest (:func:`pkmcli.engine.certificates.condition`): NaN where it
    is not below ``limit`` (the Gram matrix would lose digits there: the
    caller takes an SVD, which also tells a singular Jacobian: infinite).
    (numba raises on a division by zero: a zero eigenvalue is checked.)"""
    if not d[null] > 0.0:
        return np.nan
    c = np.sqrt(d[d.size - 1] / d[null])
    return c if c < limit else np.nan  # (not c < limit: NaN too)


def finish(t: KinematicsTable, R, t_, Js, ok, q_near, row_scale, col_scale, task_rows, nulls: tuple[int, int], gap: float,
           limit: float):
    """``BatchPoseSolver._finish`` of inverse kinematic poses, pose by pose:
    from the last Newton evaluation (placements ``R``, ``t_`` with the
    ground appended, the scaled Jacobian ``Js`` (P, e, n)) the actuated
    values (P, na), unwrapped next to ``q_near``, the task (P, 6: TCP
    position and rotation vector of its body), whether the FK and IK
    Jacobians are both clearly regular (P,; only ``ok`` poses are
    certified, the others are False), and the kinematic condition (P,) of
    the ``ok`` poses, NaN elsewhere and where it needs an SVD (``exact``,
    (P,)). ``row_scale`` (na,) scales the actuated rows, ``col_scale``
    (n,) the coordinates; ``task_rows`` are the rows of Js of the task
    coordinates (the closures first); ``nulls`` the FK and IK null counts;
    ``gap`` REGULAR_GAP, ``limit`` GRAM_CONDITION."""
    act = (t.q_revolute, t.q_a, t.q_b, t.q_pa, t.q_pb, t.q_frame, t.q_ref)
    task_rows = np.asarray(task_rows, dtype=np.int64)
    tcp_task = task_rows[task_rows >= t.rows]
    free = np.ones(Js.shape[1], dtype=bool)
    free[:t.rows], free[tcp_task] = False, False
    others = np.flatnonzero(free)
    return _finish(np.ascontiguousarray(R, dtype=float), np.ascontiguousarray(t_, dtype=float),
                   np.ascontiguousarray(Js, dtype=float), np.ascontiguousarray(ok, dtype=np.bool_),
                   np.ascontiguousarray(q_near, dtype=float), np.asarray(row_scale, dtype=float),
                   np.asarray(col_scale, dtype=float), tcp_task, others, nulls[0], nulls[1], gap, limit,
                   _arrays(t), act)


@njit(cache=True)
def _finish(R, tt, Js, ok, q_near, row_scale, col_scale, tcp_task, others, null_fk, null_task, gap, limit, tb, act):
    rows, c_carrier, c_axis, c_sign, c_body2, c_pivot, c_rot, moves = tb.rows, tb.c_carrier, tb.c_axis, tb.c_sign, \
        tb.c_body2, tb.c_pivot, tb.c_rot, tb.moves
    tcp_body, tcp_point, near_half_turn = tb.tcp_body, tb.tcp_point, tb.near_half_turn
    P, n, na = R.shape[0], c_axis.shape[0], act[6].size
    q = np.empty((P, na))
    task = np.empty((P, 6))
    regular = np.zeros(P, dtype=np.bool_)
    condition = np.full(P, np.nan)
    exact = np.zeros(P, dtype=np.bool_)
    Jq = np.empty((na, n))
    om, v0, w3 = np.empty((n, 3)), np.empty((n, 3)), np.empty((8, 3))
    Gc, G, A, Li = np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    s, lam, off, v, w = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for p in range(P):
        Rp, tp, J = R[p], tt[p], Js[p]
        _twists(Rp, tp, om, v0, w3[0], w3[1], c_carrier, c_axis, c_sign, c_body2, c_pivot, c_rot)
        _actuated(Rp, tp, om, v0, q_near[p], moves, act, row_scale, col_scale, q[p], Jq, w3)
        _place(Rp, tp, tcp_body, tcp_point, w3[0])
        _log_rotation(Rp[tcp_body], w3[1], near_half_turn)
        for i in range(3):
            task[p, i] = w3[0, i]
            task[p, 3 + i] = w3[1, i]
        if not ok[p]:
            continue  # neither certified nor conditioned: left to the exact solver
        # the Gram matrices of the three systems share the closure rows
        # (added first, in order: the sums of each system's own rows)
        _fill(Gc, 0.0)
        _add_rows(Gc, J, 0, rows)
        _copy(G, Gc)
        _add_rows(G, Jq, 0, na)  # FK
        kc, lowest = 0.0, np.nan
        if n - null_fk >= 1:
            _copy(A, G)
            kc, lowest = _gram_condition(A, null_fk, limit, lam, off, v, w)
        regular[p] = _certainly_regular(G, gap, Li, s, lowest)
        _copy(G, Gc)
        for r in tcp_task:  # IK restricted to the task coordinates
            _add_rows(G, J, r, r + 1)
        lowest = np.nan
        if n - null_task >= 1:
            _copy(A, G)
            c2, lowest = _gram_condition(A, null_task, limit, lam, off, v, w)
            kc = c2 if c2 != c2 or c2 > kc else kc  # NaN stays NaN (numba's max would drop it)
        if regular[p]:
            for r in others:  # the whole IK: the free coordinates' rows weigh nothing (zeros, skipped;
                _add_rows(G, J, r, r + 1)  # other rows would only raise λ_min above the task's)
            regular[p] = _certainly_regular(G, gap, Li, s, lowest)
        if kc != kc:
            exact[p] = True
        else:
            condition[p] = kc
    return q, task, regular, condition, exact


@njit(cache=True)
def _actuated(Rp, tp, om, v0, q_near, moves, act, row_scale, col_scale, q, Jq, w3):
    """The actuated values ``q`` (na,), angles unwrapped next to ``q_near``,
    and the FK Jacobian's actuated rows ``Jq`` (na, n), scaled, at one
    pose's placements and twists; ``w3`` (8, 3) scratch."""
    q_revolute, q_a, q_b, q_pa, q_pb, q_frame, q_ref = act
    n = Jq.shape[1]
    u0, u1, u2, w1, xa, xb, d, va = w3[0], w3[1], w3[2], w3[3], w3[4], w3[5], w3[6], w3[7]
    two_pi = 2.0 * np.pi
    for k in range(q_ref.size):
        a_, b_ = q_a[k], q_b[k]
        _carried(Rp, a_, q_frame[k, 0], u0)  # the joint's axes carried by body a, world
        if q_revolute[k]:
            _carried(Rp, a_, q_frame[k, 1], u1)
            _carried(Rp, a_, q_frame[k, 2], u2)
            _carried(Rp, b_, q_frame[k, 1], w1)
            value = np.arctan2(u2[0] * w1[0] + u2[1] * w1[1] + u2[2] * w1[2],
                               u1[0] * w1[0] + u1[1] * w1[1] + u1[2] * w1[2]) + q_ref[k]
            value = value + two_pi * np.round((q_near[k] - value) / two_pi)
            for c in range(n):
                f = (1.0 if moves[c, b_] else 0.0) - (1.0 if moves[c, a_] else 0.0)
                Jq[k, c] = (om[c, 0] * u0[0] + om[c, 1] * u0[1] + om[c, 2] * u0[2]) * f
        else:
            _place(Rp, tp, a_, q_pa[k], xa)
            _place(Rp, tp, b_, q_pb[k], xb)
            for i in range(3):
                d[i] = xb[i] - xa[i]
            value = u0[0] * d[0] + u0[1] * d[1] + u0[2] * d[2] + q_ref[k]
            _projection_row(om, v0, moves, a_, b_, xa, xb, d, u0, va, u1, Jq[k])
        q[k] = value
        for c in range(n):
            Jq[k, c] *= row_scale[k] * col_scale[c]


@njit(cache=True)
def _gram_condition(A, null, limit, d, off, v, w):
    """:func:`_condition_of` the eigenvalues of the symmetric A (both
    triangles; overwritten), and its smallest eigenvalue (NaN with
    ``null`` > 0): from its two extreme eigenvalues alone where they are
    certain (:func:`_extremes`), else from all of them (QL); d, off, v, w
    (n,) scratch."""
    _tridiagonal(A, d, off, v, w)
    if null == 0:
        lo, hi = _extremes(d, off, v, w)
        if lo == lo:
            if not lo > 0.0:
                return np.nan, lo
            c = np.sqrt(hi / lo)
            return (c if c < limit else np.nan), lo
    _ql_eigenvalues(d, off)
    _sort(d)
    return _condition_of(d, null, limit), (d[0] if null == 0 else np.nan)


@njit(cache=True)
def _extremes(d, e, ds, b2):
    """λ_min, λ_max of the positive semi-definite tridiagonal matrix T
    (diagonal d, subdiagonal e[1:]; left alone), by :func:`_laguerre`
    from above and from 0, on T scaled by a power of two (exact; ``ds``,
    ``b2`` (n,) scratch); λ_min −inf where T has an eigenvalue at or below
    0 (a pivot at 0 that is not positive); NaN, NaN where not certain (the
    caller then takes every eigenvalue)."""
    n = d.size
    norm = 0.0
    for i in range(n):
        norm = max(norm, abs(d[i]), abs(e[i]))
    if not 0.0 < norm < 1e300:  # (NaN fails too)
        return np.nan, np.nan
    scale = math.ldexp(1.0, -math.frexp(norm)[1])  # entries below 1 in magnitude
    top = 0.0  # Gershgorin's bound of λ_max, a little above
    for i in range(n):
        ds[i] = d[i] * scale
        b2[i] = (e[i] * scale) ** 2
        top = max(top, ds[i] + abs(e[i]) * scale + (abs(e[i + 1]) * scale if i + 1 < n else 0.0))
    top += 2.0 ** -20
    eps = np.finfo(np.float64).eps
    hi = _laguerre(ds, b2, top, False, 64.0 * eps * top)
    if not hi > 0.0:
        return np.nan, np.nan
    lo = _laguerre(ds, b2, 0.0, True, 64.0 * eps * hi)
    return lo / scale, hi / scale


@njit(cache=True)
def _laguerre(d, b2, x, below, tol):
    """The eigenvalue of the tridiagonal matrix T (diagonal d, squared
    subdiagonal b2[1:]) next to x, with x below every eigenvalue (the
    smallest) or above them (the largest), by Laguerre's method on
    det(T − x I): for a polynomial with real roots each iterate stays on
    x's side of that eigenvalue and converges cubically; it is within
    n / |Σ 1/(x − λ_i)| of x, the bracket that must fall below ``tol``.
    The last step may land on the eigenvalue, or by round-off just across:
    then it must be within ``tol`` of it (counted at ``tol`` back). −inf
    where from below a pivot at x is not positive (T has an eigenvalue at
    or below x); NaN where not certain (no convergence)."""
    n = d.size
    side = 0 if below else n  # eigenvalues below x, by Sylvester's law of inertia
    for it in range(40):
        neg, g, h = _pivot_sums(d, b2, x)
        if neg != side:
            if it == 0:
                return -np.inf if below and neg > 0 else np.nan
            back = _pivot_sums(d, b2, x - tol if below else x + tol)[0]
            return x if back == side else np.nan
        root = np.sqrt(max((n - 1.0) * (n * h - g * g), 0.0))
        a = n / (g - root) if below else n / (g + root)
        if n / abs(g) <= tol:
            return x - a
        x = x - a
    return np.nan


@njit(cache=True)
def _pivot_sums(d, b2, x):
    """At x, for the tridiagonal matrix T (diagonal d, squared subdiagonal
    b2[1:]): the number of negative pivots of T − x I = L D Lᵀ (of
    eigenvalues below x), −1 at a zero pivot or an overflow; and
    g = Σ 1/(x − λ_i), h = Σ 1/(x − λ_i)², the first two log-derivatives of
    det(T − x I) = Π D_i, from the pivots' derivatives."""
    n = d.size
    D, D1, D2 = d[0] - x, -1.0, 0.0
    neg, g, h = 0, 0.0, 0.0
    r = 0.0
    for i in range(n):
        if i > 0:  # D_i = d_i − x − b²_i / D_{i−1}, and its first two derivatives
            f = b2[i] * r * r
            D2 = f * (D2 - 2.0 * r * D1 * D1)
            D1 = -1.0 + f * D1
            D = d[i] - x - b2[i] * r
        if D == 0.0:
            return -1, 0.0, 0.0
        r = 1.0 / D
        if D < 0.0:
            neg += 1
        u = D1 * r
        g += u
        h += u * u - D2 * r
    if not (abs(g) < 1e300 and abs(h) < 1e300):
        return -1, 0.0, 0.0
    return neg, g, h


@njit(cache=True)
def _hypot(a, b):
    """√(a² + b²), by the plain formula where it neither overflows nor
    underflows (np.hypot's scaling is needed only outside that range)."""
    m = max(abs(a), abs(b))
    if 1e-150 < m < 1e150:
        return np.sqrt(a * a + b * b)
    return np.hypot(a, b)


@njit(cache=True)
def _tridiagonal(a, d, e, v, w):
    """Householder reduction of the symmetric ``a`` (n, n; both triangles,
    overwritten) to tridiagonal form: diagonal ``d``, subdiagonal ``e[1:]``
    (``e[0]`` = 0); ``v``, ``w`` (n,) scratch. Column by column from the
    first, as LAPACK's dsytrd of the lower triangle (which
    ``numpy.linalg.eigvalsh`` runs; EISPACK's tred2, from the last, loses
    more of the smallest eigenvalue); each reflection updates the whole
    trailing square, row by row: contiguous row operations, which
    vectorise (one triangle's would not)."""
    n = d.size
    e[0] = 0.0
    for k in range(n - 1):
        o, m = k + 1, n - k - 1  # the column below the diagonal, a[k, o:] (a row: symmetric)
        d[k] = a[k, k]
        h = 0.0
        for i in range(m):
            v[i] = a[k, o + i]
            h += v[i] * v[i]
        scale = 1.0
        if not 1e-280 < h < 1e280:  # squares out of range (or none, or NaN): scaled first
            scale = 0.0
            for i in range(m):
                scale = max(scale, abs(v[i]))
            if not 0.0 < scale < np.inf:
                e[o] = v[0]
                continue
            h = 0.0
            for i in range(m):
                v[i] /= scale
                h += v[i] * v[i]
        if not h - v[0] * v[0] > 0.0:  # already tridiagonal in this column
            e[o] = v[0] * scale
            continue
        alpha = -np.sqrt(h) if v[0] >= 0.0 else np.sqrt(h)
        e[o] = alpha * scale
        v[0] -= alpha
        tau = -1.0 / (alpha * v[0])  # 2 / |v|², |v|² = −2 α v0
        for j in range(m):
            w[j] = 0.0
        for i in range(m):  # w = τ B v, B the trailing square, by its rows
            f = tau * v[i]
            for j in range(m):
                w[j] += f * a[o + i, o + j]
        K = 0.0
        for j in range(m):
            K += v[j] * w[j]
        K *= 0.5 * tau
        for j in range(m):
            w[j] -= K * v[j]
        for i in range(m):  # B ← H B H = B − v wᵀ − w vᵀ
            vi, wi = v[i], w[i]
            for j in range(m):
                a[o + i, o + j] -= vi * w[j] + wi * v[j]
    d[n - 1] = a[n - 1, n - 1]


@njit(cache=True)
def _ql_eigenvalues(d, e):
    """Eigenvalues (into ``d``, unordered) of the symmetric tridiagonal
    matrix of :func:`_tridiagonal` by the root-free implicit QL method of
    Pal, Walker and Kahan on the squared off-diagonals (LAPACK's dsterf,
    which ``numpy.linalg.eigvalsh`` runs: no square root per rotation),
    after scaling by a power of two (exact) so that the squares neither
    overflow nor underflow; a matrix that does not converge in 30n sweeps
    gets NaN (the caller then falls back to an SVD). (d, e are reversed
    first where that keeps more digits: :func:`_larger_end_last`.)"""
    n = d.size
    norm = 0.0
    for i in range(n):
        norm = max(norm, abs(d[i]), abs(e[i]))
    if norm == 0.0 or norm != norm or norm > 1e300:
        if norm != 0.0:
            for i in range(n):
                d[i] = np.nan
        return
    scale = math.ldexp(1.0, -math.frexp(norm)[1])  # norm · scale in [1/2, 1)
    _larger_end_last(d, e)
    for i in range(n):
        d[i] *= scale
    for i in range(1, n):
        e[i - 1] = (e[i] * scale) ** 2
    e[n - 1] = 0.0
    eps = np.finfo(np.float64).eps
    eps2 = eps * eps
    sweeps = 0
    l = 0
    while l < n:
        m = l
        while m < n - 1:
            if abs(e[m]) <= eps2 * abs(d[m] * d[m + 1]):
                break
            m += 1
        if m < n - 1:
            e[m] = 0.0
        if m == l:  # d[l] is an eigenvalue
            l += 1
            continue
        if m == l + 1:  # a 2 × 2 block
            d[l], d[l + 1] = _eig2(d[l], np.sqrt(e[l]), d[l + 1])
            e[l] = 0.0
            l += 2
            continue
        sweeps += 1
        if sweeps > 30 * n:
            for i in range(n):
                d[i] = np.nan
            return
        # the shift, from the leading 2 × 2 block
        p = d[l]
        rte = np.sqrt(e[l])
        sigma = (d[l + 1] - p) / (2.0 * rte)
        r = _hypot(sigma, 1.0)
        sigma = p - rte / (sigma + (r if sigma >= 0.0 else -r))
        c = 1.0
        s = 0.0
        gamma = d[m] - sigma
        p = gamma * gamma
        for i in range(m - 1, l - 1, -1):
            bb = e[i]
            r = p + bb
            if i != m - 1:
                e[i + 1] = s * r
            oldc = c
            c = p / r
            s = bb / r
            oldgam = gamma
            alpha = d[i]
            gamma = c * (alpha - sigma) - s * oldgam
            d[i + 1] = oldgam + (alpha - gamma)
            p = gamma * gamma / c if c != 0.0 else oldc * bb
        e[l] = s * p
        d[l] = sigma + gamma
    for i in range(n):
        d[i] /= scale


@njit(cache=True)
def _larger_end_last(d, e):
    """The tridiagonal matrix (d, e[1:]) reversed (the same eigenvalues)
    where its first diagonal entry is the larger in magnitude: the QL
    iteration deflates from the first and keeps the most digits with the
    larger entries last (LAPACK's dsterf turns to QR instead)."""
    n = d.size
    if abs(d[n - 1]) < abs(d[0]):
        for i in range(n // 2):
            d[i], d[n - 1 - i] = d[n - 1 - i], d[i]
        for i in range(1, (n + 1) // 2):  # e[i] joins i − 1 and i
            e[i], e[n - i] = e[n - i], e[i]


@njit(cache=True)
def _eig2(a, b, c):
    """The eigenvalues of [[a, b], [b, c]], larger in magnitude first
    (LAPACK's dlae2)."""
    sm = a + c
    adf = abs(a - c)
    ab = abs(b + b)
    acmx, acmn = (a, c) if abs(a) > abs(c) else (c, a)
    if adf > ab:
        rt = adf * np.sqrt(1.0 + (ab / adf) ** 2)
    elif adf < ab:
        rt = ab * np.sqrt(1.0 + (adf / ab) ** 2)
    else:
        rt = ab * np.sqrt(2.0)
    if sm == 0.0:
        return 0.5 * rt, -0.5 * rt
    rt1 = 0.5 * (sm - rt) if sm < 0.0 else 0.5 * (sm + rt)
    return rt1, (acmx / rt1) * acmn - (b / rt1) * b


def nearest(points: np.ndarray, among: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """(n,) for each of ``points`` (n, k) the index of the nearest of
    ``among`` (m, k) in the scaled maximum norm ``max |(a − b) · scale|``,
    the first on ties (as ``np.argmin``): the start of each pose's
    continuation."""
    return _nearest(np.ascontiguousarray(points, dtype=float), np.ascontiguousarray(among, dtype=float),
                    np.ascontiguousarray(scale, dtype=float))


@njit(cache=True)
def _nearest(points, among, scale):
    n, k = points.shape
    out = np.zeros(n, dtype=np.int64)
    for i in range(n):
        best = np.inf
        for j in range(among.shape[0]):
            d = 0.0
            for c in range(k):
                d = max(d, abs((points[i, c] - among[j, c]) * scale[c]))
            if d < best:
                best = d
                out[i] = j
    return out


@njit(cache=True)
def _scale(res, jac, row_scale, col_scale):
    for i in range(res.size):
        res[i] *= row_scale[i]
        for j in range(jac.shape[1]):
            jac[i, j] *= row_scale[i] * col_scale[j]


@njit(cache=True)
def _max_abs(a):
    """``np.abs(a).max(initial=0)``: NaN if any entry is NaN (numba's max
    would skip it, and a NaN residual would pass for converged)."""
    m = 0.0
    for x in a.ravel():
        if x != x:
            return np.nan
        m = max(m, abs(x))
    return m


@njit(cache=True)
def _lu_solve(A, b):
    """Solve A x = b in place (b becomes x) by Gaussian elimination with
    partial pivoting (LAPACK's gesv, as ``np.linalg.solve``); an exactly
    singular A gives NaN (numba would raise on the division by zero)."""
    n = b.size
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[piv, k]):
                piv = i
        if A[piv, k] == 0.0:
            for i in range(n):
                b[i] = np.nan
            return
        if piv != k:
            for j in range(n):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= A[k, j] * b[j]
        b[k] = acc / A[k, k]


@njit(cache=True)
def _normal_equations(J, r, G, step, damping, gram=True):
    """The damped normal equations of a Newton step: G = JᵀJ + (δ tr(JᵀJ)
    + 1e-300) I and step = −Jᵀ r, row by row of J skipping its zeros (the
    whole square: see :func:`_add_rows`); without ``gram`` only the step's
    right-hand side (G known)."""
    e, n = J.shape
    if gram:
        _fill(G, 0.0)
    _fill(step, 0.0)
    for k in range(e):
        for i in range(n):
            f = J[k, i]
            if f != 0.0:
                step[i] -= f * r[k]
                if gram:
                    for j in range(n):
                        G[i, j] += f * J[k, j]
    if gram:
        trace = 0.0
        for i in range(n):
            trace += G[i, i]
        for i in range(n):
            G[i, i] += damping * trace + 1e-300


@njit(cache=True)
def _spd_solve(G, b, diagonal, ones):
    """Solve G x = b in place (b becomes x) for the symmetric G of
    :func:`_normal_equations`, read from its upper triangle, by Cholesky:
    half the work of Gaussian elimination; should a pivot not be positive
    (G numerically singular), by :func:`_lu_solve` of the whole matrix.
    ``diagonal`` (n,) scratch, ``ones`` (n,) ones. Whether G now holds
    the Cholesky factor (for :func:`_substitute`)."""
    n = b.size
    for i in range(n):
        diagonal[i] = G[i, i]
    if not _cholesky(G, ones):
        for i in range(n):  # back to the whole matrix
            G[i, i] = diagonal[i]
            for k in range(i):
                G[i, k] = G[k, i]
        _lu_solve(G, b)
        return False
    _substitute(G, b)
    return True


@njit(cache=True)
def _substitute(L, b):
    """Solve L Lᵀ x = b in place, L the Cholesky factor in the lower
    triangle and diagonal of ``L`` (:func:`_cholesky` with unit scaling)."""
    n = b.size
    for i in range(n):  # L y = b
        acc = b[i]
        for q in range(i):
            acc -= L[i, q] * b[q]
        b[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):  # Lᵀ x = y
        acc = b[i]
        for q in range(i + 1, n):
            acc -= L[q, i] * b[q]
        b[i] = acc / L[i, i]


@njit(cache=True)
def _newton(theta, balls, target, warm, R0, t0, J0, r0, source, order, iterations, floor, L, row_scale, col_scale, damping,
            u_theta, u_coords, b_index, b_col, b_frame, tb):
    nb, rows, n = tb.nb, tb.rows, tb.c_axis.shape[0]
    P = theta.shape[0]
    e = rows + 6
    with_tcp = P >= 0  # True, typed as a plain bool: one compiled _eval_pose for both callers
    R = np.zeros((P, nb + 1, 3, 3))
    t = np.zeros((P, nb + 1, 3))
    Js = np.zeros((P, e, n))
    rs = np.zeros((P, e))
    converged = np.zeros(P, dtype=np.bool_)
    work = _work(n)
    Rt, tt, Jt, rt = np.zeros((nb + 1, 3, 3)), np.zeros((nb + 1, 3)), np.zeros((e, n)), np.zeros(e)
    th = np.empty(theta.shape[1])
    bt = np.empty((balls.shape[1], 3, 3))
    G, F = np.empty((n, n)), np.empty((n, n))
    step, diagonal, ones = np.empty(n), np.empty(n), np.ones(n)
    shared = -1  # the start (row of J0) whose first step F holds factored
    for p in order:
        if warm:
            _warm_start(source[p], R0, t0, J0, r0, target[p], row_scale, R[p], t[p], Js[p], rs[p], work, tb)
        else:
            _eval_pose(theta[p], balls[p], with_tcp, target[p], R[p], t[p], rs[p], Js[p], work, tb)
            _scale(rs[p], Js[p], row_scale, col_scale)
        norm = _max_abs(rs[p])
        tol = floor * (1.0 + _max_abs(t[p]) / L)
        done = norm < tol
        for it in range(iterations):
            if done:
                break
            if it == 0 and shared >= 0 and (source[p] == shared or _same(J0[source[p]], J0[shared])):
                _normal_equations(Js[p], rs[p], F, step, damping, False)
                _substitute(F, step)
            else:
                _normal_equations(Js[p], rs[p], G, step, damping)
                if _spd_solve(G, step, diagonal, ones) and it == 0 and warm:
                    _copy(F, G)
                    shared = source[p]
            for i in range(n):  # back to coordinates: translations · L
                step[i] *= col_scale[i]
            alpha = 1.0
            accepted = False
            for _try in range(4):
                _stepped(theta[p], balls[p], alpha, step, th, bt, u_theta, u_coords, b_index, b_col, b_frame, work)
                _eval_pose(th, bt, with_tcp, target[p], Rt, tt, rt, Jt, work, tb)
                _scale(rt, Jt, row_scale, col_scale)
                n2 = _max_abs(rt)
                if n2 < norm or n2 < tol:
                    _copy(theta[p], th)
                    _copy(balls[p], bt)
                    _copy(R[p], Rt)
                    _copy(t[p], tt)
                    _copy(Js[p], Jt)
                    _copy(rs[p], rt)
                    norm = n2
                    tol = floor * (1.0 + _max_abs(tt) / L)
                    done = norm < tol
                    accepted = True
                    break
                alpha *= 0.5
            if not accepted:
                break  # no descent: stuck, left to the exact solver
        converged[p] = done
    return theta, balls, converged, R, t, Js, rs


@njit(cache=True, inline='always')  # inlined: a call per pose and step
def _warm_start(p, R0, t0, J0, r0, target, row_scale, R, t, Js, rs, work, tb):
    """A pose's first Newton evaluation from row p of the starts
    (``BatchPoseSolver._warm``): their placements (the ground appended),
    scaled Jacobian and closure residuals, and the TCP rows against the
    pose's ``target``."""
    nb, rows, tcp_body, tcp_point, near_half_turn = tb.nb, tb.rows, tb.tcp_body, tb.tcp_point, tb.near_half_turn
    for k in range(nb + 1):
        for i in range(3):
            t[k, i] = t0[p, k, i] if k < nb else 0.0
            for j in range(3):
                R[k, i, j] = R0[p, k, i, j] if k < nb else (1.0 if i == j else 0.0)
    _copy(Js, J0[p])
    for i in range(rows):
        rs[i] = r0[p, i]
    _tcp_error(R, t, target, rs, rows, tcp_body, tcp_point, near_half_turn, work[13], work[14], work[15],
               work[16])
    for i in range(rows, rs.size):
        rs[i] *= row_scale[i]


@njit(cache=True, inline='always')  # inlined: a call per pose and step
def _stepped(theta, balls, alpha, step, th, bt, u_theta, u_coords, b_index, b_col, b_frame, work):
    """The state ``th``, ``bt`` after ``alpha`` times the coordinate
    increments ``step`` from ``theta``, ``balls`` (``TreeKinematics.update``)."""
    phi, E = work[6], work[14]
    _copy(th, theta)
    for k in range(u_theta.size):
        th[u_theta[k]] += alpha * step[u_coords[k]]
    _copy(bt, balls)
    for q in range(b_index.size):
        for j in range(3):
            phi[j] = 0.0
            for i in range(3):
                phi[j] += alpha * step[b_col[q] + i] * b_frame[q, i, j]
        _exp_rotation(phi, E)
        b = b_index[q]
        for i in range(3):
            for j in range(3):
                bt[b, i, j] = E[i, 0] * balls[b, 0, j] + E[i, 1] * balls[b, 1, j] + E[i, 2] * balls[b, 2, j]


@njit(cache=True)
def _same(a, b):
    """Whether two arrays of one shape hold the same numbers."""
    fa, fb = a.reshape(a.size), b.reshape(b.size)
    for i in range(fa.size):
        if fa[i] != fb[i]:
            return False
    return True


@njit(cache=True)
def _fill(a, value):
    """``a[...] = value`` for a contiguous array (numba compiles slice
    assignment slowly)."""
    flat = a.reshape(a.size)
    for i in range(flat.size):
        flat[i] = value


@njit(cache=True)
def _copy(dst, src):
    """``dst[...] = src`` for contiguous arrays of one shape."""
    d, s = dst.reshape(dst.size), src.reshape(src.size)
    for i in range(d.size):
        d[i] = s[i]


@njit(cache=True)
def _rotation_matrix(out, x, y, z, s, c):
    """``I + s K + c K²`` into ``out``, K the cross-product matrix of
    (x, y, z), K² = (x, y, z)(x, y, z)ᵀ − |(x, y, z)|² I."""
    out[0, 0] = 1.0 - c * (y * y + z * z)
    out[1, 1] = 1.0 - c * (x * x + z * z)
    out[2, 2] = 1.0 - c * (x * x + y * y)
    out[0, 1] = -s * z + c * x * y
    out[1, 0] = s * z + c * x * y
    out[0, 2] = s * y + c * x * z
    out[2, 0] = -s * y + c * x * z
    out[1, 2] = -s * x + c * y * z
    out[2, 1] = s * x + c * y * z


@njit(cache=True)
def _rodrigues(out, axis, angle):
    """Rotation (3, 3) of ``angle`` about unit ``axis``: I + sin K + (1 − cos) K²."""
    _rotation_matrix(out, axis[0], axis[1], axis[2], np.sin(angle), 1.0 - np.cos(angle))


@njit(cache=True)
def _exp_rotation(phi, out):
    """:func:`pkmcli.fem.frames.exp_rotation` of one rotation vector."""
    a = np.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    if a < 1e-8:
        s, c = 1.0 - a * a / 6.0, 0.5 - a * a / 24.0
    else:
        s, c = np.sin(a) / a, (1.0 - np.cos(a)) / (a * a)
    _rotation_matrix(out, phi[0], phi[1], phi[2], s, c)


@njit(cache=True)
def _log_rotation(R, out, near_half_turn):
    """:func:`pkmcli.fem.frames.log_rotation` of one rotation matrix
    (``near_half_turn``: its NEAR_HALF_TURN)."""
    c = (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0
    v0, v1, v2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    s = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2) / 2.0
    a = np.arctan2(s, c)
    # (s = 0 at a = π exactly: the half-turn branch below gives the vector)
    f = 0.5 + a * a / 12.0 if a < 1e-8 else (a / (2.0 * s) if s > 0.0 else 0.0)
    out[0], out[1], out[2] = f * v0, f * v1, f * v2
    if np.pi - a < near_half_turn:
        i = 0
        for k in range(1, 3):
            if R[k, k] > R[i, i]:  # the largest diagonal of (R + Rᵀ)/2 − c I
                i = k
        d = R[i, i] - c
        r = 1.0 / np.sqrt(max(d, 1e-300))
        k0 = (0.5 * (R[0, i] + R[i, 0]) - (c if i == 0 else 0.0)) * r
        k1 = (0.5 * (R[1, i] + R[i, 1]) - (c if i == 1 else 0.0)) * r
        k2 = (0.5 * (R[2, i] + R[i, 2]) - (c if i == 2 else 0.0)) * r
        nk = max(np.sqrt(k0 * k0 + k1 * k1 + k2 * k2), 1e-300)
        k0, k1, k2 = k0 / nk, k1 / nk, k2 / nk
        if k0 * v0 + k1 * v1 + k2 * v2 < 0:
            k0, k1, k2 = -k0, -k1, -k2
        out[0], out[1], out[2] = a * k0, a * k1, a * k2


@njit(cache=True)
def _place(R, t, body, p, out):
    for i in range(3):
        out[i] = R[body, i, 0] * p[0] + R[body, i, 1] * p[1] + R[body, i, 2] * p[2] + t[body, i]


@njit(cache=True)
def _velocity(om, v0, moves, c, body, x, out):
    """How point ``x`` of ``body`` moves with coordinate ``c``: v0 + ω × x."""
    if moves[c, body]:
        out[0] = v0[c, 0] + om[c, 1] * x[2] - om[c, 2] * x[1]
        out[1] = v0[c, 1] + om[c, 2] * x[0] - om[c, 0] * x[2]
        out[2] = v0[c, 2] + om[c, 0] * x[1] - om[c, 1] * x[0]
    else:
        out[0] = out[1] = out[2] = 0.0


@njit(cache=True)
def _carried(Rp_, body, axis, out):
    """``out = R_body · axis``: a body-fixed direction in world axes."""
    for i in range(3):
        out[i] = Rp_[body, i, 0] * axis[0] + Rp_[body, i, 1] * axis[1] + Rp_[body, i, 2] * axis[2]


@njit(cache=True)
def _projection_row(om, v0, moves, a_, b_, xa, xb, d, u, va, vb, out):
    """The Jacobian row (n,) into ``out`` of ``u · d``, d = xb − xa from
    point xa of body a to point xb of body b, u carried by body a: the
    projection of a held translation or a prismatic joint's value."""
    for c in range(om.shape[0]):
        _velocity(om, v0, moves, c, a_, xa, va)
        _velocity(om, v0, moves, c, b_, xb, vb)
        acc = 0.0
        for i in range(3):
            acc += u[i] * (vb[i] - va[i])
        if moves[c, a_]:  # d · (ω × u)
            acc += d[0] * (om[c, 1] * u[2] - om[c, 2] * u[1]) + d[1] * (om[c, 2] * u[0] - om[c, 0] * u[2]) \
                + d[2] * (om[c, 0] * u[1] - om[c, 1] * u[0])
        out[c] = acc


@njit(cache=True)
def _work(n):
    """Scratch arrays of :func:`_eval_pose`."""
    return (np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty((n, 3)), np.empty((n, 3)),
            np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3),
            np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3))


@njit(cache=True)
def _evaluate(theta, balls, with_tcp, target, tb):
    nb, rows, n = tb.nb, tb.rows, tb.c_axis.shape[0]
    P = theta.shape[0]
    e = rows + (6 if with_tcp else 0)
    R = np.zeros((P, nb + 1, 3, 3))
    t = np.zeros((P, nb + 1, 3))
    res = np.zeros((P, e))
    jac = np.zeros((P, e, n))
    work = _work(n)
    for p in range(P):
        _eval_pose(theta[p], balls[p], with_tcp, target[p], R[p], t[p], res[p], jac[p], work, tb)
    return R, t, res, jac


@njit(cache=True)
def _eval_pose(theta, balls, with_tcp, target, Rp_, tp_, res, jac, work, tb):
    """One pose of :func:`evaluate` into ``Rp_`` (nb + 1, 3, 3), ``tp_``,
    ``res`` (e,), ``jac`` (e, n). (Four functions, each compiled on its
    own: one large function takes numba much longer to compile.)"""
    (nb, j_parent, j_child, j_forward, j_o, j_first, j_ntrans, j_trans, j_nrot, j_rot, j_ball,
     c_carrier, c_axis, c_sign, c_body2, c_pivot, c_rot, moves,
     k_a, k_b, k_pa, k_pb, k_frame, k_full, k_trans, k_rots, rows, tcp_body, tcp_point, near_half_turn) = tb
    Rr, R2, tmp, cvec, om, v0, xa, xb, d, u, w, va, vb, x_tcp, R_err, E, rv = work
    _placements(theta, balls, Rp_, tp_, Rr, R2, tmp, cvec, nb, j_parent, j_child, j_forward, j_o, j_first, j_ntrans,
                j_trans, j_nrot, j_rot, j_ball)
    _twists(Rp_, tp_, om, v0, va, vb, c_carrier, c_axis, c_sign, c_body2, c_pivot, c_rot)
    _closures(Rp_, tp_, om, v0, res, jac, xa, xb, d, u, w, va, vb, moves, k_a, k_b, k_pa, k_pb, k_frame, k_full,
              k_trans, k_rots)
    if with_tcp:
        _tcp_rows(Rp_, tp_, om, v0, target, res, jac, x_tcp, R_err, E, rv, va, moves, rows, tcp_body, tcp_point,
                  near_half_turn)


@njit(cache=True)
def _placements(theta, balls, Rp_, tp_, Rr, R2, tmp, cvec, nb, j_parent, j_child, j_forward, j_o, j_first, j_ntrans,
                j_trans, j_nrot, j_rot, j_ball):
    """Body placements along the spanning tree, the ground (index nb) first."""
    for i in range(3):
        tp_[nb, i] = 0.0
        for j in range(3):
            Rp_[nb, i, j] = 1.0 if i == j else 0.0
    # placements along the tree: x ↦ Rr (x − o) + o + s relative to the parent
    for k in range(j_parent.size):
        col = j_first[k] + j_ntrans[k]
        if j_ball[k] >= 0:
            b = j_ball[k]
            for i in range(3):
                for j in range(3):
                    Rr[i, j] = balls[b, i, j]
        elif j_nrot[k] == 0:
            for i in range(3):
                for j in range(3):
                    Rr[i, j] = 1.0 if i == j else 0.0
        else:
            _rodrigues(Rr, j_rot[k, 0], theta[col])
            if j_nrot[k] == 2:
                _rodrigues(R2, j_rot[k, 1], theta[col + 1])
                for i in range(3):
                    for j in range(3):
                        tmp[i, j] = Rr[i, 0] * R2[0, j] + Rr[i, 1] * R2[1, j] + Rr[i, 2] * R2[2, j]
                for i in range(3):
                    for j in range(3):
                        Rr[i, j] = tmp[i, j]
        o = j_o[k]
        for i in range(3):
            cvec[i] = o[i] - (Rr[i, 0] * o[0] + Rr[i, 1] * o[1] + Rr[i, 2] * o[2])
            for m in range(j_ntrans[k]):
                cvec[i] += theta[j_first[k] + m] * j_trans[k, m, i]
        a_, c_ = j_parent[k], j_child[k]
        if j_forward[k]:
            for i in range(3):
                for j in range(3):
                    Rp_[c_, i, j] = Rp_[a_, i, 0] * Rr[0, j] + Rp_[a_, i, 1] * Rr[1, j] + Rp_[a_, i, 2] * Rr[2, j]
                tp_[c_, i] = Rp_[a_, i, 0] * cvec[0] + Rp_[a_, i, 1] * cvec[1] + Rp_[a_, i, 2] * cvec[2] + tp_[a_, i]
        else:
            for i in range(3):
                for j in range(3):
                    Rp_[c_, i, j] = Rp_[a_, i, 0] * Rr[j, 0] + Rp_[a_, i, 1] * Rr[j, 1] + Rp_[a_, i, 2] * Rr[j, 2]
            for i in range(3):
                tp_[c_, i] = tp_[a_, i] - (Rp_[c_, i, 0] * cvec[0] + Rp_[c_, i, 1] * cvec[1] + Rp_[c_, i, 2] * cvec[2])


@njit(cache=True)
def _twists(Rp_, tp_, om, v0, va, vb, c_carrier, c_axis, c_sign, c_body2, c_pivot, c_rot):
    """World twists (ω, v0 at the origin) of the coordinates."""
    n = c_axis.shape[0]
    # twists of the coordinates
    for c in range(n):
        cb, b2 = c_carrier[c], c_body2[c]
        for i in range(3):
            va[i] = c_sign[c] * (Rp_[cb, i, 0] * c_axis[c, 0] + Rp_[cb, i, 1] * c_axis[c, 1] + Rp_[cb, i, 2] * c_axis[c, 2])
        if c_rot[c]:
            _place(Rp_, tp_, b2, c_pivot[c], vb)
            for i in range(3):
                om[c, i] = va[i]
            v0[c, 0] = vb[1] * va[2] - vb[2] * va[1]
            v0[c, 1] = vb[2] * va[0] - vb[0] * va[2]
            v0[c, 2] = vb[0] * va[1] - vb[1] * va[0]
        else:
            for i in range(3):
                om[c, i] = 0.0
                v0[c, i] = va[i]


@njit(cache=True)
def _closures(Rp_, tp_, om, v0, res, jac, xa, xb, d, u, w, va, vb, moves, k_a, k_b, k_pa, k_pb, k_frame, k_full,
              k_trans, k_rots):
    """Residuals and Jacobian rows of the loop-closing joints."""
    n = om.shape[0]
    # closing joints
    for q in range(k_a.size):
        a_, b_ = k_a[q], k_b[q]
        _place(Rp_, tp_, a_, k_pa[q], xa)
        _place(Rp_, tp_, b_, k_pb[q], xb)
        for i in range(3):
            d[i] = xb[i] - xa[i]
        r0 = k_full[q]
        if r0 >= 0:
            for i in range(3):
                res[r0 + i] = d[i]
            for c in range(n):
                _velocity(om, v0, moves, c, a_, xa, va)
                _velocity(om, v0, moves, c, b_, xb, vb)
                for i in range(3):
                    jac[r0 + i, c] = vb[i] - va[i]
        for mi in range(3):
            row, m = k_trans[q, mi, 0], k_trans[q, mi, 1]
            if row < 0:
                break
            _carried(Rp_, a_, k_frame[q, m], u)  # axis m carried by body a
            res[row] = u[0] * d[0] + u[1] * d[1] + u[2] * d[2]
            _projection_row(om, v0, moves, a_, b_, xa, xb, d, u, va, vb, jac[row])
        for ri in range(3):
            row, ia, jb = k_rots[q, ri, 0], k_rots[q, ri, 1], k_rots[q, ri, 2]
            if row < 0:
                break
            _carried(Rp_, a_, k_frame[q, ia], u)
            _carried(Rp_, b_, k_frame[q, jb], w)
            res[row] = u[0] * w[0] + u[1] * w[1] + u[2] * w[2]
            xa[0] = u[1] * w[2] - u[2] * w[1]  # u × w (xa is free again)
            xa[1] = u[2] * w[0] - u[0] * w[2]
            xa[2] = u[0] * w[1] - u[1] * w[0]
            for c in range(n):
                f = (1.0 if moves[c, a_] else 0.0) - (1.0 if moves[c, b_] else 0.0)
                jac[row, c] = f * (xa[0] * om[c, 0] + xa[1] * om[c, 1] + xa[2] * om[c, 2])
            _place(Rp_, tp_, a_, k_pa[q], xa)


@njit(cache=True)
def _tcp_rows(Rp_, tp_, om, v0, target, res, jac, x_tcp, R_err, E, rv, va, moves, rows, tcp_body, tcp_point,
              near_half_turn):
    """The six inverse kinematic rows after the closures: TCP position and
    rotation errors against ``target`` and their Jacobian."""
    n = om.shape[0]
    _tcp_error(Rp_, tp_, target, res, rows, tcp_body, tcp_point, near_half_turn, x_tcp, R_err, E, rv)
    for c in range(n):
        _velocity(om, v0, moves, c, tcp_body, x_tcp, va)
        f = 1.0 if moves[c, tcp_body] else 0.0
        for i in range(3):
            jac[rows + i, c] = va[i]
            jac[rows + 3 + i, c] = f * om[c, i]


@njit(cache=True)
def _tcp_error(Rp_, tp_, target, res, rows, tcp_body, tcp_point, near_half_turn, x_tcp, R_err, E, rv):
    """``res[rows:rows + 6]``: the TCP's position error and rotation error
    log(R_b exp(target)ᵀ) against ``target``; ``x_tcp`` its position."""
    _place(Rp_, tp_, tcp_body, tcp_point, x_tcp)
    for i in range(3):
        res[rows + i] = x_tcp[i] - target[i]
        rv[i] = target[3 + i]
    _exp_rotation(rv, E)
    for i in range(3):
        for j in range(3):
            R_err[i, j] = Rp_[tcp_body, i, 0] * E[j, 0] + Rp_[tcp_body, i, 1] * E[j, 1] + Rp_[tcp_body, i, 2] * E[j, 2]
    _log_rotation(R_err, rv, near_half_turn)
    for i in range(3):
        res[rows + 3 + i] = rv[i]


def compiled_functions(newton: bool, task: bool) -> list:
    """The compiled functions the batched engine runs (for checks of
    numba's cache): the stiffness's certificate always; with the compiled
    inverse kinematics (``newton``) the nearest-start search, and for task
    coordinates (``task``) Newton's rounds and their end, else (forward
    kinematics: NumPy Newton) the regularity certificate and the
    condition's eigenvalues."""
    out: list = [_clearly_definite]
    if newton:
        out.append(_nearest)
        out += [_newton, _finish] if task else [_clearly_regular, _gram_eigenvalues]
    return out
