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
stiffness of eq. 31. This equals the Lagrange solution of
:mod:`pkmcli.fem.solve` whenever the relation graph has no cycle; a graph
with a cycle (a rigid loop closed by exact joints) is :class:`Unsupported`
here.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from pkmcli.fem import blocks
from pkmcli.fem.beam import beam_stiffness_local
from pkmcli.fem.graph import NodeGraph, RelationKind

GROUND = -1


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


@dataclass(frozen=True)
class _Link:
    """Node ``node`` from ``parent`` by relation ``relation``; ``forward``:
    the relation's own order (a → b, or slave → master reversed);
    ``params``: its columns in the component's unknowns."""

    node: int
    parent: int
    relation: int
    forward: bool
    params: tuple[int, ...]
    free: tuple[int, ...]


@dataclass(frozen=True)
class _Component:
    root: int  # a node, or GROUND
    size: int
    links: tuple[_Link, ...]
    blocks: tuple[tuple[int, int, int], ...]  # (block, first column, end column)


def _skew(r: np.ndarray) -> np.ndarray:
    out = np.zeros(r.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -r[..., 2], r[..., 1]
    out[..., 1, 0], out[..., 1, 2] = r[..., 2], -r[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -r[..., 1], r[..., 0]
    return out


class ReducedModel:
    """Topology and constants of a node graph, condensed onto ``point``.

    Raises :class:`Unsupported` when the relation graph has a cycle, when
    the point is held (ground) or when the reference geometry cannot be
    condensed by the block elimination.
    """

    def __init__(self, graph: NodeGraph, point: int):
        n = graph.n_nodes
        fixed = np.asarray(graph.fixed, dtype=bool)
        if fixed[point]:
            raise Unsupported("the point is a ground node")
        vert = np.where(fixed, GROUND, np.arange(n))
        adj: dict[int, list[tuple[int, int]]] = {v: [] for v in [GROUND, *range(n)]}
        for k, rel in enumerate(graph.relations):
            a, b = (int(vert[x]) for x in rel.nodes)
            if a == b == GROUND:
                continue
            if a == b:
                raise Unsupported("a relation ties a node to itself")
            adj[a].append((b, k))
            adj[b].append((a, k))

        comp_of = np.full(n, -1)
        comps: list[_Component] = []
        n_blocks = 0
        seen: set[int] = set()
        starts = [GROUND, point] + [v for v in range(n) if not fixed[v]]
        for root in starts:
            if root in seen or (root == GROUND and not adj[GROUND]):
                continue
            if root != GROUND and root != point and any(w == GROUND for w, _ in adj[root]):
                continue  # reached from the ground
            seen.add(root)
            size = 0 if root == GROUND else 6
            links = []
            queue = deque([root])
            used = set()
            while queue:
                u = queue.popleft()
                for w, k in adj[u]:
                    if k in used:
                        continue
                    used.add(k)
                    if w in seen:
                        raise Unsupported("the relations close a loop")
                    seen.add(w)
                    rel = graph.relations[k]
                    first = int(vert[rel.nodes[0]])
                    free = () if rel.kind is RelationKind.RIGID else tuple(d for d in range(6) if d not in rel.directions)
                    links.append(_Link(w, u, k, first == u, tuple(range(size, size + len(free))), free))
                    size += len(free)
                    queue.append(w)
            members = [root] + [lk.node for lk in links]
            c = len(comps)
            for v in members:
                if v != GROUND:
                    comp_of[v] = c
            if root == point:
                parts = [(n_blocks, 0, 6)] + ([(n_blocks + 1, 6, size)] if size > 6 else [])
            else:
                parts = [(n_blocks, 0, size)] if size else []
            n_blocks += len(parts)
            comps.append(_Component(root, size, tuple(links), tuple(parts)))
        # ground nodes without relations belong to the ground component
        ground = next((c for c, cp in enumerate(comps) if cp.root == GROUND), None)
        if ground is None:
            ground = len(comps)
            comps.append(_Component(GROUND, 0, (), ()))
        comp_of[fixed] = ground
        self.graph = graph
        self.point = point
        self.components = comps
        self.comp_of = comp_of
        sizes = [0] * n_blocks
        for cp in comps:
            for b, s, e in cp.blocks:
                sizes[b] = e - s
        self.sizes = tuple(sizes)
        self.kept = comps[comp_of[point]].blocks[0][0]

        # elements: beams and springs, each a local 12×12 matrix turned by a frame
        self.elements: list[tuple[tuple[int, int], str, int, np.ndarray]] = []
        for k, beam in enumerate(graph.beams):
            kl = beam_stiffness_local(beam.E, beam.G, beam.A, beam.Iy, beam.Iz, beam.J, beam.length)
            self.elements.append((beam.nodes, "beam", k, kl))
        for k, spring in enumerate(graph.springs):
            d = np.diag(np.asarray(spring.stiffness, dtype=float))
            self.elements.append((spring.nodes, "spring", k, np.block([[d, -d], [-d, d]])))
        pairs = set()
        for (v, w), *_ in self.elements:
            bl = [b for c in {comp_of[v], comp_of[w]} for b, _, _ in comps[c].blocks]
            pairs |= {(min(a, b), max(a, b)) for a in bl for b in bl}
        self.plan = blocks.plan(self.sizes, pairs, self.kept)
        self.ranks = self._reference_ranks()

    # -- numbers ---------------------------------------------------------------------
    def _maps(self, geo: Geometry) -> dict[int, np.ndarray]:
        """M_v (P, 6, size of v's component) for every node in a component
        with unknowns."""
        P = geo.positions.shape[0]
        M: dict[int, np.ndarray] = {}
        eye = np.eye(6)
        for cp in self.components:
            if cp.root != GROUND:
                base = np.zeros((P, 6, cp.size))
                base[:, :, :6] = eye
                M[cp.root] = base
            else:
                M[GROUND] = np.zeros((P, 6, cp.size))
            for lk in cp.links:
                rel = self.graph.relations[lk.relation]
                Mu = M[lk.parent] if lk.parent != GROUND else M[GROUND]
                if rel.kind is RelationKind.RIGID:
                    slave, master = rel.nodes
                    r = geo.positions[:, slave] - geo.positions[:, master]
                    X = np.broadcast_to(eye, (P, 6, 6)).copy()
                    # slave from master: dP_s = dP_m − r × δ_m; the inverse: + r × δ_s
                    X[:, :3, 3:] = -_skew(r) if not lk.forward else _skew(r)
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

    def assemble(self, geo: Geometry) -> dict[tuple[int, int], np.ndarray]:
        """The blocks (P, s_i, s_j) of the reduced stiffness."""
        P = geo.positions.shape[0]
        M = self._maps(geo)
        out: dict[tuple[int, int], np.ndarray] = {}
        for (v, w), kind, k, kl in self.elements:
            cv, cw = self.comp_of[v], self.comp_of[w]
            Mv = M[v] if not self.graph.fixed[v] else M[GROUND]
            Mw = M[w] if not self.graph.fixed[w] else M[GROUND]
            if cv == cw:
                T = np.concatenate([Mv, Mw], axis=1)
                segs = [(b, s, e) for b, s, e in self.components[cv].blocks]
            else:
                nv = self.components[cv].size
                T = np.zeros((P, 12, nv + self.components[cw].size))
                T[:, :6, :nv] = Mv
                T[:, 6:, nv:] = Mw
                segs = list(self.components[cv].blocks) + [(b, s + nv, e + nv) for b, s, e in self.components[cw].blocks]
            if T.shape[2] == 0:
                continue
            F = geo.beam_frames[:, k] if kind == "beam" else geo.spring_frames[:, k]
            Q = (F[:, None] @ T.reshape(P, 4, 3, -1)).reshape(P, 12, -1)
            C = np.swapaxes(Q, 1, 2) @ (kl @ Q)
            for i, (bi, si, ei) in enumerate(segs):
                for bj, sj, ej in segs[i:]:
                    a, b = (bi, bj) if bi <= bj else (bj, bi)
                    blk = C[:, si:ei, sj:ej] if bi <= bj else C[:, sj:ej, si:ei]
                    if a == b and (si, ei) != (sj, ej):
                        continue
                    out[(a, b)] = blk.copy() if (a, b) not in out else out[(a, b)] + blk
        return out

    def stiffness(self, geo: Geometry) -> tuple[np.ndarray, np.ndarray]:
        """The point's 6×6 stiffness (P, 6, 6) [N/m, N, N·m/rad], world
        axes, and which geometries (P,) were condensed with certainty."""
        P = geo.positions.shape[0]
        parts = self.assemble(geo)
        for i, s in enumerate(self.sizes):
            parts.setdefault((i, i), np.zeros((P, s, s)))
        K, ok = blocks.condense(self.plan, parts, self.ranks)
        return 0.5 * (K + np.swapaxes(K, 1, 2)), ok

    def _reference_ranks(self) -> dict[int, int]:
        """Pivots that are singular in the graph's own geometry (idle
        motions), with their rank; Unsupported if some pivot is not even
        semidefinite."""
        g = self.graph
        geo = Geometry(
            positions=g.positions[None],
            beam_frames=np.array([b.frame for b in g.beams]).reshape(1, -1, 3, 3),
            relation_frames=np.array([r.frame for r in g.relations]).reshape(1, -1, 3, 3),
            spring_frames=np.array([s.frame for s in g.springs]).reshape(1, -1, 3, 3),
        )
        parts = self.assemble(geo)
        for i, s in enumerate(self.sizes):
            parts.setdefault((i, i), np.zeros((1, s, s)))
        ranks: dict[int, int] = {}
        for step, (p, _) in enumerate(self.plan.steps):
            App = parts[(p, p)]
            _, good = blocks.cholesky(App)
            if not good[0]:
                w = np.linalg.eigvalsh(App[0])
                top = max(abs(w[-1]), 1e-300)
                if w[0] < -1e-9 * top:
                    raise Unsupported("a pivot is indefinite")
                r = int(np.sum(w > blocks.PIVOT_RATIO * top))
                if r and np.any((w > blocks.NULL_RATIO * top) & (w <= blocks.PIVOT_RATIO * top)):
                    raise Unsupported("a pivot is nearly singular")
                ranks[p] = r
            blocks.eliminate(self.plan, step, parts, ranks.get(p))
        return ranks
