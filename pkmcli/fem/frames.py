"""Orthonormal frames of beams and joints.

A frame is a (3, 3) rotation matrix whose *rows* are the frame's unit axes
expressed in world coordinates, so that ``R @ v_world`` gives the components
of ``v_world`` in the frame.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike

PARALLEL_TOL = 1e-9
#: Lengths within this of 1 are unit already; dot products below it (times
#: the length) orthogonal already.
UNIT_TOL = 4 * np.finfo(float).eps


def unit(v: ArrayLike) -> np.ndarray:
    """Vectors ``v`` (..., 3) scaled to unit length; raises ValueError for
    any of length ~0."""
    v = np.asarray(v, dtype=float)
    big = np.abs(v).max(axis=-1, keepdims=True)
    if not np.all(np.isfinite(big)) or np.any(big < 1e-300):
        raise ValueError("zero-length direction")
    if np.any(big > 1e150):  # the norm would overflow: scale first
        v = v / big
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    # a vector already of unit length to round-off is kept as it is, so that
    # unit(unit(v)) == unit(v) exactly (a written frame reads back the same)
    return np.where(np.abs(n - 1.0) <= UNIT_TOL, v, v / n)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1, keepdims=True)


def frame_from_x(x: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
    """Frames (..., 3, 3) with rows ``[x, y, z]`` whose first axis is
    ``unit(x)``.

    Parameters
    ----------
    x : (..., 3) direction of the frame's x axis (any length but zero).
    hint : (..., 3) optional direction of the frame's z axis; its component
        along x is removed. Without it, z is taken as the world axis least
        aligned with x, made orthogonal, which is deterministic.

    Raises
    ------
    ValueError
        If ``hint`` is parallel to ``x``.
    """
    ex = unit(x)
    if hint is None:
        hint = np.eye(3)[np.argmin(np.abs(ex), axis=-1)]
    h = np.broadcast_to(np.asarray(hint, dtype=float), ex.shape)
    big = np.abs(h).max(axis=-1, keepdims=True)
    h = h / np.where((big > 1e150) & np.isfinite(big), big, 1.0)  # its norm must not overflow
    h_norm = np.linalg.norm(h, axis=-1, keepdims=True)
    if np.any(h_norm == 0.0):
        raise ValueError("zero-length orientation vector")
    ez = h - ex * _dot(ex, h)
    if np.any(np.linalg.norm(ez, axis=-1, keepdims=True) <= PARALLEL_TOL * h_norm):
        raise ValueError("orientation vector is parallel to the axis")
    ez = unit(ez)
    ey = cross(ez, ex)
    return np.stack([ex, ey, ez], axis=-2)


def frame_from_xy(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Frames (..., 3, 3) with rows ``[x, y, z]``: x = unit(x), y = the part
    of ``y`` orthogonal to x, z = x × y.

    Raises ValueError if ``y`` is parallel to ``x``.
    """
    ex = unit(x)
    y = np.broadcast_to(np.asarray(y, dtype=float), ex.shape)
    big = np.abs(y).max(axis=-1, keepdims=True)
    y = y / np.where((big > 1e150) & np.isfinite(big), big, 1.0)  # its norm must not overflow
    along = _dot(ex, y)
    # orthogonal already (to round-off): kept as it is (see unit)
    ey = np.where(np.abs(along) <= UNIT_TOL * np.linalg.norm(y, axis=-1, keepdims=True), y, y - ex * along)
    if np.any(np.linalg.norm(ey, axis=-1, keepdims=True) <= PARALLEL_TOL * np.linalg.norm(y, axis=-1, keepdims=True)):
        raise ValueError("second axis is parallel to the first")
    ey = unit(ey)
    return np.stack([ex, ey, cross(ex, ey)], axis=-2)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` for vectors (..., 3), broadcasting (np.cross is slow on
    small and batched arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def exp_rotation(phi: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) (rad)."""
    phi = np.asarray(phi, dtype=float)
    a = np.linalg.norm(phi, axis=-1)
    K = skew(phi)
    small = a < 1e-8
    safe = np.where(small, 1.0, a)
    s = np.where(small, 1.0 - a**2 / 6.0, np.sin(safe) / safe)[..., None, None]
    c = np.where(small, 0.5 - a**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)[..., None, None]
    return np.eye(3) + s * K + c * (K @ K)


#: Within this of a half turn, the axis of :func:`log_rotation` comes from
#: the symmetric part of the rotation (the skew part vanishes there).
NEAR_HALF_TURN = 1e-3


def log_rotation(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of rotation matrices (..., 3, 3), angle in
    [0, π], to round-off at every angle: the angle is
    ``atan2(|v|/2, (tr R − 1)/2)`` with ``v`` the skew part, the axis
    ``v/|v|`` -- or, near a half turn where ``v`` vanishes, the dominant
    column of the symmetric part ``(R + Rᵀ)/2 − cos(θ) I = (1 − cos θ) k kᵀ``,
    signed by ``v``."""
    R = np.asarray(R, dtype=float)
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    s = np.linalg.norm(v, axis=-1) / 2.0
    a = np.arctan2(s, c)
    small = a < 1e-8
    # (s = 0 away from a = 0 only at an exact half turn, whose vector comes below)
    f = np.where(small, 0.5 + a**2 / 12.0, a / (2.0 * np.where(small | (s == 0.0), 1.0, s)))
    out = f[..., None] * v
    half = np.pi - a < NEAR_HALF_TURN
    if np.any(half):
        B = 0.5 * (R + np.swapaxes(R, -1, -2)) - c[..., None, None] * np.eye(3)
        d = np.diagonal(B, axis1=-2, axis2=-1)
        i = np.argmax(d, axis=-1)
        col = np.take_along_axis(B, np.asarray(i)[..., None, None], axis=-1)[..., 0]  # column i
        k = col / np.sqrt(np.maximum(np.take_along_axis(d, i[..., None], axis=-1), 1e-300))
        k = k / np.maximum(np.linalg.norm(k, axis=-1, keepdims=True), 1e-300)  # (unused away from a half turn)
        k = np.where((np.sum(k * v, axis=-1) < 0)[..., None], -k, k)
        out = np.where(half[..., None], a[..., None] * k, out)
    return out


def skew(r: np.ndarray) -> np.ndarray:
    """Cross-product matrices (..., 3, 3) of vectors (..., 3):
    ``skew(r) @ v == np.cross(r, v)``."""
    r = np.asarray(r, dtype=float)
    out = np.zeros(r.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -r[..., 2], r[..., 1]
    out[..., 1, 0], out[..., 1, 2] = r[..., 2], -r[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -r[..., 1], r[..., 0]
    return out


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into [−π, π): a difference of rotation-vector
    components of a rotation about one axis, which turns past a half turn
    as the rotation vector jumps from θ to θ − 2π."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def log_jacobian(phi: np.ndarray) -> np.ndarray:
    """(..., 3, 3) the derivative of ``log(exp(δ) exp(φ))`` with respect to
    a small world rotation ``δ`` at ``δ = 0`` (the inverse of the left
    Jacobian of SO(3)): how the rotation vector ``φ`` (..., 3) of a body
    changes as the body turns by ``δ``. ``I − [φ]×/2 + c [φ]×²`` with
    ``c = 1/θ² − (1 + cos θ)/(2 θ sin θ)`` (→ 1/12 as θ → 0)."""
    phi = np.asarray(phi, dtype=float)
    a = np.linalg.norm(phi, axis=-1)
    small = a < 1e-4
    safe = np.where(small, 1.0, a)
    c = np.where(small, 1.0 / 12.0 + a**2 / 720.0,
                 1.0 / safe**2 - (1.0 + np.cos(safe)) / (2.0 * safe * np.sin(safe)))
    K = skew(phi)
    return np.eye(3) - 0.5 * K + c[..., None, None] * (K @ K)



def rotation_about(axis: ArrayLike, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) of ``angle`` rad about ``axis`` (Rodrigues)."""
    k = unit(axis)
    kx = skew(k)
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


def scipy_linalg() -> ModuleType:
    """``scipy.linalg``, imported on first use: the gateway to SciPy's
    dense linear algebra from the paths that start without SciPy (maps,
    the compiled robot), where only an uncommon case needs it."""
    import scipy.linalg  # noqa: PLC0415  (SciPy's import costs light commands their start-up)

    return scipy.linalg


def echelon_basis(N: np.ndarray) -> np.ndarray:
    """The same column space as ``N`` (n, k), in reduced echelon form on k
    pivot rows chosen by a pivoted QR: each basis vector is 1 on its own
    pivot and 0 on the others', so that each involves as few unknowns as
    the space allows (one body's spin rather than a mix of all of them)."""
    if N.shape[1] == 0:
        return N
    _, _, piv = scipy_linalg().qr(N.T, pivoting=True)
    B = N @ np.linalg.inv(N[piv[: N.shape[1]]])
    B[np.abs(B) < 1e-12 * np.abs(B).max()] = 0.0
    return B


def extent(points: np.ndarray) -> float:
    """Characteristic length (m) of a set of points (k, 3): the largest side
    of their bounding box, 1 when they span nothing."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    ext = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 0.0
    return ext if ext > 0 else 1.0
