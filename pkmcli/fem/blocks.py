"""Static condensation of a block-sparse symmetric positive (semi)definite
matrix, for a batch of matrices with one sparsity pattern.

The matrix is cut into blocks (a few unknowns each); ``pairs`` says which
blocks are coupled. All blocks but the kept one are eliminated in a fixed
order (greedy minimum degree, decided once), each by a Cholesky
factorisation ``K_pp = L Lᵀ`` of its pivot and the update
``K_NN −= Wᵀ W`` with ``W = L⁻¹ K_pN`` over its neighbours N. What remains
on the kept block is the Schur complement ``K_kk − K_kR K_RR⁻¹ K_Rk``
(eq. 24–31 of the paper), exact for a positive definite matrix.

Pivots that are singular in the reference (an idle motion: a rod spinning
between two ball joints) are eliminated by their eigen-decomposition with
the null part dropped, which leaves the same Schur complement because a
null direction of a semidefinite pivot carries no coupling either.

All arrays have the batch first: a block (i, j) is (P, s_i, s_j).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Cholesky pivot, relative to the diagonal it started from, below which a
#: matrix of the batch is not certainly positive definite.
PIVOT_RATIO = 1e-9
#: Eigenvalue (relative to the largest of the pivot block) of a null
#: direction of a semidefinite pivot.
NULL_RATIO = 1e-12
#: A diagonal entry this small next to the largest of its block is empty.
EMPTY_DIAGONAL = 1e-14


@dataclass(frozen=True)
class Plan:
    """Elimination order of a block pattern.

    sizes : unknowns per block. kept : the block condensed onto. steps :
    (pivot, neighbours) in order, the neighbours being the blocks not yet
    eliminated that the pivot couples to, fill-in included.
    """

    sizes: tuple[int, ...]
    kept: int
    steps: tuple[tuple[int, tuple[int, ...]], ...]


def plan(sizes: tuple[int, ...], pairs: set[tuple[int, int]], kept: int) -> Plan:
    """Greedy minimum-degree elimination of every block but ``kept``."""
    adj: dict[int, set[int]] = {i: set() for i in range(len(sizes))}
    for i, j in pairs:
        if i != j:
            adj[i].add(j)
            adj[j].add(i)
    left = set(range(len(sizes))) - {kept}
    steps = []
    while left:
        # fewest unknowns coupled, then lowest index: deterministic
        p = min(left, key=lambda b: (sum(sizes[n] for n in adj[b]), b))
        nbrs = tuple(sorted(adj[p]))
        for a in nbrs:  # fill-in: the pivot's neighbours become coupled
            adj[a] |= set(nbrs) - {a}
            adj[a].discard(p)
        steps.append((p, nbrs))
        left.remove(p)
        del adj[p]
    return Plan(tuple(sizes), kept, tuple(steps))


def cholesky(A: np.ndarray, original: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower factors (P, s, s) of a batch of symmetric matrices (P, s, s)
    and which of them (P,) are certainly positive definite: every pivot at
    least :data:`PIVOT_RATIO` of its diagonal, every diagonal more than
    round-off of its ``original`` value (P, s) before any elimination."""
    P, s, _ = A.shape
    L = np.zeros_like(A)
    ok = np.ones(P, dtype=bool)
    floor = EMPTY_DIAGONAL * np.abs(original)
    for j in range(s):
        a = A[:, j, j]
        row = L[:, j, :j]
        d = a - np.einsum("pk,pk->p", row, row)
        good = (d > PIVOT_RATIO * np.abs(a)) & (a > floor[:, j])
        ok &= good
        lj = np.sqrt(np.where(good, d, np.where(a > 0, a, 1.0)))
        L[:, j, j] = lj
        if j + 1 < s:
            L[:, j + 1 :, j] = (A[:, j + 1 :, j] - (L[:, j + 1 :, :j] @ row[:, :, None])[:, :, 0]) / lj[:, None]
    return L, ok


def fast_cholesky(A: np.ndarray, original: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`cholesky` by LAPACK when every matrix is clearly positive
    definite (the usual case), by :func:`cholesky` otherwise."""
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        return cholesky(A, original)
    d = np.diagonal(L, axis1=1, axis2=2) ** 2
    a = np.diagonal(A, axis1=1, axis2=2)
    good = np.all((d > PIVOT_RATIO * np.abs(a)) & (a > EMPTY_DIAGONAL * np.abs(original)), axis=1)
    if good.all():
        return L, good
    return cholesky(A, original)


def forward_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L⁻¹ B`` for lower-triangular ``L`` (P, s, s) and ``B`` (P, s, m)."""
    X = np.empty_like(B)
    for j in range(L.shape[1]):
        X[:, j] = (B[:, j] - np.einsum("pk,pkm->pm", L[:, j, :j], X[:, :j])) / L[:, j, j, None]
    return X


def equilibrated_eigen(A: np.ndarray, original: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigen-decomposition of a batch of symmetric matrices (P, s, s) scaled
    to unit diagonal, ``S A S = V diag(w) Vᵀ``: returns ``w`` (P, s)
    ascending, ``V`` and the scales ``S`` (P, s). A direction whose diagonal
    is round-off of its ``original`` value (P, s) is scaled by that value,
    so that it stays near zero."""
    d = np.diagonal(A, axis1=1, axis2=2)
    orig = np.maximum(np.abs(original), 1e-300)
    scale = 1.0 / np.sqrt(np.where(d > EMPTY_DIAGONAL * orig, d, orig))
    w, V = np.linalg.eigh(scale[:, :, None] * A * scale[:, None, :])
    return w, V, scale


def semidefinite_inverse_root(A: np.ndarray, original: np.ndarray, rank: int) -> tuple[np.ndarray, np.ndarray]:
    """(P, rank, s) ``Q`` with ``Qᵀ Q`` a generalised inverse of each
    matrix of a batch (P, s, s) of rank ``rank``, and which matrices (P,)
    have that rank clearly. For a positive semidefinite pivot any
    generalised inverse gives the same Schur complement."""
    w, V, scale = equilibrated_eigen(A, original)
    null = A.shape[1] - rank
    ok = np.all(np.abs(w[:, :null]) < NULL_RATIO, axis=1) & np.all(w[:, null:] > PIVOT_RATIO, axis=1)
    Q = np.swapaxes(V[:, :, null:], 1, 2) / np.sqrt(np.maximum(w[:, null:], 1e-300))[:, :, None]
    return Q * scale[:, None, :], ok


def eliminate(pl: Plan, step: int, blocks: dict[tuple[int, int], np.ndarray], original: np.ndarray,
              rank: int | None = None) -> np.ndarray:
    """Eliminate the pivot of ``pl.steps[step]`` from ``blocks`` (in place:
    (i, j), i <= j, to (P, s_i, s_j)); ``original`` (P, s) its diagonal
    before any elimination; ``rank`` for a pivot known to be semidefinite.
    Returns which matrices (P,) were certainly eliminated."""
    p, nbrs = pl.steps[step]
    App = blocks.pop((p, p))
    P = App.shape[0]
    if not nbrs:
        return np.ones(P, dtype=bool)
    parts = []
    for n in nbrs:
        key = (min(p, n), max(p, n))
        b = blocks.pop(key, None)
        if b is None:
            b = np.zeros((P, pl.sizes[p], pl.sizes[n]))
        elif n < p:
            b = np.swapaxes(b, 1, 2)
        parts.append(b)
    Apn = np.concatenate(parts, axis=2)
    if rank is not None:
        Q, good = semidefinite_inverse_root(App, original, rank)
        W = Q @ Apn
    else:
        L, good = fast_cholesky(App, original)
        W = forward_solve(L, Apn)
    S = np.swapaxes(W, 1, 2) @ W
    offs = np.cumsum([0] + [pl.sizes[n] for n in nbrs])
    for a, na in enumerate(nbrs):
        for c in range(a, len(nbrs)):
            nb = nbrs[c]
            upd = S[:, offs[a] : offs[a + 1], offs[c] : offs[c + 1]]
            cur = blocks.get((na, nb))
            blocks[(na, nb)] = -upd if cur is None else cur - upd
    return good


def condense(pl: Plan, blocks: dict[tuple[int, int], np.ndarray], ranks: dict[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The Schur complement (P, s_k, s_k) on the kept block and which
    matrices of the batch were certainly eliminated (P,).

    ``blocks`` maps (i, j), i <= j, to (P, s_i, s_j) and is consumed.
    ``ranks``: pivots known to be semidefinite, with their rank.
    """
    ranks = ranks or {}
    ok = None
    original = {p: np.diagonal(blocks[(p, p)], axis1=1, axis2=2).copy() for p, _ in pl.steps}
    for k, (p, _) in enumerate(pl.steps):
        good = eliminate(pl, k, blocks, original[p], ranks.get(p))
        ok = good if ok is None else ok & good
    K = blocks[(pl.kept, pl.kept)]
    return K, np.ones(K.shape[0], dtype=bool) if ok is None else ok
