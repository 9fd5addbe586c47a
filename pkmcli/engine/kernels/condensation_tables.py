"""The tables of the compiled condensation (:mod:`.condensation`): the
integer and constant arrays of a :class:`~pkmcli.fem.reduced.ReducedModel`
that the kernel runs on, built once per model from its public attributes.

Built only where the kernel runs (it imports the kernel's constants, and
with them numba), never on the path of ``pkm solve``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from pkmcli.engine.kernels.condensation import BEAM, FACTOR_ROWS, JOINT, RIGID, SPRING, Tables
from pkmcli.fem.graph import RelationKind
from pkmcli.fem.reduced import ElementKind, ReducedModel
from pkmcli.fem.trees import GROUND, column_scale


def _link_arrays(model: ReducedModel, slot) -> dict[str, list]:
    """The roots and the links of every component's relation tree, in the
    order of :func:`_node_maps` (parents first)."""
    out: dict[str, list] = {key: [] for key in ("roots", "child", "parent", "kind", "sign", "rel", "slave", "master", "free", "column")}
    for cp in model.components:
        if cp.root != GROUND:
            out["roots"].append(slot(cp.root))
        for lk in cp.links:
            r = model.graph.relations[lk.relation]
            rigid = r.kind is RelationKind.RIGID
            out["child"].append(slot(lk.node))
            out["parent"].append(slot(lk.parent))
            out["kind"].append(RIGID if rigid else JOINT)
            out["sign"].append(1.0 if lk.forward else -1.0)
            out["rel"].append(lk.relation)
            out["slave"].append(r.nodes[0] if rigid else 0)
            out["master"].append(r.nodes[1] if rigid else 0)
            out["free"].append(list(lk.free) + [-1] * (6 - len(lk.free)))
            out["column"].append(list(lk.params) + [-1] * (6 - len(lk.params)))
    return out


def _tree_pattern(slots: int, width: int, lk: dict[str, list]) -> np.ndarray:
    """(slots, 6, width) which entries of each tree map can be nonzero: the
    pattern of :func:`_node_maps`."""
    nz = np.zeros((slots, 6, width), dtype=bool)
    for r in lk["roots"]:
        nz[r, np.arange(6), np.arange(6)] = True
    for k, (c, p) in enumerate(zip(lk["child"], lk["parent"])):
        nz[c] = nz[p]
        if lk["kind"][k] == RIGID:
            nz[c, :3] |= nz[p, 3:].any(axis=0)
        else:
            for d, col in zip(lk["free"][k], lk["column"][k]):
                if d >= 0:
                    nz[c, (0 if d < 3 else 3) + np.arange(3), col] = True
    return nz


def _pattern_arrays(nz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A pattern (slots, 6, width) as start (slots + 1,), row and column of
    its entries, slot after slot."""
    where = [np.nonzero(m) for m in nz]
    start = np.cumsum([0] + [w[0].size for w in where])
    return (np.asarray(start, dtype=np.int64), np.concatenate([w[0] for w in where]).astype(np.int64),
            np.concatenate([w[1] for w in where]).astype(np.int64))


def _pivot_blocks(pattern: np.ndarray, rows: tuple[int, ...], cols: tuple[int, ...]):
    """The pivot rows and columns of a loop component grouped into the
    diagonal blocks of C_pp (the connected components of its pattern,
    ``pattern`` (m, n) C's), and the blocks' bounds [0, ..., r]: the kernel
    factors them one by one (a parallel robot's legs)."""
    r = len(rows)
    i, j = np.nonzero(pattern[np.ix_(rows, cols)])
    graph = coo_matrix((np.ones(i.size), (i, r + j)), shape=(2 * r, 2 * r))
    label = connected_components(graph, directed=False)[1]
    order = sorted(set(label[:r]), key=lambda g: np.flatnonzero(label[:r] == g)[0])
    block_rows = [[rows[k] for k in range(r) if label[k] == g] for g in order]
    block_cols = [[cols[k] for k in range(r) if label[r + k] == g] for g in order]
    if any(len(a) != len(b) for a, b in zip(block_rows, block_cols)):
        raise ValueError("the pivot block of the closing rows is structurally singular")
    bounds = np.cumsum([0] + [len(b) for b in block_rows])
    return [x for b in block_rows for x in b], [x for b in block_cols for x in b], list(bounds)


def _loop_arrays(model: ReducedModel, slot, used: set[int], nz: np.ndarray) -> dict[str, Any]:
    """The arrays of the loop components (see :class:`Tables`); ``nz``, the
    tree pattern, becomes the pattern of the changed maps (every column of
    each row a tree map reaches) on the slots of ``used``."""
    graph = model.graph
    tree = nz.copy()
    dims, info, dirs, rows, cols, scale, point, slots, bounds = ([] for _ in range(9))
    start = [[0, 0, 0, 0, 0, 0]]
    for c, cp in enumerate(model.components):
        pv = cp.pivots
        if pv is None:
            continue
        dims.append([cp.tree_size, cp.size, len(pv.rows), slot(model.point) if cp.through_point else -1])
        pattern = []  # of C: a closure's rows may reach every column its two nodes' maps do
        for k in cp.closures:
            rel = graph.relations[k]
            a, b = rel.nodes
            sa, sb = slot(GROUND if graph.fixed[a] else a), slot(GROUND if graph.fixed[b] else b)
            info.append([RIGID if rel.kind is RelationKind.RIGID else JOINT, sa, sb, a, b, k])
            dirs.append(list(rel.directions) + [-1] * (6 - len(rel.directions)))
            reach = (tree[sa] | tree[sb]).any(axis=0)[: cp.tree_size]
            pattern += [reach] * (6 if rel.kind is RelationKind.RIGID else len(rel.directions))
        pivot_rows, pivot_cols, block = _pivot_blocks(np.array(pattern).reshape(-1, cp.tree_size), pv.rows, pv.pivots)
        rows += pivot_rows + list(pv.dependent)
        cols += pivot_cols + list(pv.free)
        bounds += block
        scale += list(column_scale(cp, model.length))
        point += list(pv.point_pivots) + list(pv.point_free)
        members = [s_ for s_ in sorted(used) if model.comp_of[s_ - 1] == c]
        slots += members
        for s_ in members:
            nz[s_] = nz[s_].any(axis=1)[:, None] & (np.arange(nz.shape[2]) < cp.size)[None, :]
        start.append([len(info), len(rows), len(cols), len(point), len(slots), len(bounds)])
    as_int = lambda x, w=None: np.array(x, dtype=np.int64).reshape(-1, w) if w else np.array(x, dtype=np.int64)  # noqa: E731
    return dict(loop_dims=as_int(dims, 4), loop_start=as_int(start, 6), closure_info=as_int(info, 6),
                closure_dirs=as_int(dirs, 6), row_order=as_int(rows), col_order=as_int(cols),
                col_scale=np.array(scale, dtype=float), point_order=as_int(point), loop_slots=as_int(slots),
                pivot_bounds=as_int(bounds))


def _element_arrays(model: ReducedModel, node_slot) -> tuple[dict[str, Any], list[list[tuple[int, int]]]]:
    """The elements' arrays of :class:`Tables`, and each element's columns
    as (block, position) pairs."""
    def columns(c):  # (block, position) of each unknown of component c
        return [(b, i - first) for b, first, end in model.components[c].blocks for i in range(first, end)]

    if any(B.shape[0] > FACTOR_ROWS for *_, B in model.elements):
        raise ValueError("an element factor has more rows than a 12×12 matrix of rank 6")
    ekind, eindex, erows, eB, ev, ew, esame, ecols = ([] for _ in range(8))
    for (v, w), k, index, B in model.elements:
        cv, cw = model.comp_of[v], model.comp_of[w]
        if not (model.components[cv].size or model.components[cw].size):
            continue
        ekind.append(BEAM if k is ElementKind.BEAM else SPRING)
        eindex.append(index)
        erows.append(B.shape[0])
        padded = np.zeros((FACTOR_ROWS, 12))
        padded[: B.shape[0]] = B.reshape(B.shape[0], 12)
        eB.append(padded.reshape(FACTOR_ROWS, 4, 3))
        ev.append(node_slot[v])
        ew.append(node_slot[w])
        esame.append(cv == cw)
        ecols.append(columns(cv) + ([] if cv == cw else columns(cw)))
    as_int = lambda x: np.array(x, dtype=np.int64).reshape(-1)  # noqa: E731
    return dict(
        elem_kind=as_int(ekind), elem_index=as_int(eindex), elem_rows=as_int(erows),
        elem_B=np.array(eB, dtype=float).reshape(-1, FACTOR_ROWS, 4, 3), elem_v=as_int(ev), elem_w=as_int(ew),
        elem_same=np.array(esame, dtype=np.bool_), elem_width=as_int([len(c) for c in ecols]),
    ), ecols


def _block_arrays(model: ReducedModel, ecols: list[list[tuple[int, int]]]) -> dict[str, Any]:
    """The block buffer's layout, the plan's steps and where each entry of
    each Gram matrix (elements, then steps) goes (see :class:`Tables`)."""
    sizes = model.sizes
    nblocks = len(sizes)
    coupled = {(i, i) for i in range(nblocks)}
    for cols in ecols:
        bl = {b for b, _ in cols}
        coupled |= {(min(a, b), max(a, b)) for a in bl for b in bl}
    sblock, slocal, sstart = [], [], [0]
    for p, nbrs in model.plan.steps:  # fill-in, and the neighbours' columns
        step_blocks = (p,) + nbrs
        coupled |= {(min(a, b), max(a, b)) for a in step_blocks for b in step_blocks}
        for b in nbrs:
            sblock += [b] * sizes[b]
            slocal += list(range(sizes[b]))
        sstart.append(len(sblock))
    offset = np.full((nblocks, nblocks), -1, dtype=np.int64)
    total = 0
    for i, j in sorted(coupled):
        offset[i, j] = total
        total += sizes[i] * sizes[j]
    dst, pstart = [], [0]

    def pairs(cols):  # see _gram_add: the upper triangle into the stored blocks
        for i, (bi, li) in enumerate(cols):
            for j in range(i, len(cols)):
                bj, lj = cols[j]
                if bi < bj:
                    dst.append(offset[bi, bj] + li * sizes[bj] + lj)
                elif bi > bj:
                    dst.append(offset[bj, bi] + lj * sizes[bi] + li)
                else:  # the lower triangle of a diagonal block
                    dst.append(offset[bi, bi] + max(li, lj) * sizes[bi] + min(li, lj))
        pstart.append(len(dst))

    for cols in ecols:
        pairs(cols)
    for k in range(len(model.plan.steps)):
        pairs(list(zip(sblock[sstart[k] : sstart[k + 1]], slocal[sstart[k] : sstart[k + 1]])))
    as_int = lambda x: np.array(x, dtype=np.int64).reshape(-1)  # noqa: E731
    return dict(
        block_size=np.array(sizes, dtype=np.int64), block_offset=offset, buffer=int(total),
        step_pivot=as_int([p for p, _ in model.plan.steps]),
        step_start=as_int(np.cumsum([0] + [len(nb_) for _, nb_ in model.plan.steps])),
        step_neighbours=as_int([b for _, nb_ in model.plan.steps for b in nb_]),
        gram_width=int(max([1] + [len(c) for c in ecols] + [b - a for a, b in zip(sstart[:-1], sstart[1:])])),
        pair_start=as_int(pstart), pair_dst=as_int(dst), kept=int(model.kept),
    )


def tables(model: ReducedModel) -> Tables:
    """The kernel's arrays of a reduced model that :func:`supports`."""
    graph = model.graph
    n = graph.n_nodes
    fixed = np.asarray(graph.fixed, dtype=bool)
    slot = lambda v: 0 if v == GROUND else v + 1  # noqa: E731
    node_slot = np.array([0 if fixed[v] else v + 1 for v in range(n)], dtype=np.int64)
    ground = next(c for c, cp in enumerate(model.components) if cp.root == GROUND)
    comp_of_slot = np.concatenate([[ground], np.where(fixed, ground, model.comp_of)])
    slot_size = np.array([cp.size for cp in model.components], dtype=np.int64)[comp_of_slot]
    slot_tree = np.array([cp.tree_size for cp in model.components], dtype=np.int64)[comp_of_slot]
    lk = _link_arrays(model, slot)
    nz = _tree_pattern(n + 1, max(1, int(slot_tree.max())), lk)
    tree_nz = _pattern_arrays(nz)
    elements, ecols = _element_arrays(model, node_slot)
    used = {int(s_) for s_ in np.concatenate([elements["elem_v"], elements["elem_w"]]) if s_ > 0}
    loops = _loop_arrays(model, slot, used, nz)
    nz_start, nz_row, nz_col = _pattern_arrays(nz)
    as_int = lambda x: np.array(x, dtype=np.int64).reshape(-1)  # noqa: E731
    return Tables(
        node_slot=node_slot, slot_size=slot_size, slot_tree=slot_tree, roots=as_int(lk["roots"]),
        link_child=as_int(lk["child"]), link_parent=as_int(lk["parent"]), link_kind=as_int(lk["kind"]),
        link_sign=np.array(lk["sign"], dtype=float), link_relation=as_int(lk["rel"]),
        link_slave=as_int(lk["slave"]), link_master=as_int(lk["master"]),
        link_free=np.array(lk["free"], dtype=np.int64).reshape(-1, 6),
        link_column=np.array(lk["column"], dtype=np.int64).reshape(-1, 6),
        nz_start=nz_start, nz_row=nz_row, nz_col=nz_col,
        tree_nz_start=tree_nz[0], tree_nz_row=tree_nz[1], tree_nz_col=tree_nz[2],
        **elements, **loops, **_block_arrays(model, ecols),
    )


def supports(model: ReducedModel) -> bool:
    """Whether the kernel computes this reduced model: every pivot definite
    (loop components change their unknowns per pose, as the reference)."""
    return not model.ranks
