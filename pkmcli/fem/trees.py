"""The relation graph of a node graph as components with spanning trees
(:mod:`pkmcli.fem.reduced`): along each tree a node's DOFs are written in
terms of the component's unknowns (its root's six DOFs, none for the
ground's component, then the free directions of the joints on the way);
the relations left out of the trees close loops.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from pkmcli.fem.graph import NodeGraph, RelationKind
from pkmcli.fem.pivots import Pivots

#: The vertex of the ground nodes (all one) in the relation graph.
GROUND = -1


@dataclass(frozen=True)
class Link:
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
class Component:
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
    links: tuple[Link, ...]
    closures: tuple[int, ...]
    through_point: bool
    size: int
    blocks: tuple[tuple[int, int, int], ...]
    pivots: Pivots | None = None


def relation_trees(graph: NodeGraph, point: int) -> tuple[list[Component], np.ndarray]:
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
    comps: list[Component] = []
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
                links.append(Link(w, u, k, first == u, tuple(range(size, size + len(free))), free))
                size += len(free)
                queue.append(w)
        members = [root] + [lk.node for lk in links]
        c = len(comps)
        for v in members:
            if v != GROUND:
                comp_of[v] = c
        # the point's DOFs must be the first unknowns: a change of basis
        # when it is not the root, or when closures mix the unknowns
        comps.append(Component(root, size, tuple(links), tuple(closures),
                                point in members and (root != point or bool(closures)), size, ()))
    # ground nodes without relations belong to the ground component
    ground = next((c for c, cp in enumerate(comps) if cp.root == GROUND), None)
    if ground is None:
        ground = len(comps)
        comps.append(Component(GROUND, 0, (), (), False, 0, ()))
    comp_of[fixed] = ground
    return comps, comp_of


def column_scale(cp: Component, length: float) -> np.ndarray:
    """Length scale of each tree unknown of component ``cp``: rotations
    times the structure's size ``length``, so that rows and columns
    compare."""
    scale = np.ones(cp.tree_size)
    if cp.root != GROUND:
        scale[3:6] = length
    for lk in cp.links:
        for col, d in zip(lk.params, lk.free):
            scale[col] = length if d >= 3 else 1.0
    return scale
