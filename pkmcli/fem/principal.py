"""Principal and directional stiffnesses of a compliance: the compliance
ellipsoid of its translational and rotational blocks.

SI units and world axes throughout; DOF order x, y, z, θx, θy, θz. Every
function takes one 6×6 compliance or a batch of them, shape (..., 6, 6)
(``pkm solve``: one; ``pkm map``: (P, 6, 6)), NaN entries where a pose has
no compliance (then the results are NaN).

What is computed, exactly:

- the *principal stiffnesses* of a block are the reciprocals of the
  eigenvalues of that block of the compliance, C_tt = C[:3, :3] (m/N; the
  stiffnesses in N/m) or C_rr = C[3:, 3:] (rad/(N·m); in N·m/rad); their
  *directions* are the unit eigenvectors, in world axes. A force (or a
  moment) along a principal direction, every other direction free,
  displaces the point along that direction by force / stiffness. A zero
  eigenvalue (a direction held rigidly) gives an infinite stiffness.
- the *directional stiffness* along d is 1 / (dᵀ C_tt d) with d normalised
  (N/m): the stiffness that a force along d meets, measured along d, every
  other direction free. Along a principal direction it is that principal
  stiffness; along x it is 1/C_xx (a map's ``k_x``).

These are not the eigenvalues of the stiffness blocks K_tt and K_rr (a
map's ``kt_min`` .. ``kr_max``): those hold the other block fixed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Principal(NamedTuple):
    """The principal stiffnesses of one block: ``stiffness`` (..., 3),
    softest first (N/m or N·m/rad; inf where held), and ``directions``
    (..., 3, 3): ``directions[..., k, :]`` is the unit vector (world axes)
    of ``stiffness[..., k]``, its largest component positive."""

    stiffness: np.ndarray
    directions: np.ndarray


def principal(compliance: np.ndarray, block: str = "t") -> Principal:
    """The principal stiffnesses and directions of the translational
    (``block="t"``: C_tt, N/m) or rotational (``"r"``: C_rr, N·m/rad) block
    of ``compliance`` (..., 6, 6)."""
    C = np.asarray(compliance, dtype=float)
    s = slice(0, 3) if block == "t" else slice(3, 6)
    B = C[..., s, s]
    finite = np.isfinite(B).all(axis=(-2, -1))
    B = np.where(finite[..., None, None], B, 0.0)
    B = 0.5 * (B + np.swapaxes(B, -1, -2))  # symmetric to round-off: eigh reads one triangle
    w, v = np.linalg.eigh(B)  # ascending compliance: softest last
    w, v = w[..., ::-1], v[..., :, ::-1]
    vectors = _canonical(w, np.swapaxes(v, -1, -2))  # one direction a row
    with np.errstate(divide="ignore"):
        # a compliance eigenvalue at or below zero (round-off of a held direction) is held: inf
        k = np.where(w > 0, 1.0 / np.where(w > 0, w, 1.0), np.inf)
    k = np.where(finite[..., None], k, np.nan)
    vectors = np.where(finite[..., None, None], vectors, np.nan)
    return Principal(k, vectors)


#: Eigenvalues closer than this, relative to the block's largest, are one
#: (a symmetric robot's equal stiffnesses, apart by round-off).
EQUAL = 1e-9


def _canonical(w: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Eigenvectors (..., 3, 3), one a row, made independent of round-off:
    each with its largest component positive; those of equal eigenvalues
    ``w`` (..., 3) replaced by the world axes projected on their common
    eigenspace, orthonormalised in the order x, y, z (an isotropic block's
    directions are the world axes), rather than whichever basis LAPACK
    returns."""
    big = np.take_along_axis(vectors, np.abs(vectors).argmax(axis=-1)[..., None], axis=-1)
    vectors = vectors * np.where(big < 0, -1.0, 1.0)
    scale = np.abs(w).max(axis=-1, keepdims=True)
    equal = np.abs(np.diff(w, axis=-1)) <= EQUAL * scale  # (..., 2): w0 = w1, w1 = w2
    if not equal.any():
        return vectors
    flat_v, flat_e = vectors.reshape(-1, 3, 3), equal.reshape(-1, 2)
    for p in np.flatnonzero(flat_e.any(axis=1)):
        groups = [[0, 1, 2]] if flat_e[p].all() else ([[0, 1], [2]] if flat_e[p, 0] else [[0], [1, 2]])
        for g in groups:
            if len(g) > 1:
                flat_v[p, g] = _axes_in(flat_v[p, g])
    return flat_v.reshape(vectors.shape)


def _axes_in(basis: np.ndarray) -> np.ndarray:
    """An orthonormal basis (k, 3) of the span of ``basis`` (k, 3), made of
    the world axes projected on it, the longest projections first, in the
    order x, y, z among equals."""
    P = basis.T @ basis  # the projector on the span
    out: list[np.ndarray] = []
    for i in np.argsort(-np.round(np.diag(P), 9), kind="stable"):
        u = P[:, i] - sum((P[:, i] @ b) * b for b in out)
        n = np.linalg.norm(u)
        if n > 1e-6:
            out.append(u / n)
        if len(out) == len(basis):
            break
    return np.array(out)


def unit(direction) -> np.ndarray:
    """``direction`` (3,) normalised; ValueError if it is zero or not
    finite."""
    d = np.asarray(direction, dtype=float)
    m = float(np.abs(d).max()) if d.shape == (3,) and np.isfinite(d).all() else 0.0
    if not m > 0.0:
        raise ValueError("a direction needs three finite numbers, not all zero")
    d = d / m  # first to the largest component, so that the norm of 1e-200 does not underflow
    return d / np.linalg.norm(d)


def inverse_diagonal(compliance: np.ndarray) -> np.ndarray:
    """1/Cᵢᵢ (..., 6) of ``compliance`` (..., 6, 6): the stiffness a force
    (N/m) or a moment (N·m/rad) along each world axis meets, every other
    direction free (a map's ``k_x`` .. ``k_rz``); inf where the point is
    held (Cᵢᵢ = 0), NaN without compliance."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.diagonal(np.asarray(compliance, dtype=float), axis1=-2, axis2=-1)


def directional(compliance: np.ndarray, direction) -> np.ndarray:
    """The stiffness (N/m) that a force along ``direction`` (3,), any
    length, meets: 1 / (dᵀ C_tt d), d normalised; shape (...) of
    ``compliance`` (..., 6, 6); inf where d is held, NaN without
    compliance."""
    d = unit(direction)
    C = np.asarray(compliance, dtype=float)
    c = np.einsum("i,...ij,j->...", d, C[..., :3, :3], d)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(c > 0, 1.0 / np.where(c > 0, c, 1.0), np.where(np.isnan(c), np.nan, np.inf))
