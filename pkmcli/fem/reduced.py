"""The node graph with its exact relations eliminated, condensed onto one
node, for a batch of geometries sharing one topology.

Relations (joints and rigid bodies, eq. 7–12) are eliminated by
substitution instead of multipliers: along a spanning tree of the relation
graph each node's DOFs are written in terms of its component's root node and
the free directions of the joints on the way,

* joint, node b from node a: ``ΔX_b = ΔX_a + Σ_free φ_d g_d`` where
  ``g_d`` is joint-frame direction d (translation or rotation part),
* rigid body, slave from master: ``ΔX_s = [[I, −[r]×], [0, I]] ΔX_m``,

so that ``ΔX_v = M_v y_c`` with ``y_c`` the unknowns of component c (its
root's six DOFs, none for a ground component, then the joint parameters).
The elements (beams, joint springs) are assembled on these unknowns, which
gives a positive (semi)definite block-sparse matrix whose condensation
onto the point's root block (:mod:`pkmcli.fem.blocks`) is the Cartesian
stiffness of eq. 31, the Lagrange solution of :mod:`pkmcli.fem.solve`.
Relations that close a loop (a rigid loop closed by exact joints) restrict a
component's unknowns to the null space of their rows; in a component with
such loops, or in which the point is not the root, the unknowns are then
changed so that the point's six DOFs come first. Both changes are
eliminations with pivots chosen once, in the graph's own geometry (QR with
column pivoting, :class:`Pivots`): per geometry they cost an r×r and a
6×6 solve, certified by their condition numbers, instead of two SVDs. The
condensed stiffness does not depend on the basis.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pkmcli.fem import blocks
from pkmcli.fem.beam import beam_factor
from pkmcli.fem.frames import extent, skew
from pkmcli.fem.graph import NodeGraph, RelationKind
from pkmcli.fem.pivots import CLEAR_RANK, RANK_TOL, Pivots, null_basis, pivot_columns, point_first
from pkmcli.fem.relations import joint_rows, rigid_rows
from pkmcli.fem.trees import GROUND, Component, column_scale, relation_trees

#: Batches up to this size are condensed as dense matrices (fewer, larger
#: operations); larger ones block by block.
DENSE_BATCH = 8
#: ... when the reduced system has at most this many unknowns (a dense
#: Cholesky costs n³/3: a finely meshed structure goes block by block).
DENSE_SIZE = 400


class ElementKind(enum.Enum):
    """Where an element's frame comes from."""

    BEAM = "beam"  # Geometry.beam_frames
    SPRING = "spring"  # Geometry.spring_frames


class Unsupported(Exception):
    """The structure needs the general solver (:mod:`pkmcli.fem.solve`)."""


@dataclass(frozen=True)
class Geometry:
    """A batch of P geometries of one node graph, SI, world axes.

    positions : (P, n, 3) nodes. beam_frames : (P, beams, 3, 3) rows the
    local axes of each beam element. relation_frames : (P, relations, 3, 3)
    joint frames (identity for rigid-body relations). spring_frames :
    (P, springs, 3, 3).
    """

    positions: np.ndarray
    beam_frames: np.ndarray
    relation_frames: np.ndarray
    spring_frames: np.ndarray


class Element(NamedTuple):
    """A beam or a joint spring: its two graph ``nodes`` (v, w), which
    frames it takes (``kind``), its ``number`` among the beams or springs,
    and the factor ``B`` (rows, 12) of its 12×12 local matrix ``Bᵀ B``."""

    nodes: tuple[int, int]
    kind: ElementKind
    number: int
    B: np.ndarray


@dataclass(frozen=True)
class _Group:
    """Elements computed together: same kind, factor rows and component
    shapes. ``v``, ``w`` their nodes, ``index`` into the beams or springs,
    ``B`` (E, rows, 4, 3) their factors, ``blocks_v``/``blocks_w`` the
    blocks of each element's two components."""

    kind: ElementKind
    same: bool
    segs_v: tuple[tuple[int, int], ...]
    segs_w: tuple[tuple[int, int], ...]
    v: tuple[int, ...]
    w: tuple[int, ...]
    index: np.ndarray
    B: np.ndarray
    blocks_v: tuple[tuple[int, ...], ...]
    blocks_w: tuple[tuple[int, ...], ...]


def relation_rows(rel, frames: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Rows (P, r, 12) of relation ``rel`` at a batch of geometries: its
    joint ``frames`` (P, 3, 3) or its nodes' ``positions`` (P, n, 3)."""
    if rel.kind is RelationKind.RIGID:
        slave, master = rel.nodes
        return rigid_rows(positions[:, slave], positions[:, master])
    return joint_rows(frames, rel.directions)


def geometry_of(graphs: list[NodeGraph]) -> Geometry:
    """The batch of geometries of node graphs of one topology (the graph's
    own, or graphs of solved poses)."""
    def frames(items):
        return np.array([[x.frame for x in it] for it in items]).reshape(len(graphs), -1, 3, 3)

    return Geometry(positions=np.array([g.positions for g in graphs]),
                    beam_frames=frames([g.beams for g in graphs]),
                    relation_frames=frames([g.relations for g in graphs]),
                    spring_frames=frames([g.springs for g in graphs]))


def _element_factors(graph: NodeGraph) -> list[Element]:
    """The elements, beams and springs, with the factor B of each one's
    ``Bᵀ B`` in its local frame, so that its reduced matrix is the Gram
    matrix of ``B P T``."""
    out = []
    for k, beam in enumerate(graph.beams):
        B = beam_factor(beam.E, beam.G, beam.A, beam.Iy, beam.Iz, beam.J, beam.length)
        out.append(Element(beam.nodes, ElementKind.BEAM, k, B))
    for k, spring in enumerate(graph.springs):
        # [[D, −D], [−D, D]] = Bᵀ B with B = √D [−I, I], one row per stiff direction
        stiff = np.asarray(spring.stiffness, dtype=float)
        rows = np.flatnonzero(stiff > 0)
        B = np.zeros((rows.size, 12))
        B[np.arange(rows.size), rows] = -np.sqrt(stiff[rows])
        B[np.arange(rows.size), 6 + rows] = np.sqrt(stiff[rows])
        out.append(Element(spring.nodes, ElementKind.SPRING, k, B))
    return out


class ReducedModel:
    """Topology and constants of a node graph, condensed onto ``point``.

    Raises :class:`Unsupported` when the point is held (a ground node, or
    held by relations in some direction), when closing relations are not
    clearly independent, or when the reference geometry cannot be condensed
    by the block elimination.

    Public, read-only after construction (the compiled condensation builds
    its tables from them, :mod:`pkmcli.engine.condensation`): ``graph`` and
    ``point``; ``components`` (:class:`~pkmcli.fem.trees.Component`, their
    tree ``links``, closing relations, ``pivots`` and ``blocks``) and
    ``comp_of`` (each node's component; ground nodes the ground's);
    ``length`` the structure's size (:func:`~pkmcli.fem.trees.column_scale`);
    ``elements`` (:class:`Element`); the reduced system's blocks ``sizes``,
    the point's block ``kept`` and the elimination ``plan``
    (:func:`pkmcli.fem.blocks.plan`); ``ranks``: the pivots that are
    singular in the graph's own geometry (idle motions), with their rank.
    """

    def __init__(self, graph: NodeGraph, point: int):
        if graph.fixed[point]:
            raise Unsupported("the point is a ground node")
        self.graph = graph
        self.point = point
        self.components, self.comp_of = relation_trees(graph, point)
        self.length = extent(graph.positions)
        self.components = self._sized_components()
        sizes = [0] * sum(len(cp.blocks) for cp in self.components)
        for cp in self.components:
            for b, s, e in cp.blocks:
                sizes[b] = e - s
        self.sizes = tuple(sizes)
        self.kept = self.components[self.comp_of[point]].blocks[0][0]
        self.elements = _element_factors(graph)
        self.plan = self._elimination_plan()
        self.groups = self._group_elements()
        self._dense_flat: np.ndarray | None = None
        # the dense order for small batches: the kept block last
        order = [b for b in range(len(self.sizes)) if b != self.kept] + [self.kept]
        offs = np.cumsum([0] + [self.sizes[b] for b in order])
        self.offsets = {b: int(offs[i]) for i, b in enumerate(order)}
        self.n = int(offs[-1])
        self.ranks = self._reference_ranks()

    def _sized_components(self) -> list[Component]:
        """The components with their independent unknowns -- with closing
        relations, or the point not the root, by the pivots of their
        eliminations chosen in the graph's own geometry -- and their blocks:
        the point's component its six DOFs, then the rest."""
        ref = self._reference_geometry()
        n_blocks = 0
        final = []
        for c, cp in enumerate(self.components):
            size = cp.tree_size
            if cp.closures or cp.through_point:
                cp = self._choose_pivots(c, ref)
                assert cp.pivots is not None  # chosen just now
                size = len(cp.pivots.free)
            if c == self.comp_of[self.point]:
                parts = [(n_blocks, 0, 6)] + ([(n_blocks + 1, 6, size)] if size > 6 else [])
            else:
                parts = [(n_blocks, 0, size)] if size else []
            n_blocks += len(parts)
            final.append(dataclasses.replace(cp, size=size, blocks=tuple(parts)))
        return final

    def _elimination_plan(self) -> blocks.Plan:
        """The block elimination's order: the blocks the elements couple."""
        pairs = set()
        for (v, w), *_ in self.elements:
            bl = [b for c in {self.comp_of[v], self.comp_of[w]} for b, _, _ in self.components[c].blocks]
            pairs |= {(min(a, b), max(a, b)) for a in bl for b in bl}
        return blocks.plan(self.sizes, pairs, self.kept)

    # -- numbers ---------------------------------------------------------------------
    def _tree_maps(self, c: int, geo: Geometry) -> dict[int, np.ndarray]:
        """M_v (P, 6, tree size) for the nodes of component ``c``, GROUND
        included, along its spanning tree."""
        cp = self.components[c]
        P = geo.positions.shape[0]
        eye = np.eye(6)
        base = np.zeros((P, 6, cp.tree_size))
        if cp.root != GROUND:
            base[:, :, :6] = eye
        M = {cp.root: base}
        for lk in cp.links:
            rel = self.graph.relations[lk.relation]
            Mu = M[lk.parent]
            if rel.kind is RelationKind.RIGID:
                slave, master = rel.nodes
                r = geo.positions[:, slave] - geo.positions[:, master]
                X = np.broadcast_to(eye, (P, 6, 6)).copy()
                # slave from master: dP_s = dP_m − r × δ_m; the inverse: + r × δ_s
                X[:, :3, 3:] = skew(r) if lk.forward else -skew(r)
                Mv = X @ Mu
            else:
                F = geo.relation_frames[:, lk.relation]
                Mv = Mu.copy()
                sign = 1.0 if lk.forward else -1.0
                for col, d in zip(lk.params, lk.free):
                    off = 0 if d < 3 else 3
                    Mv[:, off : off + 3, col] += sign * F[:, d % 3]
            M[lk.node] = Mv
        return M

    def _closure_matrix(self, c: int, geo: Geometry, M: dict[int, np.ndarray]) -> np.ndarray:
        """(P, m, tree size) the rows of component ``c``'s closing relations
        on its tree unknowns, columns scaled (:func:`~pkmcli.fem.trees.column_scale`), each
        row of unit length -- but rows of round-off, :data:`RANK_TOL` of the
        longest or less, which are zero: a loop's rows that vanish in the
        graph's own axes (two parallel hinges hold no translation) are
        round-off in turned ones, and made unit they would be independent
        noise."""
        cp = self.components[c]
        vert = lambda v: GROUND if self.graph.fixed[v] else v  # noqa: E731
        rows = []
        for k in cp.closures:
            rel = self.graph.relations[k]
            a, b = (vert(v) for v in rel.nodes)
            R = relation_rows(rel, geo.relation_frames[:, k], geo.positions)
            rows.append(R[:, :, :6] @ M[a] + R[:, :, 6:] @ M[b])
        C = np.concatenate(rows, axis=1) * column_scale(self.components[c], self.length)
        length = np.linalg.norm(C, axis=2, keepdims=True)
        tol = RANK_TOL * length.max(axis=1, keepdims=True)  # not a number: every row
        return C / np.where(length > tol, length, np.where(length <= tol, np.inf, np.nan))

    def _choose_pivots(self, c: int, geo: Geometry) -> Component:
        """Component ``c`` with the pivots of its eliminations, chosen in
        the one geometry ``geo`` (the reference): the rank of the closing
        rows by their singular values (clearly r, else Unsupported), r
        independent rows and their r pivot columns, then the six basis
        columns the point's DOFs are solved for, each by
        :func:`pivot_columns`. Unsupported where these eliminations cannot
        be certified in ``geo`` itself."""
        cp = self.components[c]
        M = self._tree_maps(c, geo)
        scale = column_scale(self.components[c], self.length)
        pv = Pivots((), (), (), tuple(range(cp.tree_size)), (), ())
        N = np.diag(scale)[None]
        if cp.closures:
            C = self._closure_matrix(c, geo, M)
            sv = np.linalg.svd(C[0], compute_uv=False)
            top = max(sv[0], 1e-300)
            if np.any((sv > RANK_TOL * top) & (sv < CLEAR_RANK * top)):
                raise Unsupported("the closing relations are not clearly independent")
            r = int(np.sum(sv > RANK_TOL * top))
            rows, dependent = pivot_columns(C[0].T, r)
            pivots, free = pivot_columns(C[0, list(rows)], r)
            pv = dataclasses.replace(pv, rows=rows, dependent=dependent, pivots=pivots, free=free)
            N = null_basis(C, pv)[0] * scale[:, None]
        if cp.through_point:
            if len(pv.free) < 6:
                raise Unsupported("the point is held in some direction by relations")
            point_pivots, point_free = pivot_columns((M[self.point] @ N)[0], 6)
            pv = dataclasses.replace(pv, point_pivots=point_pivots, point_free=point_free)
        cp = self.components[c] = dataclasses.replace(cp, pivots=pv)
        if not self._constraint_basis(c, geo, M)[1][0]:
            raise Unsupported("the closing relations or the point's DOFs are not clearly independent")
        return cp

    def _constraint_basis(self, c: int, geo: Geometry, M: dict[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(P, tree size, size) basis ``B`` of the component's unknowns that
        satisfies its closing relations -- first the point's six DOFs when
        the point is in it -- and which geometries (P,) have its
        eliminations certified (:data:`CLEAR_RANK`)."""
        cp, pv = self.components[c], self.components[c].pivots
        assert pv is not None  # chosen by _choose_pivots for every component with closures or through the point
        P = geo.positions.shape[0]
        scale = column_scale(self.components[c], self.length)
        ok = np.ones(P, dtype=bool)
        if cp.closures:
            N, ok = null_basis(self._closure_matrix(c, geo, M), pv)
            N *= scale[:, None]
        else:
            N = np.broadcast_to(np.diag(scale), (P, cp.tree_size, cp.tree_size))
        if cp.through_point:
            N, good = point_first(M[self.point] @ N, N, pv)
            ok &= good
        return N, ok

    def _maps(self, geo: Geometry) -> tuple[dict[int, np.ndarray], np.ndarray]:
        """M_v (P, 6, size of v's component) for every node, GROUND per
        component ground maps, and which geometries (P,) are certain."""
        P = geo.positions.shape[0]
        out: dict[int, np.ndarray] = {}
        ok = np.ones(P, dtype=bool)
        for c, cp in enumerate(self.components):
            M = self._tree_maps(c, geo)
            if cp.closures or cp.through_point:
                N, good = self._constraint_basis(c, geo, M)
                ok &= good
                M = {v: m @ N for v, m in M.items()}
            for v, m in M.items():
                if v != GROUND:
                    out[v] = m
            if cp.root == GROUND:
                out[GROUND] = M[GROUND]
        return out, ok

    def _group_elements(self) -> list[_Group]:
        """Elements with the same shapes, to be computed together."""
        by: dict[tuple, list] = {}
        for (v, w), kind, k, B in self.elements:
            cv, cw = self.comp_of[v], self.comp_of[w]
            if not (self.components[cv].size or self.components[cw].size):
                continue
            segs_v = tuple((s, e) for _, s, e in self.components[cv].blocks)
            segs_w = tuple((s, e) for _, s, e in self.components[cw].blocks)
            key = (kind, B.shape[0], cv == cw, segs_v, segs_w, self.components[cv].size, self.components[cw].size)
            by.setdefault(key, []).append((v, w, k, B, cv, cw))
        out = []
        for (kind, _, same, segs_v, segs_w, _, _), items in by.items():
            out.append(_Group(
                kind=kind, same=same, segs_v=segs_v, segs_w=segs_w,
                v=tuple(it[0] for it in items), w=tuple(it[1] for it in items),
                index=np.array([it[2] for it in items], dtype=int),
                B=np.array([it[3] for it in items]).reshape(len(items), -1, 4, 3),
                blocks_v=tuple(tuple(b for b, _, _ in self.components[it[4]].blocks) for it in items),
                blocks_w=tuple(tuple(b for b, _, _ in self.components[it[5]].blocks) for it in items),
            ))
        return out

    def _grams(self, geo: Geometry) -> tuple[list[tuple[int, int, int, np.ndarray]], np.ndarray]:
        """Element Gram matrices: (group, part a, part b, (P, E, s_a, s_b))
        over the group's part pairs a <= b, and which geometries (P,) have
        their closing relations clearly of full rank.

        Element e with local factor B (its matrix is ``Bᵀ B``), frame F and
        node maps M_v, M_w contributes the Gram matrix of
        ``Z = B·blockdiag(F, F, F, F)·[M_v; M_w]``, cut along the blocks of
        its components (the parts)."""
        M, ok = self._maps(geo)
        fixed = self.graph.fixed

        def node_map(v):
            return M[GROUND] if fixed[v] else M[v]

        out = []
        for gi, g in enumerate(self.groups):
            F = (geo.beam_frames if g.kind is ElementKind.BEAM else geo.spring_frames)[:, g.index]  # (P, E, 3, 3)
            # B·blockdiag(F, ...): the factor in world axes, (P, E, rows, 12)
            BF = np.einsum("erbj,pejl->perbl", g.B, F, optimize=True).reshape(F.shape[0], F.shape[1], -1, 12)
            Zv = BF[..., :6] @ np.stack([node_map(v) for v in g.v], axis=1)
            Zw = BF[..., 6:] @ np.stack([node_map(w) for w in g.w], axis=1)
            if g.same:
                Z = Zv + Zw
                parts = [Z[..., s:e] for s, e in g.segs_v]
            else:
                parts = [Zv[..., s:e] for s, e in g.segs_v] + [Zw[..., s:e] for s, e in g.segs_w]
            for a, Za in enumerate(parts):
                for b in range(a, len(parts)):
                    out.append((gi, a, b, np.swapaxes(Za, 2, 3) @ parts[b]))
        return out, ok

    def _part_blocks(self, g: _Group) -> tuple[tuple[int, ...], ...]:
        """Per element of a group, the block of each of its parts."""
        if g.same:
            return g.blocks_v
        return tuple(bv + bw for bv, bw in zip(g.blocks_v, g.blocks_w))

    def assemble(self, geo: Geometry) -> tuple[dict[tuple[int, int], np.ndarray], np.ndarray]:
        """The blocks (P, s_i, s_j), i <= j, of the reduced stiffness, and
        which geometries (P,) have their closing relations clearly of full
        rank."""
        out: dict[tuple[int, int], np.ndarray] = {}
        grams, ok = self._grams(geo)
        for gi, a, b, G in grams:
            ids = self._part_blocks(self.groups[gi])
            for e in range(G.shape[1]):
                bi, bj = ids[e][a], ids[e][b]
                blk = G[:, e] if bi <= bj else np.swapaxes(G[:, e], 1, 2)
                key = (min(bi, bj), max(bi, bj))
                if key in out:
                    out[key] += blk
                else:
                    out[key] = blk.copy()
        return out, ok

    def _dense_index(self, grams) -> np.ndarray:
        """Where each entry of the Gram matrices goes in the dense matrix
        (row-major, kept block last), both triangles: built once."""
        if self._dense_flat is None:
            n, o = self.n, self.offsets
            flat = []
            for gi, a, b, G in grams:
                ids = self._part_blocks(self.groups[gi])
                sa, sb = G.shape[2], G.shape[3]
                fwd, back = [], []
                for e in range(G.shape[1]):
                    r = o[ids[e][a]] + np.arange(sa)
                    c = o[ids[e][b]] + np.arange(sb)
                    fwd.append(r[:, None] * n + c[None, :])
                    back.append(c[None, :] * n + r[:, None])
                flat.append(np.array(fwd).ravel())
                if a != b:
                    flat.append(np.array(back).ravel())
            self._dense_flat = np.concatenate(flat) if flat else np.zeros(0, dtype=int)
        return self._dense_flat

    def _dense(self, geo: Geometry) -> tuple[np.ndarray, np.ndarray]:
        """The reduced stiffness as dense matrices (P, n, n), kept block
        last, for small batches: every contribution added by one bincount."""
        P = geo.positions.shape[0]
        grams, ok = self._grams(geo)
        flat = self._dense_index(grams)
        values = np.concatenate([G.reshape(P, -1) for gi, a, b, G in grams for _ in range(1 if a == b else 2)], axis=1)
        n2 = self.n * self.n
        A = np.stack([np.bincount(flat, weights=values[p], minlength=n2) for p in range(P)])
        return A.reshape(P, self.n, self.n), ok

    def stiffness(self, geo: Geometry) -> tuple[np.ndarray, np.ndarray]:
        """The point's 6×6 stiffness (P, 6, 6) [N/m, N, N·m/rad], world
        axes, and which geometries (P,) were condensed with certainty: the
        NumPy block elimination, the reference of the compiled kernel
        (:func:`pkmcli.engine.condensation.condensed_stiffness`)."""
        P = geo.positions.shape[0]
        if P <= DENSE_BATCH and self.n <= DENSE_SIZE and not self.ranks:
            # a few matrices: one dense Cholesky each, the kept block last, so
            # that its trailing factor L_kk gives the Schur complement L_kk L_kkᵀ
            A, ok = self._dense(geo)
            L, good = blocks.fast_cholesky(A, np.diagonal(A, axis1=1, axis2=2))
            Lk = L[:, -6:, -6:]
            K = Lk @ np.swapaxes(Lk, 1, 2)
        else:
            parts, ok = self.assemble(geo)
            for i, s in enumerate(self.sizes):
                parts.setdefault((i, i), np.zeros((P, s, s)))
            K, good = blocks.condense(self.plan, parts, self.ranks)
        return 0.5 * (K + np.swapaxes(K, 1, 2)), ok & good

    def _reference_geometry(self) -> Geometry:
        return geometry_of([self.graph])

    def _reference_ranks(self) -> dict[int, int]:
        """Pivots that are singular in the graph's own geometry (idle
        motions), with their rank; Unsupported if some pivot is not even
        semidefinite."""
        geo = self._reference_geometry()
        parts, _ = self.assemble(geo)
        for i, s in enumerate(self.sizes):
            parts.setdefault((i, i), np.zeros((1, s, s)))
        ranks: dict[int, int] = {}
        original = {p: np.diagonal(parts[(p, p)], axis1=1, axis2=2).copy() for p, _ in self.plan.steps}
        for step, (p, _) in enumerate(self.plan.steps):
            App = parts[(p, p)]
            _, good = blocks.cholesky(App, original[p])
            if not good[0]:
                w = blocks.equilibrated_eigen(App, original[p])[0][0]
                if w[0] < -blocks.PIVOT_RATIO:
                    raise Unsupported("a pivot is indefinite")
                if np.any((w > blocks.NULL_RATIO) & (w <= blocks.PIVOT_RATIO)):
                    raise Unsupported("a pivot is nearly singular")
                ranks[p] = int(np.sum(w > blocks.PIVOT_RATIO))
            blocks.eliminate(self.plan, step, parts, original[p], ranks.get(p))
        return ranks
