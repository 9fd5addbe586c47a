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
column pivoting, :class:`_Pivots`): per geometry they cost an r×r and a
6×6 solve, certified by their condition numbers, instead of two SVDs. The
condensed stiffness does not depend on the basis.
"""

from __future__ import annotations

import dataclasses
import enum
from collections import deque
from dataclasses import dataclass

import numpy as np

from pkmcli.fem import blocks
from pkmcli.fem.beam import beam_factor
from pkmcli.fem.frames import extent, skew
from pkmcli.fem.graph import NodeGraph, RelationKind
from pkmcli.fem.relations import joint_rows, rigid_rows

GROUND = -1
#: Batches up to this size are condensed as dense matrices (fewer, larger
#: operations); larger ones block by block.
DENSE_BATCH = 8
#: ... when the reduced system has at most this many unknowns (a dense
#: Cholesky costs n³/3: a finely meshed structure goes block by block).
DENSE_SIZE = 400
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


@dataclass(frozen=True)
class _Pivots:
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


@dataclass(frozen=True)
class _Component:
    """A connected set of nodes under relations.

    ``tree_size`` unknowns along the spanning tree (root DOFs, then joint
    parameters); ``closures``: the relations that close loops, whose rows
    restrict them to ``size`` independent ones; ``through_point``: the point
    is in this component but is not its root, so the unknowns are changed to
    the point's six DOFs first; ``pivots`` of both changes (None when
    neither applies). ``blocks``: (block, first, end column).
    """

    root: int  # a node, or GROUND
    tree_size: int
    links: tuple[_Link, ...]
    closures: tuple[int, ...]
    through_point: bool
    size: int
    blocks: tuple[tuple[int, int, int], ...]
    pivots: _Pivots | None = None


def relation_rows(rel, frames: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Rows (P, r, 12) of relation ``rel`` at a batch of geometries: its
    joint ``frames`` (P, 3, 3) or its nodes' ``positions`` (P, n, 3)."""
    if rel.kind is RelationKind.RIGID:
        slave, master = rel.nodes
        return rigid_rows(positions[:, slave], positions[:, master])
    return joint_rows(frames, rel.directions)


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
    own choice, which mixes the legs (Gough–Stewart: 2.8 against 16)."""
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


def _null_basis(C: np.ndarray, pv: _Pivots) -> tuple[np.ndarray, np.ndarray]:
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


def _point_first(A: np.ndarray, N: np.ndarray, pv: _Pivots) -> tuple[np.ndarray, np.ndarray]:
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


def geometry_of(graphs: list[NodeGraph]) -> Geometry:
    """The batch of geometries of node graphs of one topology (the graph's
    own, or graphs of solved poses)."""
    def frames(items):
        return np.array([[x.frame for x in it] for it in items]).reshape(len(graphs), -1, 3, 3)

    return Geometry(positions=np.array([g.positions for g in graphs]),
                    beam_frames=frames([g.beams for g in graphs]),
                    relation_frames=frames([g.relations for g in graphs]),
                    spring_frames=frames([g.springs for g in graphs]))


def _trees(graph: NodeGraph, point: int) -> tuple[list[_Component], np.ndarray]:
    """The components of the relation graph (ground nodes are one vertex,
    GROUND), each with a spanning tree found breadth first from its root
    (the ground, then the point, then the first node left), its tree
    unknowns and its closing relations; and each node's component."""
    n = graph.n_nodes
    fixed = np.asarray(graph.fixed, dtype=bool)
    vert = np.where(fixed, GROUND, np.arange(n))
    adj: dict[int, list[tuple[int, int]]] = {v: [] for v in [GROUND, *range(n)]}
    for k, rel in enumerate(graph.relations):
        a, b = (int(vert[x]) for x in rel.nodes)
        if a == b == GROUND:
            continue
        adj[a].append((b, k))
        adj[b].append((a, k))

    comp_of = np.full(n, -1)
    comps: list[_Component] = []
    seen: set[int] = set()
    starts = [GROUND, point] + [v for v in range(n) if not fixed[v]]
    for root in starts:
        if root in seen or (root == GROUND and not adj[GROUND]):
            continue
        seen.add(root)
        size = 0 if root == GROUND else 6
        links = []
        closures = []
        queue = deque([root])
        used = set()
        while queue:
            u = queue.popleft()
            for w, k in adj[u]:
                if k in used:
                    continue
                used.add(k)
                if w in seen:
                    closures.append(k)
                    continue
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
        # the point's DOFs must be the first unknowns: a change of basis
        # when it is not the root, or when closures mix the unknowns
        comps.append(_Component(root, size, tuple(links), tuple(closures),
                                point in members and (root != point or bool(closures)), size, ()))
    # ground nodes without relations belong to the ground component
    ground = next((c for c, cp in enumerate(comps) if cp.root == GROUND), None)
    if ground is None:
        ground = len(comps)
        comps.append(_Component(GROUND, 0, (), (), False, 0, ()))
    comp_of[fixed] = ground
    return comps, comp_of


def _element_factors(graph: NodeGraph) -> list[tuple[tuple[int, int], ElementKind, int, np.ndarray]]:
    """The elements, beams and springs, with the factor B of each one's
    ``Bᵀ B`` in its local frame, so that its reduced matrix is the Gram
    matrix of ``B P T``."""
    out = []
    for k, beam in enumerate(graph.beams):
        B = beam_factor(beam.E, beam.G, beam.A, beam.Iy, beam.Iz, beam.J, beam.length)
        out.append((beam.nodes, ElementKind.BEAM, k, B))
    for k, spring in enumerate(graph.springs):
        # [[D, −D], [−D, D]] = Bᵀ B with B = √D [−I, I], one row per stiff direction
        stiff = np.asarray(spring.stiffness, dtype=float)
        rows = np.flatnonzero(stiff > 0)
        B = np.zeros((rows.size, 12))
        B[np.arange(rows.size), rows] = -np.sqrt(stiff[rows])
        B[np.arange(rows.size), 6 + rows] = np.sqrt(stiff[rows])
        out.append((spring.nodes, ElementKind.SPRING, k, B))
    return out


class ReducedModel:
    """Topology and constants of a node graph, condensed onto ``point``.

    Raises :class:`Unsupported` when the point is held (a ground node, or
    held by relations in some direction), when closing relations are not
    clearly independent, or when the reference geometry cannot be condensed
    by the block elimination.
    """

    def __init__(self, graph: NodeGraph, point: int):
        if graph.fixed[point]:
            raise Unsupported("the point is a ground node")
        comps, comp_of = _trees(graph, point)
        n_blocks = 0
        self.graph = graph
        self.point = point
        self.comp_of = comp_of
        self.length = extent(graph.positions)
        self.components = comps
        # the independent unknowns of components with closing relations, and
        # the pivots of their eliminations, in the graph's own geometry
        ref = self._reference_geometry()
        final = []
        for c, cp in enumerate(comps):
            size = cp.tree_size
            if cp.closures or cp.through_point:
                cp = self._choose_pivots(c, ref)
                size = len(cp.pivots.free)
            if c == comp_of[point]:
                parts = [(n_blocks, 0, 6)] + ([(n_blocks + 1, 6, size)] if size > 6 else [])
            else:
                parts = [(n_blocks, 0, size)] if size else []
            n_blocks += len(parts)
            final.append(dataclasses.replace(cp, size=size, blocks=tuple(parts)))
        self.components = final
        sizes = [0] * n_blocks
        for cp in final:
            for b, s, e in cp.blocks:
                sizes[b] = e - s
        self.sizes = tuple(sizes)
        self.kept = self.components[comp_of[point]].blocks[0][0]

        self.elements = _element_factors(graph)
        pairs = set()
        for (v, w), *_ in self.elements:
            bl = [b for c in {comp_of[v], comp_of[w]} for b, _, _ in self.components[c].blocks]
            pairs |= {(min(a, b), max(a, b)) for a in bl for b in bl}
        self.plan = blocks.plan(self.sizes, pairs, self.kept)
        self.groups = self._group_elements()
        self._dense_flat: np.ndarray | None = None
        self._kernel = None  # see kernel_tables
        # the dense order for small batches: the kept block last
        order = [b for b in range(len(self.sizes)) if b != self.kept] + [self.kept]
        offs = np.cumsum([0] + [self.sizes[b] for b in order])
        self.offsets = {b: int(offs[i]) for i, b in enumerate(order)}
        self.n = int(offs[-1])
        self.ranks = self._reference_ranks()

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

    def _column_scale(self, c: int) -> np.ndarray:
        """Length scale of each tree unknown of component ``c``: rotations
        times the structure's size, so that rows and columns compare."""
        cp = self.components[c]
        scale = np.ones(cp.tree_size)
        if cp.root != GROUND:
            scale[3:6] = self.length
        for lk in cp.links:
            for col, d in zip(lk.params, lk.free):
                scale[col] = self.length if d >= 3 else 1.0
        return scale

    def _closure_matrix(self, c: int, geo: Geometry, M: dict[int, np.ndarray]) -> np.ndarray:
        """(P, m, tree size) the rows of component ``c``'s closing relations
        on its tree unknowns, columns scaled (:meth:`_column_scale`), each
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
        C = np.concatenate(rows, axis=1) * self._column_scale(c)
        length = np.linalg.norm(C, axis=2, keepdims=True)
        tol = RANK_TOL * length.max(axis=1, keepdims=True)  # not a number: every row
        return C / np.where(length > tol, length, np.where(length <= tol, np.inf, np.nan))

    def _choose_pivots(self, c: int, geo: Geometry) -> _Component:
        """Component ``c`` with the pivots of its eliminations, chosen in
        the one geometry ``geo`` (the reference): the rank of the closing
        rows by their singular values (clearly r, else Unsupported), r
        independent rows and their r pivot columns, then the six basis
        columns the point's DOFs are solved for, each by
        :func:`pivot_columns`. Unsupported where these eliminations cannot
        be certified in ``geo`` itself."""
        cp = self.components[c]
        M = self._tree_maps(c, geo)
        scale = self._column_scale(c)
        pv = _Pivots((), (), (), tuple(range(cp.tree_size)), (), ())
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
            N = _null_basis(C, pv)[0] * scale[:, None]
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
        P = geo.positions.shape[0]
        scale = self._column_scale(c)
        ok = np.ones(P, dtype=bool)
        if cp.closures:
            N, ok = _null_basis(self._closure_matrix(c, geo, M), pv)
            N *= scale[:, None]
        else:
            N = np.broadcast_to(np.diag(scale), (P, cp.tree_size, cp.tree_size))
        if cp.through_point:
            N, good = _point_first(M[self.point] @ N, N, pv)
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

    def kernel_tables(self):
        """The arrays of the compiled condensation (:mod:`pkmcli.engine.kernels.condensation`),
        built on first use; None where it does not apply, or where numba is
        missing (then the NumPy code below answers)."""
        if self._kernel is None:
            try:
                from pkmcli.engine.kernels import condensation as kernel
            except ImportError:  # numba not installed on this platform
                self._kernel = False
            else:
                self._kernel = kernel.tables(self) if kernel.supports(self) else False
        return self._kernel or None

    def stiffness(self, geo: Geometry, compiled: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The point's 6×6 stiffness (P, 6, 6) [N/m, N, N·m/rad], world
        axes, and which geometries (P,) were condensed with certainty.
        ``compiled``: by the compiled kernel where it applies (the NumPy
        block elimination is the reference; both agree to round-off)."""
        P = geo.positions.shape[0]
        tables = self.kernel_tables() if compiled else None
        if tables is not None:
            from pkmcli.engine.kernels import condensation as kernel

            return kernel.stiffness(tables, geo.positions, geo.beam_frames, geo.relation_frames, geo.spring_frames)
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
