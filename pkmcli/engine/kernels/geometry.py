"""The numbers of :class:`~pkmcli.model.compile.GeometryMap` -- node
positions, beam and joint frames at given body placements -- compiled to
machine code (numba), pose by pose, for the compiled robot.

Frames follow :mod:`pkmcli.fem.frames` step for step (the same unit
vectors, hints and orthogonalisation); where the NumPy code would raise
(a zero or parallel direction), the pose is marked and left to the exact
path. The NumPy map is the reference, tested equal to round-off.

Self-contained, as every kernel module: see :mod:`pkmcli.engine.kernels.kinematics`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pkmcli.fem import frames


def geometry(gm, R: np.ndarray, t: np.ndarray):
    """Positions (P, n, 3), beam frames (P, beams, 3, 3), relation frames
    (P, relations, 3, 3), spring frames (P, springs, 3, 3) of placements
    ``R`` (P, nb, 3, 3), ``t`` (P, nb, 3) by GeometryMap ``gm``, and which
    poses (P,) have them (no degenerate direction)."""
    jf, j1, j2, ju = gm.joints
    sf, s1, s2, su = gm.springs
    return _geometry(np.ascontiguousarray(R, dtype=float), np.ascontiguousarray(t, dtype=float),
                     gm.node_body, np.ascontiguousarray(gm.p0, dtype=float), gm.beam_body, gm.beam_d0, gm.beam_z0,
                     gm.n_rigid, np.ascontiguousarray(jf, dtype=float), j1, j2, ju,
                     np.ascontiguousarray(sf, dtype=float), s1, s2, su,
                     # read here: numba would freeze another module's constants in its cache
                     frames.UNIT_TOL, frames.PARALLEL_TOL)


@njit(cache=True)
def _norm(v):
    return np.sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2])


@njit(cache=True)
def _unit(v, out, unit_tol):
    """:func:`pkmcli.fem.frames.unit` of one vector into ``out``; False
    for a zero or non-finite one."""
    big = max(abs(v[0]), abs(v[1]), abs(v[2]))
    if not (np.isfinite(big) and big >= 1e-300):
        return False
    a0, a1, a2 = v[0], v[1], v[2]
    if big > 1e150:  # the norm would overflow: scale first
        a0, a1, a2 = a0 / big, a1 / big, a2 / big
    n = np.sqrt((a0 * a0 + a1 * a1) + a2 * a2)
    if abs(n - 1.0) <= unit_tol:
        out[0], out[1], out[2] = a0, a1, a2
    else:
        out[0], out[1], out[2] = a0 / n, a1 / n, a2 / n
    return True


@njit(cache=True)
def _scaled_down(v, out):
    """``v`` over its largest component where its norm would overflow
    (as :mod:`pkmcli.fem.frames` scales hints), else ``v``; in place allowed."""
    big = max(abs(v[0]), abs(v[1]), abs(v[2]))
    if big > 1e150 and np.isfinite(big):
        out[0], out[1], out[2] = v[0] / big, v[1] / big, v[2] / big
    else:
        out[0], out[1], out[2] = v[0], v[1], v[2]


@njit(cache=True)
def _cross(a, b, out):
    """``out = a × b``."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _frame_from_x(x, hint, has_hint, out, ez, h, unit_tol, parallel_tol):
    """:func:`pkmcli.fem.frames.frame_from_x` into ``out`` (rows x, y, z);
    False where it would raise."""
    ex = out[0]
    if not _unit(x, ex, unit_tol):
        return False
    if has_hint:
        h[0], h[1], h[2] = hint[0], hint[1], hint[2]
    else:  # the world axis least aligned with x
        k = 0
        for i in range(1, 3):
            if abs(ex[i]) < abs(ex[k]):
                k = i
        h[0] = h[1] = h[2] = 0.0
        h[k] = 1.0
    _scaled_down(h, h)
    h_norm = _norm(h)
    if h_norm == 0.0:
        return False
    d = (ex[0] * h[0] + ex[1] * h[1]) + ex[2] * h[2]
    for i in range(3):
        ez[i] = h[i] - ex[i] * d
    if _norm(ez) <= parallel_tol * h_norm:
        return False
    if not _unit(ez, out[2], unit_tol):
        return False
    _cross(out[2], ex, out[1])
    return True


@njit(cache=True)
def _frame_from_xy(x, y, out, ey, yy, unit_tol, parallel_tol):
    """:func:`pkmcli.fem.frames.frame_from_xy` into ``out``; False where it
    would raise."""
    ex = out[0]
    if not _unit(x, ex, unit_tol):
        return False
    _scaled_down(y, yy)
    along = (ex[0] * yy[0] + ex[1] * yy[1]) + ex[2] * yy[2]
    ny = _norm(yy)
    if abs(along) <= unit_tol * ny:
        for i in range(3):
            ey[i] = yy[i]
    else:
        for i in range(3):
            ey[i] = yy[i] - ex[i] * along
    if _norm(ey) <= parallel_tol * ny:
        return False
    if not _unit(ey, out[1], unit_tol):
        return False
    _cross(ex, out[1], out[2])
    return True


@njit(cache=True)
def _joint_frames(out, file_frames, b1, b2, universal, Rp, nb, a, b, y, unit_tol, parallel_tol):
    """joint_frames of :mod:`pkmcli.model.compile` for one pose into
    ``out`` (k, 3, 3); False where a universal joint's cross degenerates."""
    for k in range(file_frames.shape[0]):
        r1 = Rp[b1[k]] if b1[k] >= 0 else Rp[nb]
        for i in range(3):
            for j in range(3):
                out[k, i, j] = (file_frames[k, i, 0] * r1[j, 0] + file_frames[k, i, 1] * r1[j, 1]
                                + file_frames[k, i, 2] * r1[j, 2])
        if universal[k]:
            r2 = Rp[b2[k]] if b2[k] >= 0 else Rp[nb]
            for i in range(3):
                y[i] = r2[i, 0] * file_frames[k, 1, 0] + r2[i, 1] * file_frames[k, 1, 1] + r2[i, 2] * file_frames[k, 1, 2]
                a[i] = out[k, 0, i]
            if not _frame_from_xy(a, y, out[k], b, np.empty(3), unit_tol, parallel_tol):
                return False
    return True


@njit(cache=True)
def _geometry(R, t, node_body, p0, beam_body, beam_d0, beam_z0, n_rigid, jf, j1, j2, ju, sf, s1, s2, su,
              unit_tol, parallel_tol):
    P, nb = R.shape[0], R.shape[1]
    n, nbeam, nj, ns = node_body.size, beam_body.size, jf.shape[0], sf.shape[0]
    pos = np.empty((P, n, 3))
    beams = np.zeros((P, nbeam, 3, 3))  # zeros, not garbage, where a pose is not placed
    rel = np.zeros((P, n_rigid + nj, 3, 3))
    springs = np.zeros((P, ns, 3, 3))
    ok = np.ones(P, dtype=np.bool_)
    Rp = np.empty((nb + 1, 3, 3))
    tp = np.empty((nb + 1, 3))
    x = np.empty(3)
    z = np.empty(3)
    ez = np.empty(3)
    h = np.empty(3)
    a = np.empty(3)
    b = np.empty(3)
    y = np.empty(3)
    for p in range(P):
        for k in range(nb):
            for i in range(3):
                tp[k, i] = t[p, k, i]
                for j in range(3):
                    Rp[k, i, j] = R[p, k, i, j]
        for i in range(3):  # index nb: the ground
            tp[nb, i] = 0.0
            for j in range(3):
                Rp[nb, i, j] = 1.0 if i == j else 0.0
        for v in range(n):
            k = node_body[v] if node_body[v] >= 0 else nb
            for i in range(3):
                pos[p, v, i] = (Rp[k, i, 0] * p0[v, 0] + Rp[k, i, 1] * p0[v, 1] + Rp[k, i, 2] * p0[v, 2]) + tp[k, i]
        for e in range(nbeam):
            k = beam_body[e] if beam_body[e] >= 0 else nb
            hint = not np.isnan(beam_z0[e, 0])
            for i in range(3):
                x[i] = Rp[k, i, 0] * beam_d0[e, 0] + Rp[k, i, 1] * beam_d0[e, 1] + Rp[k, i, 2] * beam_d0[e, 2]
                z[i] = Rp[k, i, 0] * beam_z0[e, 0] + Rp[k, i, 1] * beam_z0[e, 1] + Rp[k, i, 2] * beam_z0[e, 2]
            if not _frame_from_x(x, z, hint, beams[p, e], ez, h, unit_tol, parallel_tol):
                ok[p] = False
        for r in range(n_rigid):
            for i in range(3):
                rel[p, r, i, i] = 1.0
        if not _joint_frames(rel[p, n_rigid:], jf, j1, j2, ju, Rp, nb, a, b, y, unit_tol, parallel_tol):
            ok[p] = False
        if not _joint_frames(springs[p], sf, s1, s2, su, Rp, nb, a, b, y, unit_tol, parallel_tol):
            ok[p] = False
    return pos, beams, rel, springs, ok


#: The compiled functions a caller runs (for checks of numba's cache).
KERNELS = (_geometry,)
