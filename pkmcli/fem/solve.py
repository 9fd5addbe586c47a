"""Sparse solve of the Lagrange system (eq. 21–23).

``[[K, Aᵀ], [A, 0]] [ΔX; λ] = [F; 0]``

Steps:

1. Redundant relation rows (a rigid loop closed by exact joints) are found
   per connected group of rows by a rank-revealing QR and dropped; their
   multipliers are reported as zero (the reaction split of an over-constrained
   rigid loop is not unique).
2. The system is equilibrated: ``D K D`` with unit diagonal where K has
   stiffness, constraint rows scaled to unit norm. Its condition number is
   then meaningful.
3. SuperLU factorises the sparse symmetric indefinite matrix. Free motions
   (K singular on the null space of A) are found by shifted subspace
   iteration. Where the caller allows it (``gauge=True``) they are removed by
   gauge rows ``Nᵀ x = 0`` -- right for idle motions that no load works on,
   such as the spin of a rod between two ball joints -- otherwise they raise
   :class:`SingularSystem` carrying one of them.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from pkmcli.fem.frames import echelon_basis

#: Above this condition estimate of the equilibrated system, it is singular.
SINGULAR_CONDITION = 1e12
#: Seed of the condition estimate's random start vectors (see
#: :func:`_seeded_global_random`).
ESTIMATE_SEED = 0
#: Normwise backward error that every solve must reach.
RESIDUAL_TOL = 1e-9
_RANK_TOL = 1e-10
#: A stiffness diagonal this small next to the largest of its kind
#: (translations or rotations) is round-off.
EMPTY_DIAGONAL = 1e-12


class SingularSystem(Exception):
    """The system has a free motion.

    ``mode`` (n,) is that motion over the free DOFs (physical units, the
    largest component normalised to 1).
    """

    def __init__(self, mode: np.ndarray, condition: float):
        self.mode = mode
        self.condition = condition
        super().__init__(f"singular system (condition estimate {condition:.3g})")


class IllConditioned(Exception):
    """A solve did not reach :data:`RESIDUAL_TOL`."""


@contextmanager
def _seeded_global_random():
    """NumPy's global generator seeded with :data:`ESTIMATE_SEED` inside,
    restored after. SciPy's ``onenormest`` draws its start vectors from that
    generator and takes no seed: unseeded, the condition estimate (which
    ``pkm solve`` reports and the singularity test reads) would change from
    one run to the next."""
    state = np.random.get_state()
    np.random.seed(ESTIMATE_SEED)
    try:
        yield
    finally:
        np.random.set_state(state)


@dataclass(frozen=True)
class Solution:
    """``x`` (n, k) displacements over the free DOFs; ``lam`` (m, k) one
    multiplier per row of A (zero for dropped redundant rows)."""

    x: np.ndarray
    lam: np.ndarray


#: Eigenvalue of the equilibrated stiffness (unit diagonal) below which a
#: motion counts as free.
NULL_EIGENVALUE = 1e-10


def independent_rows(
    A: sp.csr_matrix,
    col_scale: np.ndarray,
    row_nodes: np.ndarray,
    row_relation: np.ndarray,
    last: int = 0,
) -> np.ndarray:
    """Indices of a maximal linearly independent set of the rows of ``A``.

    Only the rows of relation-graph components that contain a cycle are
    tested, by a QR with column pivoting of their (small, dense) transpose.
    ``col_scale`` (n,) makes the columns commensurable (rotations times a
    length). The ``last`` rows of A are kept only where they are independent
    of all the others (so that dropping one of them means the others already
    imply it).
    """
    m = A.shape[0]
    if m == 0:
        return np.zeros(0, dtype=np.int64)
    nodes = np.ascontiguousarray(row_nodes, dtype=np.int64)
    relations = np.ascontiguousarray(row_relation, dtype=np.int64)
    comp_of_row, cyclic = _components(nodes.tobytes(), relations.tobytes(), m)

    keep = [np.flatnonzero(~cyclic[comp_of_row])]
    for c in np.flatnonzero(cyclic):
        rows = np.flatnonzero(comp_of_row == c)
        block = _unit_rows(A[rows], col_scale)
        if _clearly_independent(block):
            keep.append(rows)
            continue
        cols = np.unique(block.indices)
        dense = block[:, cols].toarray()
        late = rows >= m - last
        first = _independent(dense[~late])
        keep.append(rows[~late][first])
        if late.any():
            # the late rows, against the span of the kept early ones
            basis = la.qr(dense[~late][first].T, mode="economic")[0] if first.size else np.zeros((dense.shape[1], 0))
            rest = dense[late] - (dense[late] @ basis) @ basis.T
            keep.append(rows[late][_independent(rest, scale=1.0)])
    return np.sort(np.concatenate(keep))


@lru_cache(maxsize=64)
def _components(row_nodes: bytes, row_relation: bytes, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The connected component of each row (m,) of the relation graph (rows
    ``row_nodes`` (m, 2) int64 join nodes, relation ``row_relation`` (m,))
    and which components contain a cycle: the same at every pose of a
    structure, so cached by the arrays' bytes (read-only results)."""
    nodes = np.frombuffer(row_nodes, dtype=np.int64).reshape(m, 2)
    relation = np.frombuffer(row_relation, dtype=np.int64)
    verts, inv = np.unique(nodes.ravel(), return_inverse=True)
    inv = inv.reshape(-1, 2)
    graph = sp.coo_matrix((np.ones(m), (inv[:, 0], inv[:, 1])), shape=(verts.size,) * 2)
    n_comp, label = connected_components(graph, directed=False)
    comp_of_row = label[inv[:, 0]]
    n_vert = np.bincount(label, minlength=n_comp)
    rel_ids = np.unique(np.stack([comp_of_row, relation], axis=1), axis=0)
    n_edge = np.bincount(rel_ids[:, 0], minlength=n_comp)
    cyclic = n_edge >= n_vert  # a connected graph with as many edges as vertices has a cycle
    comp_of_row.flags.writeable = cyclic.flags.writeable = False
    return comp_of_row, cyclic


def _unit_rows(block: sp.csr_matrix, col_scale: np.ndarray) -> sp.csr_matrix:
    """``block`` with its columns scaled by ``col_scale``, then each row to
    unit length."""
    row = _row_ids(block)
    data = block.data * col_scale[block.indices]
    norms = np.sqrt(np.bincount(row, data * data, minlength=block.shape[0]))
    return sp.csr_matrix((data * (1.0 / norms)[row], block.indices, block.indptr), shape=block.shape)


#: The Gram matrix of unit rows, less this times the identity, has a
#: Cholesky factor: every singular value of the rows exceeds about 1e-4.
CLEAR_GRAM = 1e-8


def _clearly_independent(block: sp.csr_matrix) -> bool:
    """Whether the unit rows ``block`` are independent by a margin that no
    rounding can question: a Cholesky factor of ``B Bᵀ − CLEAR_GRAM·I``
    (its rounding errors are ~n·ε, far below CLEAR_GRAM) bounds their
    smallest singular value below by ~1e-4, and every pivot of the QR in
    :func:`_independent` is at least that (the distance of a row from the
    span of others), far above its tolerance: the QR would keep them all.
    Rows that fail go to the QR."""
    gram = (block @ block.T).toarray()
    gram[np.diag_indices_from(gram)] -= CLEAR_GRAM
    return la.lapack.dpotrf(gram, lower=True, clean=False, overwrite_a=True)[1] == 0


def _independent(rows: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Indices of independent rows of a dense block (pivoted QR); ``scale``
    is the size a row must keep to count (default: the largest pivot)."""
    if rows.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    r, piv = la.qr(rows.T, mode="r", pivoting=True, check_finite=False)  # Q is not needed
    d = np.abs(np.diag(r))
    ref = max(d[0], 1.0) if scale is None else scale
    return np.sort(piv[: int(np.sum(d > _RANK_TOL * ref))])


def _row_ids(M: sp.csr_matrix) -> np.ndarray:
    """The row of each stored entry of ``M``."""
    return np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))


def _with_data(M: sp.csr_matrix, data: np.ndarray) -> sp.csr_matrix:
    """A new CSR matrix of ``M``'s pattern with entries ``data``, its zeros
    dropped (the elements' 12×12 blocks store zeros, which would be fill-in
    for SuperLU)."""
    keep = data != 0.0
    counts = np.bincount(_row_ids(M)[keep], minlength=M.shape[0])
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(M.indptr.dtype)
    return sp.csr_matrix((data[keep], M.indices[keep], indptr), shape=M.shape)


def _saddle(K: sp.csr_matrix, A: sp.csr_matrix) -> sp.csc_matrix:
    """``[[K, Aᵀ], [A, 0]]`` (CSC), from the entries of K and A at once."""
    n, m = K.shape[0], A.shape[0]
    if m == 0:
        return K.tocsc()
    kr, ar = _row_ids(K), _row_ids(A) + n
    rows = np.concatenate([kr, A.indices, ar])
    cols = np.concatenate([K.indices, ar, A.indices])
    data = np.concatenate([K.data, A.data, A.data])
    return sp.csc_matrix((data, (rows, cols)), shape=(n + m, n + m))


class KKTSolver:
    """Factorised Lagrange system ``[[K, Aᵀ], [A, 0]]``.

    Parameters
    ----------
    K : (n, n) sparse stiffness. A : (m, n) sparse relation rows.
    row_nodes, row_relation : (m, 2), (m,) the node pair and the relation of
        each row (see :class:`LinearSystem`), for the redundancy test.
    length_scale : a characteristic length (m), to compare rotations with
        translations. rotational : (n,) True for rotation DOFs.
    gauge : remove free motions by gauge rows instead of raising.
    last : the number of final rows of A kept only where the others do not
        imply them (see :func:`independent_rows`).

    Attributes
    ----------
    kept : indices of the rows of A kept (the others are redundant).
    idle : (n, k) the free motions removed by gauge rows (physical units).
    condition : condition estimate of the equilibrated system.
    """

    def __init__(
        self,
        K: sp.spmatrix,
        A: sp.spmatrix,
        row_nodes: np.ndarray,
        row_relation: np.ndarray,
        length_scale: float,
        rotational: np.ndarray,
        gauge: bool = False,
        last: int = 0,
    ):
        n = K.shape[0]
        A = sp.csr_matrix(A)
        self._m_all = A.shape[0]
        col_scale = np.where(rotational, length_scale, 1.0)
        self.kept = independent_rows(A, col_scale, row_nodes, row_relation, last)
        Ak = A if self.kept.size == A.shape[0] else A[self.kept]

        diag = K.diagonal()
        d = np.empty(n)
        for mask in (~rotational, rotational):
            # a diagonal that is round-off next to the largest of its kind (a
            # spring's zero direction turned into world axes) has no stiffness:
            # scaled by it, its DOF would make the system look singular
            top = float(diag[mask].max(initial=0.0))
            stiff = diag > EMPTY_DIAGONAL * top
            pos = diag[mask & stiff]
            ref = float(np.median(pos)) if pos.size else 1.0
            d[mask] = 1.0 / np.sqrt(np.where(stiff[mask], diag[mask], ref))
        self.d = d
        # D K D and S A D on the CSR arrays, without the products with
        # diagonal matrices
        Kc = sp.csr_matrix(K)
        self._Khat = _with_data(Kc, d[_row_ids(Kc)] * Kc.data * d[Kc.indices])
        rows = _row_ids(Ak)
        ad = Ak.data * d[Ak.indices]
        self.s = 1.0 / np.sqrt(np.bincount(rows, ad * ad, minlength=Ak.shape[0]))
        self._Ahat = _with_data(Ak, self.s[rows] * ad)
        self._n = n
        self.idle = np.zeros((n, 0))
        self._gauge = np.zeros((0, n))
        self._factor()
        if self._singular():
            modes = self._null_space()
            if not gauge or modes.shape[1] == 0:
                mode = self.d * (modes[:, 0] if modes.shape[1] else self._one_mode())
                raise SingularSystem(mode / np.abs(mode).max(), self.condition)
            self._gauge = modes.T
            self.idle = echelon_basis(self.d[:, None] * modes)
            self.idle /= np.abs(self.idle).max(axis=0)
            self._factor()
            if self._singular():
                mode = self.d * self._one_mode()
                raise SingularSystem(mode / np.abs(mode).max(), self.condition)

    # -- factorisation ---------------------------------------------------------
    def _factor(self) -> None:
        rows = self._Ahat
        if self._gauge.shape[0]:
            rows = sp.vstack([rows, sp.csr_matrix(self._gauge)]).tocsr()
        self._m = rows.shape[0]
        self.matrix = _saddle(self._Khat, rows)
        # its ∞-norm (the largest row sum; CSC indices are rows), for the
        # backward errors of every solve
        self._norm = float(np.bincount(self.matrix.indices, np.abs(self.matrix.data),
                                       minlength=self.matrix.shape[0]).max(initial=0.0))
        try:
            self.lu = spla.splu(self.matrix)
        except RuntimeError:
            self.lu = None
            self.condition = np.inf
            return
        self.condition = self._condition_estimate()

    def _singular(self) -> bool:
        return self.lu is None or not np.isfinite(self.condition) or self.condition > SINGULAR_CONDITION

    def _condition_estimate(self) -> float:
        size = self.matrix.shape[0]
        if size == 0:
            return 1.0
        if size <= 8:
            with np.errstate(all="ignore"):
                return float(np.linalg.cond(self.matrix.toarray(), 1))
        inv = spla.LinearOperator(
            (size, size),
            matvec=lambda v: self.lu.solve(np.asarray(v, dtype=float).ravel()),
            rmatvec=lambda v: self.lu.solve(np.asarray(v, dtype=float).ravel(), trans="T"),
            dtype=float,
        )
        with np.errstate(all="ignore"), _seeded_global_random():
            return float(spla.norm(self.matrix, 1) * spla.onenormest(inv))

    def _shifted(self):
        n, m = self._n, self._m
        shift = sp.diags(np.concatenate([np.full(n, 1e-8), np.zeros(m)]))
        try:
            return spla.splu((self.matrix + shift).tocsc())
        except RuntimeError:  # singular even shifted: the relation rows themselves
            raise IllConditioned("the system is singular: its free motions cannot be separated "
                                 "(dependent or degenerate relations)") from None

    def _one_mode(self) -> np.ndarray:
        """One free motion (scaled DOFs), by shifted inverse iteration."""
        lu = self._shifted()
        v = np.random.default_rng(0).standard_normal(self._n + self._m)
        for _ in range(4):
            v[self._n :] = 0.0
            v = lu.solve(v)
            v /= np.abs(v[: self._n]).max()
        return v[: self._n]

    def _null_space(self) -> np.ndarray:
        """Orthonormal basis (n, k) of the free motions in scaled DOFs:
        shifted subspace iteration, then Rayleigh–Ritz on K̂."""
        n, m = self._n, self._m
        lu = self._shifted()
        rng = np.random.default_rng(0)
        p = 8
        while True:
            p = min(p, n)
            X = np.zeros((n + m, p))
            X[:n] = rng.standard_normal((n, p))
            for _ in range(5):
                X[n:] = 0.0
                X = lu.solve(X)
                X[:n], _ = np.linalg.qr(X[:n])
            Q = X[:n]
            H = Q.T @ (self._Khat @ Q)
            w, V = np.linalg.eigh(0.5 * (H + H.T))
            null = w < NULL_EIGENVALUE
            if null.sum() < p or p == n:
                return Q @ V[:, null]
            p *= 2

    # -- solving ------------------------------------------------------------------
    def solve(self, F: np.ndarray, g: np.ndarray | None = None) -> Solution:
        """Solve ``K x + Aᵀ λ = F``, ``A x = g``.

        F : (n,) or (n, k) loads. g : (m,) or (m, k) right-hand sides of the
        rows of A (zero when omitted); the values of dropped redundant rows
        must be consistent with the kept ones (they are not checked).
        """
        F = np.asarray(F, dtype=float)
        one = F.ndim == 1
        F2 = F.reshape(self._n, -1)
        k = F2.shape[1]
        rhs = np.zeros((self._n + self._m, k))
        rhs[: self._n] = self.d[:, None] * F2
        if g is not None:
            g2 = np.asarray(g, dtype=float).reshape(self._m_all, -1)
            rhs[self._n : self._n + self.kept.size] = self.s[:, None] * g2[self.kept]
        z = self.lu.solve(rhs)
        size = np.abs(rhs).max(axis=0)
        norm_a = self._norm

        def residual(z):
            # normwise backward error ||r|| / (||A|| ||z|| + ||b||) (Higham,
            # Accuracy and Stability of Numerical Algorithms, eq. 7.23): the
            # relative change of the data that makes z exact. The residual
            # relative to ||b|| alone fails backward-stable solves whose
            # solution is much larger than the load.
            r = rhs - self.matrix @ z
            scale = norm_a * np.abs(z).max(axis=0) + size
            return r, float((np.abs(r).max(axis=0) / np.maximum(scale, 1e-300))[size > 0].max(initial=0.0))

        # iterative refinement while it helps, then the residual check
        r, rel = residual(z)
        for _ in range(4):
            if rel <= 1e-14:
                break
            z_new = z + self.lu.solve(r)
            r_new, rel_new = residual(z_new)
            if rel_new >= rel:
                break
            z, r, rel = z_new, r_new, rel_new
        if rel > RESIDUAL_TOL:
            raise IllConditioned(
                f"backward error {rel:.2e} exceeds {RESIDUAL_TOL:.0e} "
                f"(condition estimate {self.condition:.3g})"
            )
        x = self.d[:, None] * z[: self._n]
        lam = np.zeros((self._m_all, k))
        lam[self.kept] = self.s[:, None] * z[self._n : self._n + self.kept.size]
        if one:
            return Solution(x[:, 0], lam[:, 0])
        return Solution(x, lam)
