"""The condensation of a :class:`~pkmcli.fem.reduced.ReducedModel` compiled
to machine code (numba), one pose after the other.

It computes what :meth:`ReducedModel.stiffness
<pkmcli.fem.reduced.ReducedModel.stiffness>` computes with NumPy over the
batch -- node maps along the relation trees, element Gram matrices, the
block elimination in the plan's order with the same certification of every
pivot -- but keeps each pose's numbers in cache instead of streaming every
intermediate array of the batch through memory. It covers reduced models
whose components are trees (no closing relations, the point the root of its
component) and whose pivots are definite (no idle motions); the NumPy code
is the reference and handles the rest.

Import this module only where numba may be imported (never on the path of
``pkm solve``); the compiled functions are cached on disk by numba.

Self-contained, as every kernel module: see :mod:`pkmcli.model.kernel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from pkmcli.fem import blocks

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
    reduced model by :func:`tables`.

    Node maps live in ``slots``: slot 0 is the ground's (zero columns, or
    the ground component's joint parameters), slot v + 1 graph node v's.
    Blocks (i, j), i <= j, are stored row-major in one buffer at
    ``block_offset[i, j]`` (−1: never coupled); of a diagonal block only
    its lower triangle is kept up to date (the elimination reads no other).
    """

    node_slot: np.ndarray  # (n,) slot of each graph node's map
    slot_size: np.ndarray  # (slots,) columns of the map (its component's size)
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


def tables(model) -> Tables:
    """The kernel's arrays of a reduced model that :func:`supports`."""
    from pkmcli.fem.graph import RelationKind
    from pkmcli.fem.reduced import ElementKind

    graph = model.graph
    n = graph.n_nodes
    fixed = np.asarray(graph.fixed, dtype=bool)
    slot = lambda v: 0 if v < 0 else v + 1  # noqa: E731  (GROUND = −1)
    node_slot = np.array([0 if fixed[v] else v + 1 for v in range(n)], dtype=np.int64)
    comp_of_slot = np.empty(n + 1, dtype=np.int64)
    ground = next(c for c, cp in enumerate(model.components) if cp.root < 0)
    comp_of_slot[0] = ground
    comp_of_slot[1:] = np.where(fixed, ground, model.comp_of)
    sizes = np.array([cp.size for cp in model.components], dtype=np.int64)
    slot_size = sizes[comp_of_slot]

    def columns(c):  # (block, position) of each unknown of component c
        return [(b, i - first) for b, first, end in model.components[c].blocks for i in range(first, end)]

    roots, child, parent, kind, sign, rel, slave, master, free, column = ([] for _ in range(10))
    for cp in model.components:
        if cp.root >= 0:
            roots.append(slot(cp.root))
        for lk in cp.links:
            r = graph.relations[lk.relation]
            child.append(slot(lk.node))
            parent.append(slot(lk.parent))
            rigid = r.kind is RelationKind.RIGID
            kind.append(RIGID if rigid else JOINT)
            sign.append(1.0 if lk.forward else -1.0)
            rel.append(lk.relation)
            slave.append(r.nodes[0] if rigid else 0)
            master.append(r.nodes[1] if rigid else 0)
            f = list(lk.free) + [-1] * (6 - len(lk.free))
            c = list(lk.params) + [-1] * (6 - len(lk.params))
            free.append(f)
            column.append(c)
    # which entries of each node map can be nonzero: the pattern of _node_maps
    size_max = max(1, int(slot_size.max()))
    nz = np.zeros((n + 1, 6, size_max), dtype=bool)
    for r in roots:
        nz[r, np.arange(6), np.arange(6)] = True
    for k in range(len(child)):
        nz[child[k]] = nz[parent[k]]
        if kind[k] == RIGID:
            nz[child[k], :3] |= nz[parent[k], 3:].any(axis=0)
        else:
            for d, col in zip(free[k], column[k]):
                if d >= 0:
                    nz[child[k], (0 if d < 3 else 3) + np.arange(3), col] = True
    nz_start = np.cumsum([0] + [int(nz[s_].sum()) for s_ in range(n + 1)])
    nz_row = np.concatenate([np.nonzero(nz[s_])[0] for s_ in range(n + 1)])
    nz_col = np.concatenate([np.nonzero(nz[s_])[1] for s_ in range(n + 1)])
    ekind, eindex, erows, eB, ev, ew, esame, ecols = ([] for _ in range(8))
    rows_max = FACTOR_ROWS
    if any(B.shape[0] > rows_max for *_, B in model.elements):
        raise ValueError("an element factor has more rows than a 12×12 matrix of rank 6")
    for (v, w), k, index, B in model.elements:
        cv, cw = model.comp_of[v], model.comp_of[w]
        if not (model.components[cv].size or model.components[cw].size):
            continue
        ekind.append(BEAM if k is ElementKind.BEAM else SPRING)
        eindex.append(index)
        erows.append(B.shape[0])
        padded = np.zeros((rows_max, 12))
        padded[: B.shape[0]] = B.reshape(B.shape[0], 12)
        eB.append(padded.reshape(rows_max, 4, 3))
        ev.append(node_slot[v])
        ew.append(node_slot[w])
        esame.append(cv == cw)
        ecols.append(columns(cv) + ([] if cv == cw else columns(cw)))
    nblocks = len(model.sizes)
    coupled = {(i, i) for i in range(nblocks)}
    for cols in ecols:
        bl = {b for b, _ in cols}
        coupled |= {(min(a, b), max(a, b)) for a in bl for b in bl}
    sblock, slocal, sstart = [], [], [0]
    for p, nbrs in model.plan.steps:  # fill-in, and the neighbours' columns
        bl = (p,) + nbrs
        coupled |= {(min(a, b), max(a, b)) for a in bl for b in bl}
        for b in nbrs:
            sblock += [b] * model.sizes[b]
            slocal += list(range(model.sizes[b]))
        sstart.append(len(sblock))
    offset = np.full((nblocks, nblocks), -1, dtype=np.int64)
    total = 0
    for i, j in sorted(coupled):
        offset[i, j] = total
        total += model.sizes[i] * model.sizes[j]
    starts = np.cumsum([0] + [len(nb_) for _, nb_ in model.plan.steps])
    gram_width = max([1] + [len(c) for c in ecols] + [b - a for a, b in zip(sstart[:-1], sstart[1:])])
    dst, pstart = [], [0]

    def pairs(cols):  # see _gram_add: the upper triangle into the stored blocks
        for i, (bi, li) in enumerate(cols):
            for j in range(i, len(cols)):
                bj, lj = cols[j]
                if bi < bj:
                    dst.append(offset[bi, bj] + li * model.sizes[bj] + lj)
                elif bi > bj:
                    dst.append(offset[bj, bi] + lj * model.sizes[bi] + li)
                else:  # the lower triangle of a diagonal block
                    dst.append(offset[bi, bi] + max(li, lj) * model.sizes[bi] + min(li, lj))
        pstart.append(len(dst))

    for cols in ecols:
        pairs(cols)
    for k in range(len(model.plan.steps)):
        pairs(list(zip(sblock[sstart[k] : sstart[k + 1]], slocal[sstart[k] : sstart[k + 1]])))
    as_int = lambda x: np.array(x, dtype=np.int64).reshape(-1)  # noqa: E731
    return Tables(
        node_slot=node_slot, slot_size=slot_size, roots=as_int(roots),
        link_child=as_int(child), link_parent=as_int(parent), link_kind=as_int(kind),
        link_sign=np.array(sign, dtype=float), link_relation=as_int(rel), link_slave=as_int(slave),
        link_master=as_int(master), link_free=np.array(free, dtype=np.int64).reshape(-1, 6),
        link_column=np.array(column, dtype=np.int64).reshape(-1, 6),
        elem_kind=as_int(ekind), elem_index=as_int(eindex), elem_rows=as_int(erows),
        elem_B=np.array(eB, dtype=float).reshape(-1, rows_max, 4, 3), elem_v=as_int(ev), elem_w=as_int(ew),
        elem_same=np.array(esame, dtype=np.bool_), elem_width=as_int([len(c) for c in ecols]),
        nz_start=as_int(nz_start), nz_row=as_int(nz_row), nz_col=as_int(nz_col),

        block_size=np.array(model.sizes, dtype=np.int64), block_offset=offset, buffer=int(total),
        step_pivot=as_int([p for p, _ in model.plan.steps]), step_start=as_int(starts),
        step_neighbours=as_int([b for _, nb_ in model.plan.steps for b in nb_]),
        gram_width=int(gram_width), pair_start=as_int(pstart), pair_dst=as_int(dst), kept=int(model.kept),
    )


def supports(model) -> bool:
    """Whether the kernel computes this reduced model: every component a
    tree rooted at its own first node, every pivot definite."""
    return not model.ranks and all(not cp.closures and not cp.through_point for cp in model.components)


def stiffness(t: Tables, positions, beam_frames, relation_frames, spring_frames) -> tuple[np.ndarray, np.ndarray]:
    """(P, 6, 6) the point's stiffness, and which poses (P,) were
    condensed with certainty, for a batch of geometries (see
    :class:`~pkmcli.fem.reduced.Geometry`)."""
    P = positions.shape[0]

    def frames(F):  # (P, k, 3, 3), also for k = 0
        return np.ascontiguousarray(F, dtype=float).reshape(P, F.shape[1] if F.size else 0, 3, 3)

    return _stiffness(
        np.ascontiguousarray(positions, dtype=float), frames(beam_frames), frames(relation_frames), frames(spring_frames),
        t.node_slot, t.slot_size, t.roots, t.link_child, t.link_parent, t.link_kind, t.link_sign,
        t.link_relation, t.link_slave, t.link_master, t.link_free, t.link_column,
        t.elem_kind, t.elem_index, t.elem_rows, t.elem_B, t.elem_v, t.elem_w, t.elem_same, t.elem_width,
        t.nz_start, t.nz_row, t.nz_col, t.block_size, t.block_offset, t.buffer, t.step_pivot, t.step_start, t.step_neighbours,
        t.gram_width, t.pair_start, t.pair_dst, t.kept,
        # the reference's thresholds, as arguments: numba would freeze them in its cache
        blocks.PIVOT_RATIO, blocks.EMPTY_DIAGONAL,
    )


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
def _node_maps(M, pos, rel_frames, slot_size, roots, link_child, link_parent, link_kind, link_sign,
               link_relation, link_slave, link_master, link_free, link_column):
    """M (slots, 6, size_max): every node's DOFs from its component's
    unknowns, along the relation trees (see :mod:`pkmcli.fem.reduced`)."""
    _fill(M, 0.0)
    for r in roots:
        for i in range(6):
            M[r, i, i] = 1.0
    for k in range(link_child.size):
        c, p, m = link_child[k], link_parent[k], slot_size[link_child[k]]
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
def _gram_add(buf, Zt, width, depth, sign, k, pair_start, pair_dst):
    """Add ``sign · Zᵀ Z`` to the stored blocks: each entry i <= j < width
    of the Gram matrix of ``Zt`` (columns of Z as its rows, ``depth``
    entries each), by the precomputed positions of Gram matrix ``k`` (an
    element, or a step after the elements). Depths 6 (FACTOR_ROWS) and 8
    (UNROLLED) have each entry as one unrolled sum, twice as fast as loops
    at these sizes. No fast-math anywhere in the kernels: the same bits
    whether the code was just compiled or loaded from numba's cache."""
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
def _stiffness(pos, beam_frames, rel_frames, spring_frames, node_slot, slot_size, roots, link_child, link_parent,
               link_kind, link_sign, link_relation, link_slave, link_master, link_free, link_column,
               elem_kind, elem_index, elem_rows, elem_B, elem_v, elem_w, elem_same, elem_width, nz_start, nz_row,
               nz_col, block_size, block_offset, buffer, step_pivot, step_start, step_neighbours,
               gram_width, pair_start, pair_dst, kept, pivot_ratio, empty_diagonal):
    P = pos.shape[0]
    K = np.full((P, 6, 6), np.nan)
    ok = np.zeros(P, dtype=np.bool_)
    size_max = max(1, slot_size.max())
    M = np.zeros((slot_size.size, 6, size_max))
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
    for p in range(P):
        _node_maps(M, pos[p], rel_frames[p], slot_size, roots, link_child, link_parent, link_kind, link_sign,
                   link_relation, link_slave, link_master, link_free, link_column)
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
