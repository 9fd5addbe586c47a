"""The fixed-pivot eliminations of a component's closing relations
(:mod:`pkmcli.fem.reduced`): the pivots, chosen once in the graph's own
geometry by QR with column pivoting, and per geometry the null basis of
the closing rows and the change of basis that puts the point's DOFs first,
each certified by the condition number of its pivot block.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Relative singular value below which closing relation rows are dependent
#: (as in :mod:`pkmcli.fem.solve`).
RANK_TOL = 1e-10
#: QR with column pivoting may take, instead of the column of largest norm
#: (orthogonal to those taken), any within this factor of it that has fewer
#: nonzeros (:func:`pivot_columns`).
PIVOT_THRESHOLD = 0.1
#: Relative singular value above which they are clearly independent; in
#: between, the geometry is left to the general solver. Per geometry, the
#: pivot blocks of the eliminations must have a condition number
#: (1-norm) below its inverse, and the closing rows left out must hold on
#: the null basis to RANK_TOL.
CLEAR_RANK = 1e-6


@dataclass(frozen=True)
class Pivots:
    """The fixed pivots of a component's eliminations, chosen in the
    reference geometry by QR with column pivoting (:func:`pivot_columns`).

    Closing relations: ``rows`` r independent rows of their matrix C
    (``dependent`` the others, which follow from them), solved for the tree
    unknowns ``pivots``: the null basis is ``N = [−C_pp⁻¹ C_pf; I]`` over
    (``pivots``, ``free``). The point's DOFs ``A = M_point N`` (6 × k) are
    solved for the six basis columns ``point_pivots``, so that in the new
    unknowns they come first and ``point_free`` follow (both empty when the
    point is not in the component).
    """

    rows: tuple[int, ...]
    dependent: tuple[int, ...]
    pivots: tuple[int, ...]
    free: tuple[int, ...]
    point_pivots: tuple[int, ...]
    point_free: tuple[int, ...]


def _inverse(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses (P, s, s) of a batch of matrices and which (P,) are not
    exactly singular (their inverse is then zero)."""
    try:
        return np.linalg.inv(A), np.ones(A.shape[0], dtype=bool)
    except np.linalg.LinAlgError:  # one of them: the others one by one
        inv, regular = np.zeros_like(A), np.ones(A.shape[0], dtype=bool)
        for p in range(A.shape[0]):
            try:
                inv[p] = np.linalg.inv(A[p])
            except np.linalg.LinAlgError:
                regular[p] = False
        return inv, regular


def _norm1(A: np.ndarray) -> np.ndarray:
    """(P,) the 1-norms (largest column sum) of (P, r, s) matrices."""
    return np.abs(A).sum(axis=1).max(axis=1, initial=0.0)


def pivot_columns(A: np.ndarray, count: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """``count`` independent columns of A (rows × columns), sorted, and the
    others: QR with column pivoting (Businger–Golub, by Gram–Schmidt twice)
    with a threshold -- each step takes, among the columns whose norm
    orthogonal to those taken is at least :data:`PIVOT_THRESHOLD` of the
    largest, one with the fewest nonzeros, then the longest. A parallel
    robot's closing rows C then pivot on whole legs, each leg's unknowns on
    its own loop's rows: C_pp is block diagonal (the kernel solves leg by
    leg), singular only where a leg is, and better conditioned than QR's
    own choice, which mixes the legs (docs/condensation.md)."""
    R = np.array(A, dtype=float)
    nonzeros = np.count_nonzero(R, axis=0)
    taken: list[int] = []
    for _ in range(count):
        norm = np.linalg.norm(R, axis=0)
        norm[taken] = -1.0
        near = np.flatnonzero(norm >= PIVOT_THRESHOLD * norm.max())
        j = int(near[np.lexsort((-norm[near], nonzeros[near]))[0]])
        taken.append(j)
        q = R[:, j] / norm[j]
        for _ in range(2):  # once more: what rounding left along q
            R -= np.outer(q, q @ R)
    rest = sorted(set(range(R.shape[1])) - set(taken))
    return tuple(sorted(taken)), tuple(rest)


def null_basis(C: np.ndarray, pv: Pivots) -> tuple[np.ndarray, np.ndarray]:
    """(P, n, k) the null basis ``[−C_pp⁻¹ C_pf; I]`` of closing rows
    ``C`` (P, m, n) by the pivots ``pv``, and which geometries (P,) are
    certain: ``C_pp`` clearly regular (``‖C_pp‖₁ ‖C_pp⁻¹‖₁`` below
    1/:data:`CLEAR_RANK`) and every dependent row held by the basis to
    :data:`RANK_TOL` of each column's length (rows are unit)."""
    P, _, n = C.shape
    k = len(pv.free)
    N = np.zeros((P, n, k))
    N[:, list(pv.free), np.arange(k)] = 1.0
    ok = np.ones(P, dtype=bool)
    if pv.rows:
        R = C[:, list(pv.rows)]
        Cpp = R[:, :, list(pv.pivots)]
        inv, ok = _inverse(Cpp)
        ok &= _norm1(Cpp) * _norm1(inv) < 1.0 / CLEAR_RANK
        N[:, list(pv.pivots)] = -(inv @ R[:, :, list(pv.free)])
    if pv.dependent:
        residual = np.abs(C[:, list(pv.dependent)] @ N)
        ok &= np.all(residual <= RANK_TOL * np.linalg.norm(N, axis=1)[:, None, :], axis=(1, 2))
    return N, ok


def point_first(A: np.ndarray, N: np.ndarray, pv: Pivots) -> tuple[np.ndarray, np.ndarray]:
    """(P, n, k) the basis ``N`` (P, n, k) changed so that its first six
    unknowns are the point's DOFs ``A = M_point N`` (P, 6, k) and the others
    leave the point in place -- ``A N' = [I 0]``, by the 6×6 solve on the
    pivots ``pv.point_pivots`` -- and which geometries (P,) have that solve
    clearly regular (condition below 1/:data:`CLEAR_RANK`)."""
    pp, pf = list(pv.point_pivots), list(pv.point_free)
    App = A[:, :, pp]
    inv, ok = _inverse(App)
    ok &= _norm1(App) * _norm1(inv) < 1.0 / CLEAR_RANK
    Np = N[:, :, pp]
    return np.concatenate([Np @ inv, N[:, :, pf] - Np @ (inv @ A[:, :, pf])], axis=2), ok
