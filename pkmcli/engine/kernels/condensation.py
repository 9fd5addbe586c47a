"""The condensation of a :class:`~pkmcli.fem.reduced.ReducedModel` compiled
to machine code (numba), one pose after the other.

It computes what :meth:`ReducedModel.stiffness
<pkmcli.fem.reduced.ReducedModel.stiffness>` computes with NumPy over the
batch -- node maps along the relation trees, element Gram matrices, the
block elimination in the plan's order with the same certification of every
pivot -- but keeps each pose's numbers in cache instead of streaming every
intermediate array of the batch through memory. It covers reduced models
whose pivots are definite (no idle motions); components with closing
relations, or in which the point is not the root, change their unknowns by
the reference's fixed-pivot eliminations (:class:`~pkmcli.fem.pivots.Pivots`:
an LU solve of the closing rows on their pivots, then a 6×6 one for the
point's DOFs), certified as there. The NumPy code is the reference and
handles the rest. Its tables are built by :mod:`.condensation_tables`;
:mod:`pkmcli.engine.condensation` chooses between kernel and reference.

Import this module only where numba may be imported (never on the path of
``pkm solve``); the compiled functions are cached on disk by numba.

Self-contained, as every kernel module: see :mod:`pkmcli.engine.kernels.kinematics`.

Why one module: the compiled functions call one another, and numba's cache
of a function is invalidated only when its own file changes -- split over
files, a changed helper would leave stale machine code in its callers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from pkmcli.fem import blocks, pivots

#: Link kinds of :class:`Tables`.
RIGID, JOINT = 0, 1
#: Element kinds: which frames an element takes.
BEAM, SPRING = 0, 1
#: Rows of an element's local factor B, padded with zeros: a beam's and a
#: spring's 12×12 matrix Bᵀ B has rank 6 at most.
FACTOR_ROWS = 6
#: Pivot blocks up to this size take the unrolled Gram update.
UNROLLED = 8


@dataclass(frozen=True)
class Tables:
    """The integer and constant arrays the kernel runs on, built once per
    reduced model by :func:`.condensation_tables.tables`.

    Node maps live in ``slots``: slot 0 is the ground's (zero columns, or
    the ground component's joint parameters), slot v + 1 graph node v's.
    They are built along the relation trees on the tree unknowns
    (``slot_tree`` columns, pattern ``tree_nz_*``); the slots of a loop
    component (closing relations, or the point not its root) that elements
    use are then changed to its ``slot_size`` unknowns (pattern ``nz_*``).
    Loop component c has ``loop_dims[c]`` = (tree size n, size k, rank r of
    its closing rows, the point's slot or −1) and its entries in the
    arrays below from ``loop_start[c]`` to ``loop_start[c + 1]``, columns:
    closures (``closure_info`` rows: kind, slots a and b, graph nodes a and
    b, relation; ``closure_dirs`` a joint's held directions), their rows
    (``row_order``: the r independent ones first), tree columns
    (``col_order``: the r pivots first; ``col_scale`` in tree order), basis
    columns (``point_order``: the point's six pivots first),
    ``loop_slots`` and ``pivot_bounds``: the first r rows and columns of
    the orders are the pivot block C_pp, block diagonal, its blocks from
    bound to bound.
    Blocks (i, j), i <= j, are stored row-major in one buffer at
    ``block_offset[i, j]`` (−1: never coupled); of a diagonal block only
    its lower triangle is kept up to date (the elimination reads no other).
    """

    node_slot: np.ndarray  # (n,) slot of each graph node's map
    slot_size: np.ndarray  # (slots,) columns of the map (its component's size)
    slot_tree: np.ndarray  # (slots,) columns of its tree map (its component's tree size)
    roots: np.ndarray  # (k,) slots whose map starts as [I6 0]
    link_child: np.ndarray  # (links,) slots, in an order that places parents first
    link_parent: np.ndarray
    link_kind: np.ndarray  # RIGID or JOINT
    link_sign: np.ndarray  # +1 along the relation's own direction, −1 against it
    link_relation: np.ndarray  # relation index (joint frames)
    link_slave: np.ndarray  # graph nodes of a rigid relation
    link_master: np.ndarray
    link_free: np.ndarray  # (links, 6) free directions d of a joint, −1 padding
    link_column: np.ndarray  # (links, 6) their columns
    elem_kind: np.ndarray  # (E,) BEAM or SPRING
    elem_index: np.ndarray  # its frame in the beam or spring frames
    elem_rows: np.ndarray  # rows of its factor
    elem_B: np.ndarray  # (E, FACTOR_ROWS, 4, 3) local factor (zero rows after its own), Bᵀ B its 12×12
    elem_v: np.ndarray  # slots of its two nodes
    elem_w: np.ndarray
    elem_same: np.ndarray  # both nodes in one component: one set of columns
    elem_width: np.ndarray  # its columns: v's component's, then w's unless the same
    nz_start: np.ndarray  # (slots + 1,) into nz_row, nz_col: the entries of each
    nz_row: np.ndarray  # node map that can be nonzero
    nz_col: np.ndarray
    tree_nz_start: np.ndarray  # the same of the tree maps
    tree_nz_row: np.ndarray
    tree_nz_col: np.ndarray
    loop_dims: np.ndarray  # (loops, 4)
    loop_start: np.ndarray  # (loops + 1, 6)
    closure_info: np.ndarray  # (closures, 6)
    closure_dirs: np.ndarray  # (closures, 6), −1 padding
    row_order: np.ndarray
    col_order: np.ndarray
    col_scale: np.ndarray
    point_order: np.ndarray
    loop_slots: np.ndarray
    pivot_bounds: np.ndarray
    block_size: np.ndarray  # (blocks,)
    block_offset: np.ndarray  # (blocks, blocks)
    buffer: int
    step_pivot: np.ndarray  # (steps,)
    step_start: np.ndarray  # (steps + 1,) into step_neighbours
    step_neighbours: np.ndarray
    gram_width: int  # columns of the largest Gram matrix (element or update)
    # where each entry (i <= j, row by row) of a Gram matrix goes in the
    # block buffer: per element, then per step, pair_dst[pair_start[k]:pair_start[k + 1]]
    pair_start: np.ndarray
    pair_dst: np.ndarray
    kept: int


def stiffness(t: Tables, positions, beam_frames, relation_frames, spring_frames) -> tuple[np.ndarray, np.ndarray]:
    """(P, 6, 6) the point's stiffness, and which poses (P,) were
    condensed with certainty, for a batch of geometries (see
    :class:`~pkmcli.fem.reduced.Geometry`)."""
    P = positions.shape[0]

    def frames(F):  # (P, k, 3, 3), also for k = 0
        return np.ascontiguousarray(F, dtype=float).reshape(P, F.shape[1] if F.size else 0, 3, 3)

    return _stiffness(
        np.ascontiguousarray(positions, dtype=float), frames(beam_frames), frames(relation_frames), frames(spring_frames),
        t.node_slot, t.slot_size, t.slot_tree, t.roots, t.link_child, t.link_parent, t.link_kind, t.link_sign,
        t.link_relation, t.link_slave, t.link_master, t.link_free, t.link_column,
        t.elem_kind, t.elem_index, t.elem_rows, t.elem_B, t.elem_v, t.elem_w, t.elem_same, t.elem_width,
        t.nz_start, t.nz_row, t.nz_col, t.tree_nz_start, t.tree_nz_row, t.tree_nz_col,
        t.loop_dims, t.loop_start, t.closure_info, t.closure_dirs, t.row_order, t.col_order, t.col_scale,
        t.point_order, t.loop_slots, t.pivot_bounds,
        t.block_size, t.block_offset, t.buffer, t.step_pivot, t.step_start, t.step_neighbours,
        t.gram_width, t.pair_start, t.pair_dst, t.kept,
        # the reference's thresholds, as arguments: numba would freeze them in its cache
        blocks.PIVOT_RATIO, blocks.EMPTY_DIAGONAL, pivots.RANK_TOL, pivots.CLEAR_RANK,
    )


@njit(cache=True)
def _fill(a, value):
    """``a[...] = value`` for a contiguous array (numba compiles slice
    assignment slowly)."""
    flat = a.reshape(a.size)
    for i in range(flat.size):
        flat[i] = value


@njit(cache=True)
def _node_maps(M, pos, rel_frames, slot_tree, roots, link_child, link_parent, link_kind, link_sign,
               link_relation, link_slave, link_master, link_free, link_column):
    """M (slots, 6, tree_max): every node's DOFs from its component's tree
    unknowns, along the relation trees (see :mod:`pkmcli.fem.reduced`).
    Only the first ``slot_tree`` columns of a map are written, all of them
    (a child's copied from its parent's): the rest is never read, so M is
    not cleared (it is larger than the cache with loops of many joints)."""
    for i in range(6):  # the ground: no DOFs
        for j in range(slot_tree[0]):
            M[0, i, j] = 0.0
    for r in roots:
        for i in range(6):
            for j in range(slot_tree[r]):
                M[r, i, j] = 1.0 if i == j else 0.0
    for k in range(link_child.size):
        c, p, m = link_child[k], link_parent[k], slot_tree[link_child[k]]
        sg = link_sign[k]
        for i in range(6):
            for j in range(m):
                M[c, i, j] = M[p, i, j]
        if link_kind[k] == RIGID:
            # slave from master: dP_s = dP_m − r × δ_m (sign +), the inverse + r × δ_s
            s, mm = link_slave[k], link_master[k]
            rx = sg * (pos[s, 0] - pos[mm, 0])
            ry = sg * (pos[s, 1] - pos[mm, 1])
            rz = sg * (pos[s, 2] - pos[mm, 2])
            for j in range(m):
                a, b, cc = M[p, 3, j], M[p, 4, j], M[p, 5, j]
                M[c, 0, j] += ry * cc - rz * b
                M[c, 1, j] += rz * a - rx * cc
                M[c, 2, j] += rx * b - ry * a
        else:
            F = rel_frames[link_relation[k]]
            for f in range(6):
                d = link_free[k, f]
                if d < 0:
                    break
                col = link_column[k, f]
                off = 0 if d < 3 else 3
                for i in range(3):
                    M[c, off + i, col] += sg * F[d % 3, i]


@njit(cache=True)
def _closure_rows(C, length, m, M, pos, rel_frames, info, dirs, scale, n):
    """Rows m, ... of C: closing relation ``info`` (a row of
    :attr:`Tables.closure_info`) on the n tree unknowns, ``R_a M_a + R_b
    M_b`` written out -- a rigid body's ties of slave a to master b
    (:func:`pkmcli.fem.relations.rigid_rows`: ``dP_a − dP_b + r × δ_b``,
    ``δ_a − δ_b``), a joint's held directions e of ``dirs``
    (:func:`~pkmcli.fem.relations.joint_rows`: ``e·(ΔX_b − ΔX_a)``) --
    columns times ``scale``, their squared lengths into ``length``. Every
    row at once along the columns: independent sums. Returns the count."""
    a, b = info[1], info[2]
    if info[0] == RIGID:
        s, t = info[3], info[4]
        rx, ry, rz = pos[s, 0] - pos[t, 0], pos[s, 1] - pos[t, 1], pos[s, 2] - pos[t, 2]
        for i in range(6):
            length[m + i] = 0.0
        for j in range(n):
            u, v, w = M[b, 3, j], M[b, 4, j], M[b, 5, j]
            c0 = (M[a, 0, j] - M[b, 0, j] + (ry * w - rz * v)) * scale[j]
            c1 = (M[a, 1, j] - M[b, 1, j] + (rz * u - rx * w)) * scale[j]
            c2 = (M[a, 2, j] - M[b, 2, j] + (rx * v - ry * u)) * scale[j]
            c3, c4, c5 = (M[a, 3, j] - u) * scale[j], (M[a, 4, j] - v) * scale[j], (M[a, 5, j] - w) * scale[j]
            C[m, j], C[m + 1, j], C[m + 2, j], C[m + 3, j], C[m + 4, j], C[m + 5, j] = c0, c1, c2, c3, c4, c5
            length[m] += c0 * c0
            length[m + 1] += c1 * c1
            length[m + 2] += c2 * c2
            length[m + 3] += c3 * c3
            length[m + 4] += c4 * c4
            length[m + 5] += c5 * c5
        return 6
    F = rel_frames[info[5]]
    count = 0
    while count < 6 and dirs[count] >= 0:
        d = dirs[count]
        off, e0, e1, e2 = (0 if d < 3 else 3), F[d % 3, 0], F[d % 3, 1], F[d % 3, 2]
        acc = 0.0
        for j in range(n):
            c = (e0 * (M[b, off, j] - M[a, off, j]) + e1 * (M[b, off + 1, j] - M[a, off + 1, j])
                 + e2 * (M[b, off + 2, j] - M[a, off + 2, j])) * scale[j]
            C[m + count, j] = c
            acc += c * c
        length[m + count] = acc
        count += 1
    return count


@njit(cache=True)
def _closure_matrix(C, M, pos, rel_frames, q0, q1, closure_info, closure_dirs, scale, n, length, rank_tol):
    """C (m, n): the rows of closures q0 to q1 on their component's n tree
    unknowns, columns times ``scale``, rows of unit length or zero: the
    reference's ``_closure_matrix``; ``length`` (m,) scratch. Returns m.
    The tree maps are read whole: every column of the component's is
    written (:func:`_node_maps`)."""
    m = 0
    for q in range(q0, q1):
        m += _closure_rows(C, length, m, M, pos, rel_frames, closure_info[q], closure_dirs[q], scale, n)
    top = 0.0
    for i in range(m):
        length[i] = np.sqrt(length[i])
        top = max(top, length[i]) if np.isfinite(length[i]) else np.nan
    for i in range(m):  # round-off rows are zero (see the reference); not a number, all rows
        f = 1.0 / length[i] if length[i] > rank_tol * top else (0.0 if length[i] <= rank_tol * top else np.nan)
        for j in range(n):
            C[i, j] *= f
    return m


@njit(cache=True)
def _lu(A, s, perm):
    """``A[:s, :s] = L U`` in place (L unit lower) by Gaussian elimination
    with partial pivoting: row i of the factors is row ``perm[i]`` of A.
    False where a pivot column is zero (or not a number). Zero multipliers
    are skipped: the closing rows are sparse."""
    for i in range(s):
        perm[i] = i
    for j in range(s):
        p, big = j, abs(A[j, j])
        for i in range(j + 1, s):
            if abs(A[i, j]) > big:
                p, big = i, abs(A[i, j])
        if not big > 0.0:
            return False
        if p != j:
            for c in range(s):
                A[j, c], A[p, c] = A[p, c], A[j, c]
            perm[j], perm[p] = perm[p], perm[j]
        inv = 1.0 / A[j, j]
        for i in range(j + 1, s):
            if A[i, j] != 0.0:
                f = A[i, j] * inv
                A[i, j] = f
                for c in range(j + 1, s):
                    A[i, c] -= f * A[j, c]
    return True


@njit(cache=True)
def _lu_solve(LU, s, X, o, k):
    """``X[o:o + s, :k] ← A⁻¹ X`` by the factors of :func:`_lu`, the
    right-hand sides' rows already in the factors' order (row i from row
    ``perm[i]``). Row updates over all k columns at once (independent,
    vectorised), skipping the factors' zeros."""
    for j in range(s):
        for i in range(j + 1, s):
            f = LU[i, j]
            if f != 0.0:
                for c in range(k):
                    X[o + i, c] -= f * X[o + j, c]
    for j in range(s - 1, -1, -1):
        d = LU[j, j]
        for c in range(k):
            X[o + j, c] /= d
        for i in range(j):
            f = LU[i, j]
            if f != 0.0:
                for c in range(k):
                    X[o + i, c] -= f * X[o + j, c]


@njit(cache=True)
def _pivot_block(LU, A, rows, cols, s):
    """``LU[:s, :s] = A[rows[:s]][:, cols[:s]]``; its 1-norm, NaN unless
    every entry is finite."""
    norm, total = 0.0, 0.0
    for j in range(s):
        acc = 0.0
        for i in range(s):
            LU[i, j] = A[rows[i], cols[j]]
            acc += abs(LU[i, j])
        norm = max(norm, acc)
        total += acc
    return norm if np.isfinite(total) else np.nan


@njit(cache=True)
def _solve_pivots(LU, A, rows, cols, bounds, k, perm, X, clear_rank):
    """``X[:s, :k] = A_pp⁻¹ A_pf`` with ``A_pp = A[rows[:s]][:, cols[:s]]``,
    s = ``bounds[-1]``, block diagonal (block b from ``bounds[b]`` to
    ``bounds[b + 1]``), and ``A_pf`` the columns ``cols[s:s + k]`` of those
    rows; each block's inverse beside, ``X[block, k:k + its size]``. False
    unless A_pp is clearly regular: ``‖A_pp‖₁ ‖A_pp⁻¹‖₁`` below
    1/``clear_rank`` (the reference's rule; the norms of a block diagonal
    are its blocks' largest)."""
    s = bounds[bounds.size - 1]
    norm, inverse_norm = 0.0, 0.0
    for b in range(bounds.size - 1):
        o, size = bounds[b], bounds[b + 1] - bounds[b]
        block = _pivot_block(LU, A, rows[o:], cols[o:], size)
        if not (block == block and _lu(LU, size, perm)):
            return False
        norm = max(norm, block)
        for i in range(size):
            src = rows[o + perm[i]]
            for j in range(k):
                X[o + i, j] = A[src, cols[s + j]]
            for j in range(size):
                X[o + i, k + j] = 1.0 if perm[i] == j else 0.0
        _lu_solve(LU, size, X, o, k + size)
        for j in range(size):
            acc = 0.0
            for i in range(size):
                acc += abs(X[o + i, k + j])
            inverse_norm = max(inverse_norm, acc)
    return norm * inverse_norm < 1.0 / clear_rank


@njit(cache=True)
def _null_basis(Nt, C, m, n, r, rows, cols, bounds, scale, LU, perm, X, rank_tol, clear_rank):
    """Nt (n, k = n − r): the null basis ``scale·[−C_pp⁻¹ C_pf; I]`` of the
    closing rows C (m, n), pivots ``cols[:r]`` on the independent rows
    ``rows[:r]`` (blocks by ``bounds``), free columns ``cols[r:]``. False
    unless C_pp is clearly
    regular and the dependent rows ``rows[r:]`` hold on every column to
    ``rank_tol`` of its length: the reference's :func:`~pkmcli.fem.pivots.null_basis`."""
    k = n - r
    for i in range(n):
        for j in range(k):
            Nt[i, j] = 0.0
    if r > 0 and not _solve_pivots(LU, C, rows, cols, bounds, k, perm, X, clear_rank):
        return False
    for j in range(k):
        fj = cols[r + j]
        size = 1.0
        for i in range(r):
            size += X[i, j] * X[i, j]
        size = np.sqrt(size)
        for u in range(r, m):
            res = C[rows[u], fj]
            for i in range(r):
                res -= C[rows[u], cols[i]] * X[i, j]
            if not abs(res) <= rank_tol * size:
                return False
        for i in range(r):
            Nt[cols[i], j] = -scale[cols[i]] * X[i, j]
        Nt[fj, j] = scale[fj]
    return True


@njit(cache=True)
def _point_first(B, Nt, M, point, n, k, order, tree_nz_start, tree_nz_row, tree_nz_col, A, six, one_block, LU,
                 perm, X, clear_rank):
    """B (n, k): the basis Nt changed so that its first six unknowns are
    the point's DOFs ``A = M_point Nt`` (6, k), solved on the basis columns
    ``order[:6]``, and the others (``order[6:]``) leave the point in place;
    False unless that 6×6 block is clearly regular. The reference's
    :func:`~pkmcli.fem.pivots.point_first`; ``six`` is 0, ..., 5, ``one_block`` [0, 6]."""
    _map_times(A, M, point, Nt, k, tree_nz_start, tree_nz_row, tree_nz_col)
    # X = A_pp⁻¹ [A_pf  I]: the columns of B after the six, then A_pp⁻¹
    if not _solve_pivots(LU, A, six, order, one_block, k - 6, perm, X, clear_rank):
        return False
    for i in range(n):
        for j in range(6):  # B[:, :6] = Nt[:, pivots] A_pp⁻¹
            acc = 0.0
            for t in range(6):
                acc += Nt[i, order[t]] * X[t, k - 6 + j]
            B[i, j] = acc
        for j in range(6, k):  # B[:, j] = Nt[:, order[j]] − Nt[:, pivots] A_pp⁻¹ A[:, order[j]]
            acc = Nt[i, order[j]]
            for t in range(6):
                acc -= Nt[i, order[t]] * X[t, j - 6]
            B[i, j] = acc
    return True


@njit(cache=True)
def _map_times(out, M, s, X, k, tree_nz_start, tree_nz_row, tree_nz_col):
    """``out (6, k) = M_s X[:, :k]`` over slot s's tree pattern."""
    for i in range(6):
        for j in range(k):
            out[i, j] = 0.0
    for t in range(tree_nz_start[s], tree_nz_start[s + 1]):
        i, c = tree_nz_row[t], tree_nz_col[t]
        v = M[s, i, c]
        for j in range(k):
            out[i, j] += v * X[c, j]


@njit(cache=True)
def _change_maps(M, B, k, slots, tree_nz_start, tree_nz_row, tree_nz_col, T):
    """``M_v ← M_v B`` (k columns) for the slots v of ``slots``, over their
    tree patterns; T (6, k) scratch."""
    for s in slots:
        _map_times(T, M, s, B, k, tree_nz_start, tree_nz_row, tree_nz_col)
        for i in range(6):
            for j in range(k):
                M[s, i, j] = T[i, j]


@njit(cache=True)
def _loop_bases(M, pos, rel_frames, loop_dims, loop_start, closure_info, closure_dirs, row_order, col_order,
                col_scale, point_order, loop_slots, pivot_bounds, tree_nz_start, tree_nz_row, tree_nz_col,
                C, length, LU, perm, X, Nt, B, A, six, one_block, T, rank_tol, clear_rank):
    """The maps of the loop components' slots on their unknowns (closing
    relations eliminated, the point's DOFs first), from the tree maps in
    M; False unless every elimination is certain."""
    for c in range(loop_dims.shape[0]):
        n, k, r, point = loop_dims[c, 0], loop_dims[c, 1], loop_dims[c, 2], loop_dims[c, 3]
        q0, r0, c0, p0, s0, b0 = loop_start[c]
        q1, r1, c1, p1, s1, b1 = loop_start[c + 1]
        scale = col_scale[c0:c1]
        m = _closure_matrix(C, M, pos, rel_frames, q0, q1, closure_info, closure_dirs, scale, n, length, rank_tol)
        if not _null_basis(Nt, C, m, n, r, row_order[r0:r1], col_order[c0:c1], pivot_bounds[b0:b1], scale, LU, perm,
                           X, rank_tol, clear_rank):
            return False
        basis = Nt
        if point >= 0:
            if not _point_first(B, Nt, M, point, n, k, point_order[p0:p1], tree_nz_start, tree_nz_row, tree_nz_col,
                                A, six, one_block, LU, perm, X, clear_rank):
                return False
            basis = B
        _change_maps(M, basis, k, loop_slots[s0:s1], tree_nz_start, tree_nz_row, tree_nz_col, T)
    return True


@njit(cache=True)
def _gram_add(buf, Zt, width, depth, sign, k, pair_start, pair_dst):
    """Add ``sign · Zᵀ Z`` to the stored blocks: each entry i <= j < width
    of the Gram matrix of ``Zt`` (columns of Z as its rows, ``depth``
    entries each), by the precomputed positions of Gram matrix ``k`` (an
    element, or a step after the elements). Depths 6 (FACTOR_ROWS) and 8
    (UNROLLED) have each entry as one unrolled sum, which the compiler keeps
    in registers (docs/condensation.md). No fast-math anywhere in the
    kernels: the same bits whether the code was just compiled or loaded from
    numba's cache."""
    q = pair_start[k]
    if depth == FACTOR_ROWS:
        for i in range(width):
            a0, a1, a2, a3, a4, a5 = Zt[i, 0], Zt[i, 1], Zt[i, 2], Zt[i, 3], Zt[i, 4], Zt[i, 5]
            for j in range(i, width):
                buf[pair_dst[q]] += sign * (a0 * Zt[j, 0] + a1 * Zt[j, 1] + a2 * Zt[j, 2] + a3 * Zt[j, 3]
                                            + a4 * Zt[j, 4] + a5 * Zt[j, 5])
                q += 1
    elif depth == UNROLLED:
        for i in range(width):
            a0, a1, a2, a3 = Zt[i, 0], Zt[i, 1], Zt[i, 2], Zt[i, 3]
            a4, a5, a6, a7 = Zt[i, 4], Zt[i, 5], Zt[i, 6], Zt[i, 7]
            for j in range(i, width):
                buf[pair_dst[q]] += sign * ((a0 * Zt[j, 0] + a1 * Zt[j, 1] + a2 * Zt[j, 2] + a3 * Zt[j, 3])
                                            + (a4 * Zt[j, 4] + a5 * Zt[j, 5] + a6 * Zt[j, 6] + a7 * Zt[j, 7]))
                q += 1
    else:
        for i in range(width):
            for j in range(i, width):
                acc = 0.0
                for r in range(depth):
                    acc += Zt[i, r] * Zt[j, r]
                buf[pair_dst[q]] += sign * acc
                q += 1


@njit(cache=True)
def _assemble(buf, M, beam_frames, spring_frames, elem_kind, elem_index, elem_rows, elem_B, elem_v, elem_w,
              elem_same, elem_width, slot_size, nz_start, nz_row, nz_col, pair_start, pair_dst, Zt, BF):
    """The reduced stiffness into ``buf``: each element the Gram matrix of
    ``Z = B·blockdiag(F, F, F, F)·[M_v; M_w]`` (one set of columns when
    both nodes are in one component) over its components' blocks; Z is
    kept transposed, ``Zt`` (columns, FACTOR_ROWS)."""
    _fill(buf, 0.0)
    for e in range(elem_kind.size):
        F = beam_frames[elem_index[e]] if elem_kind[e] == BEAM else spring_frames[elem_index[e]]
        rows = elem_rows[e]
        for r in range(rows):
            for q in range(4):
                for l in range(3):
                    acc = 0.0
                    for j in range(3):
                        acc += elem_B[e, r, q, j] * F[j, l]
                    BF[r, 3 * q + l] = acc
        v, w = elem_v[e], elem_w[e]
        mv = slot_size[v]
        shift = 0 if elem_same[e] else mv
        width = elem_width[e]
        for c in range(width):
            for r in range(FACTOR_ROWS):
                Zt[c, r] = 0.0
        # Z = BF_v M_v + BF_w M_w over the maps' nonzero pattern (a few
        # entries per column: an identity and the joints' axes)
        for q in range(nz_start[v], nz_start[v + 1]):
            i, c = nz_row[q], nz_col[q]
            m = M[v, i, c]
            for r in range(rows):
                Zt[c, r] += BF[r, i] * m
        for q in range(nz_start[w], nz_start[w + 1]):
            i, c = nz_row[q], nz_col[q]
            m = M[w, i, c]
            for r in range(rows):
                Zt[shift + c, r] += BF[r, 6 + i] * m
        _gram_add(buf, Zt, width, FACTOR_ROWS, 1.0, e, pair_start, pair_dst)


@njit(cache=True)
def _eliminate(buf, block_size, block_offset, step_pivot, step_start, step_neighbours, n_elements,
               pair_start, pair_dst, original, L, W, Wt, pivot_ratio, empty_diagonal):
    """The block elimination of the plan in ``buf``; False as soon as a
    pivot is not certainly positive definite (:func:`pkmcli.fem.blocks.cholesky`'s rule)."""
    for k in range(step_pivot.size):
        p = step_pivot[k]
        s = block_size[p]
        op = block_offset[p, p]
        # Cholesky of the pivot, every pivot checked against its diagonal
        for j in range(s):
            a = buf[op + j * s + j]
            d = a
            for q in range(j):
                d -= L[j, q] * L[j, q]
            if not (d > pivot_ratio * abs(a) and a > empty_diagonal * abs(original[k, j])):
                return False
            lj = np.sqrt(d)
            L[j, j] = lj
            for i in range(j + 1, s):
                acc = buf[op + i * s + j]
                for q in range(j):
                    acc -= L[i, q] * L[j, q]
                L[i, j] = acc / lj
        # the panel [K_pn ...] over the neighbours, then W = L⁻¹ panel row by row
        col = 0
        for t in range(step_start[k], step_start[k + 1]):
            nb = step_neighbours[t]
            sn = block_size[nb]
            for i in range(s):
                for c in range(sn):
                    if p < nb:
                        W[i, col + c] = buf[block_offset[p, nb] + i * sn + c]
                    else:
                        W[i, col + c] = buf[block_offset[nb, p] + c * s + i]
            col += sn
        for i in range(s):
            for q in range(i):
                f = L[i, q]
                for c in range(col):
                    W[i, c] -= f * W[q, c]
            f = 1.0 / L[i, i]
            for c in range(col):
                W[i, c] *= f
        # K_NN −= Wᵀ W over the neighbours (W transposed, zero-padded to UNROLLED)
        depth = max(s, UNROLLED)
        for c in range(col):
            for i in range(s):
                Wt[c, i] = W[i, c]
            for i in range(s, depth):
                Wt[c, i] = 0.0
        _gram_add(buf, Wt, col, depth, -1.0, n_elements + k, pair_start, pair_dst)
    return True


@njit(cache=True)
def _stiffness(pos, beam_frames, rel_frames, spring_frames, node_slot, slot_size, slot_tree, roots, link_child,
               link_parent, link_kind, link_sign, link_relation, link_slave, link_master, link_free, link_column,
               elem_kind, elem_index, elem_rows, elem_B, elem_v, elem_w, elem_same, elem_width, nz_start, nz_row,
               nz_col, tree_nz_start, tree_nz_row, tree_nz_col, loop_dims, loop_start, closure_info, closure_dirs,
               row_order, col_order, col_scale, point_order, loop_slots, pivot_bounds,
               block_size, block_offset, buffer, step_pivot, step_start, step_neighbours,
               gram_width, pair_start, pair_dst, kept, pivot_ratio, empty_diagonal, rank_tol, clear_rank):
    P = pos.shape[0]
    K = np.full((P, 6, 6), np.nan)
    ok = np.zeros(P, dtype=np.bool_)
    M = np.zeros((slot_tree.size, 6, max(1, slot_tree.max())))
    rows_max = elem_B.shape[1]
    width = gram_width
    bmax = block_size.max()
    Zt = np.zeros((width, FACTOR_ROWS))
    Wt = np.zeros((width, max(bmax, UNROLLED)))
    BF = np.zeros((rows_max, 12))
    buf = np.zeros(buffer)
    L = np.zeros((bmax, bmax))
    W = np.zeros((bmax, width))
    original = np.zeros((step_pivot.size, bmax))
    ko = block_offset[kept, kept]
    # the loop components' scratch: closing rows (m, n), pivot block, bases (n, k)
    n_max, k_max, m_max = 1, 6, 1
    for c in range(loop_dims.shape[0]):
        n_max, k_max = max(n_max, loop_dims[c, 0]), max(k_max, loop_dims[c, 1])
        m_max = max(m_max, loop_start[c + 1, 1] - loop_start[c, 1])
    s_max = max(n_max, 6)
    C, length = np.zeros((m_max, n_max)), np.zeros(m_max)
    LU, perm = np.zeros((s_max, s_max)), np.zeros(s_max, np.int64)
    X, Nt, B = np.zeros((s_max, s_max + k_max)), np.zeros((n_max, k_max)), np.zeros((n_max, k_max))
    A, six, one_block, T = np.zeros((6, k_max)), np.arange(6), np.array([0, 6]), np.zeros((6, k_max))
    for p in range(P):
        _node_maps(M, pos[p], rel_frames[p], slot_tree, roots, link_child, link_parent, link_kind, link_sign,
                   link_relation, link_slave, link_master, link_free, link_column)
        if not _loop_bases(M, pos[p], rel_frames[p], loop_dims, loop_start, closure_info, closure_dirs, row_order,
                           col_order, col_scale, point_order, loop_slots, pivot_bounds, tree_nz_start, tree_nz_row,
                           tree_nz_col, C, length, LU, perm, X, Nt, B, A, six, one_block, T, rank_tol, clear_rank):
            continue
        _assemble(buf, M, beam_frames[p], spring_frames[p], elem_kind, elem_index, elem_rows, elem_B, elem_v,
                  elem_w, elem_same, elem_width, slot_size, nz_start, nz_row, nz_col, pair_start, pair_dst, Zt, BF)
        for k in range(step_pivot.size):
            b = step_pivot[k]
            s = block_size[b]
            for j in range(s):
                original[k, j] = buf[block_offset[b, b] + j * s + j]
        if not _eliminate(buf, block_size, block_offset, step_pivot, step_start, step_neighbours, elem_kind.size,
                          pair_start, pair_dst, original, L, W, Wt, pivot_ratio, empty_diagonal):
            continue
        for i in range(6):  # from the lower triangle
            for j in range(6):
                K[p, i, j] = buf[ko + max(i, j) * 6 + min(i, j)]
        ok[p] = True
    return K, ok


#: The compiled functions a caller runs (for checks of numba's cache).
KERNELS = (_stiffness,)
