"""Certificates of batched poses: whether scaled Jacobians are certainly
of full rank, their null directions (idle motions) and the kinematic
condition, by NumPy or by the compiled kernel
(:mod:`pkmcli.engine.kernels.kinematics`) that gives the same verdicts."""

from __future__ import annotations

import numpy as np

from pkmcli.engine import kernels
from pkmcli.fem.blocks import cholesky, forward_solve

#: Gram-matrix eigenvalue ratio (σ² of the scaled Jacobian) above which a
#: batched pose is certainly regular; poses below it go to the exact
#: per-pose solver, which decides.
REGULAR_GAP = 1e-8
#: Below this ratio a Gram eigenvalue is null: an idle motion (the Gram
#: matrix resolves no better than round-off of its largest eigenvalue).
NULL_GAP = 1e-13
#: Condition numbers below this come from the Gram matrix's eigenvalues
#: (relative error about ε·κ², 1e-8 here), larger ones from an SVD.
GRAM_CONDITION = 1e4


def null_directions(Js: np.ndarray) -> int:
    """The number of null directions of one scaled Jacobian (e, n): Gram
    eigenvalues below NULL_GAP of the largest."""
    w = np.linalg.eigvalsh(Js.T @ Js)
    return int(np.sum(w < NULL_GAP * max(w[-1], 1e-300)))


def clearly_regular(Js: np.ndarray, compiled: bool = False) -> np.ndarray:
    """(P,) the scaled Jacobians (P, e, n) are certainly of full column
    rank: with G = JᵀJ scaled to unit diagonal, the bound
    ``λ_min ≥ 1 / trace(G⁻¹)`` from its Cholesky factor exceeds
    REGULAR_GAP times ``trace(G) ≥ λ_max``; ``compiled``: by the kernel."""
    if compiled:
        return kernels.load().kinematics.clearly_regular(Js, REGULAR_GAP)
    G = np.swapaxes(Js, 1, 2) @ Js
    d = np.diagonal(G, axis1=1, axis2=2)
    ok = np.all(d > 0, axis=1)
    s = 1.0 / np.sqrt(np.where(d > 0, d, 1.0))
    G = s[:, :, None] * G * s[:, None, :]
    n = G.shape[1]
    try:
        L, good = np.linalg.cholesky(G), np.ones(G.shape[0], dtype=bool)
    except np.linalg.LinAlgError:  # some matrix is not positive definite
        L, good = cholesky(G, np.ones((G.shape[0], n)))
    # L⁻¹: LAPACK per matrix for a few, substitution over the batch for many
    Linv = np.linalg.inv(L) if G.shape[0] <= 64 else forward_solve(L, np.broadcast_to(np.eye(n), G.shape).copy())
    trace_inv = np.einsum("pij,pij->p", Linv, Linv)
    return ok & good & (1.0 / trace_inv > REGULAR_GAP * n)


def condition(systems, compiled: bool = False) -> np.ndarray:
    """(P,) the kinematic condition: the largest condition number of the
    scaled Jacobians ``systems``, pairs (J (P, e, n) or None, its number of
    null directions in the file's configuration, its idle motions, left
    out): the FK equations (closures and actuated values) and the IK
    equations restricted to the task coordinates (closures and those TCP
    rows). It grows without bound towards a singularity: at the workspace
    boundary (a serial singularity) the IK one, at a parallel singularity
    the FK one. The first system is given (not None). ``compiled``: the
    Gram eigenvalues by the kernel."""
    out = np.zeros(systems[0][0].shape[0])
    for J, null in systems:
        if J is None:
            continue
        n = J.shape[2] - int(null)
        if n < 1:
            continue
        # singular values from the Gram matrix's eigenvalues (cheaper than
        # an SVD); where that would lose digits (σ_min² resolves to
        # ε σ_max²), from the SVD itself
        if compiled:
            w = kernels.load().kinematics.gram_eigenvalues(J)[:, ::-1]
        else:
            w = np.linalg.eigvalsh(np.swapaxes(J, 1, 2) @ J)[:, ::-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.sqrt(w[:, 0] / w[:, n - 1])
        exact = ~(np.isfinite(c) & (c < GRAM_CONDITION))
        if exact.any():
            sv = np.linalg.svd(J[exact], compute_uv=False)
            with np.errstate(divide="ignore", invalid="ignore"):
                c[exact] = sv[:, 0] / sv[:, n - 1]
        out = np.maximum(out, np.where(np.isfinite(c), c, np.inf))
    return out
