"""Compile a :class:`Structure` at a placement of its bodies to a
:class:`NodeGraph`.

Topology first: which points become nodes, how beams are split, which
relations and springs join which nodes depends on the structure alone and
is computed once (:class:`Topology`). A placement (one rigid motion per
body, from the file's configuration to the pose) only changes the numbers:
positions, beam and joint frames, rigid-body lever arms.

Nodes: every point of a body and, on flexible bodies, the stations
between the elements of a split beam. A rigid body ties each of its nodes to its first node by
the relations of eq. 9–12; ground nodes are held.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from pkmcli.fem.frames import frame_from_x, frame_from_xy
from pkmcli.fem.graph import Beam, NodeGraph, Relation, RelationKind, Spring
from pkmcli.fem.reduced import Geometry
from pkmcli.fem.relations import joint_rows, rigid_rows
from pkmcli.model.structure import BodyKind, JointType, PointKey, Structure, point_name


def joint_frames(frames: np.ndarray, R1: np.ndarray, R2: np.ndarray, universal: np.ndarray) -> np.ndarray:
    """Joint frames (..., k, 3, 3) at a pose: the file's frames (k, 3, 3)
    turned with body 1 (``R1`` (..., k, 3, 3)); for a universal joint the
    cross: axis 1 turns with body 1, axis 2 with body 2 (``R2``), and the
    held rotation is about their common normal."""
    out = frames @ np.swapaxes(R1, -1, -2)
    if np.any(universal):
        u = np.flatnonzero(universal)
        y = (R2[..., u, :, :] @ frames[u, 1][..., None])[..., 0]
        out[..., u, :, :] = frame_from_xy(out[..., u, 0, :], y)
    return out


def beam_frames(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Beam frames (..., k, 3, 3) along ``x`` (..., k, 3) with local z from
    ``z`` (..., k, 3), NaN where the file gives none (see
    :func:`~pkmcli.fem.frames.frame_from_x`)."""
    out = np.empty(x.shape + (3,))
    hz = ~np.isnan(z[..., 0])
    if hz.any():
        out[hz] = frame_from_x(x[hz], z[hz])
    if (~hz).any():
        out[~hz] = frame_from_x(x[~hz])
    return out


@dataclass(frozen=True)
class Placement:
    """Rigid motion x ↦ R·x + t from the file's configuration to a pose."""

    R: np.ndarray
    t: np.ndarray

    @staticmethod
    def identity() -> "Placement":
        return Placement(np.eye(3), np.zeros(3))

    def point(self, x: np.ndarray) -> np.ndarray:
        return self.R @ x + self.t


@dataclass(frozen=True)
class Topology:
    """Node numbering of a structure, independent of the pose.

    ``nodes``: for each node, (body, point name or None, beam station)
    where a station is (body, beam index, element k of n) for interior
    nodes of split beams. ``point_node`` maps every used point to its node.
    """

    nodes: tuple[tuple[str, str | None, tuple[str, int, int] | None], ...]
    point_node: dict[PointKey, int]
    beam_nodes: dict[tuple[str, int], tuple[int, ...]]

    def node_name(self, i: int) -> str:
        body, point, station = self.nodes[i]
        if point is not None:
            return point_name((body, point))
        assert station is not None  # (a node is a point or a beam station)
        _, k, e = station
        return f"{body}.beams[{k}]#{e}"


def topology(structure: Structure) -> Topology:
    """Number the nodes of ``structure``."""
    nodes: list[tuple[str, str | None, tuple[str, int, int] | None]] = []
    point_node: dict[PointKey, int] = {}
    beam_nodes: dict[tuple[str, int], tuple[int, ...]] = {}
    for name, body in structure.bodies.items():
        # every declared point is a node (in declaration order), so that any
        # BODY.POINT can be an output point; a flexible body's points are
        # all beam ends (checked when the structure was built)
        for p in body.points:
            point_node[(name, p)] = len(nodes)
            nodes.append((name, p, None))
        for k, beam in enumerate(body.beams):
            chain = [point_node[(name, beam.ends[0])]]
            for e in range(1, beam.elements):
                chain.append(len(nodes))
                nodes.append((name, None, (name, k, e)))
            chain.append(point_node[(name, beam.ends[1])])
            beam_nodes[(name, k)] = tuple(chain)
    return Topology(tuple(nodes), point_node, beam_nodes)


@dataclass(frozen=True)
class _GraphPlan:
    """What :func:`compile_graph` needs of a structure and its topology,
    independent of the pose: per node its body and reference point; per
    beam station its chain ends and fraction; per beam element its
    definition; the rigid ties (slave, master) and the joints, in the
    graph's order."""

    bodies: tuple[str, ...]
    node_body: np.ndarray  # (n,) index into bodies
    node_point: np.ndarray  # (n, 3) reference coordinates (beam stations: 0)
    stations: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # node, end a, end b, fraction
    beams: tuple  # per beam: (body index, BeamDef, body name, k, chain)
    rigid: tuple[np.ndarray, np.ndarray, tuple[str, ...]]  # slaves, masters, labels
    fixed: np.ndarray
    joints: tuple  # JointDef, in the structure's order
    joint_nodes: np.ndarray  # (j, 2)
    joint_bodies: np.ndarray  # (j, 2) index into bodies
    joint_held: tuple[tuple[int, ...], ...]
    joint_elastic: tuple[bool, ...]
    names: tuple[str, ...]


def _plan(structure: Structure, topo: Topology) -> _GraphPlan:
    bodies = tuple(structure.bodies)
    index = {name: i for i, name in enumerate(bodies)}
    node_body = np.array([index[nd[0]] for nd in topo.nodes], dtype=int)
    node_point = np.array([structure.bodies[b].points[p] if p is not None else np.zeros(3)
                           for b, p, _ in topo.nodes], dtype=float).reshape(-1, 3)
    st_node, st_a, st_b, st_f, beams = [], [], [], [], []
    for (owner, k), chain in topo.beam_nodes.items():
        m = len(chain) - 1
        for e in range(1, m):
            st_node.append(chain[e])
            st_a.append(chain[0])
            st_b.append(chain[-1])
            st_f.append(e / m)
        beams.append((index[owner], structure.bodies[owner].beams[k], owner, k, chain))
    slaves, masters, labels = [], [], []
    fixed = np.zeros(len(topo.nodes), dtype=bool)
    for name, body in structure.bodies.items():
        members = np.flatnonzero(node_body == index[name])
        if body.kind is BodyKind.GROUND:
            fixed[members] = True
        elif body.kind is BodyKind.RIGID and len(members) > 1:
            slaves += list(members[1:])
            masters += [members[0]] * (len(members) - 1)
            labels += [name] * (len(members) - 1)
    joints = tuple(structure.joints.values())
    return _GraphPlan(
        bodies, node_body, node_point,
        (np.array(st_node, dtype=int), np.array(st_a, dtype=int), np.array(st_b, dtype=int), np.array(st_f)),
        tuple(beams), (np.array(slaves, dtype=int), np.array(masters, dtype=int), tuple(labels)), fixed, joints,
        np.array([[topo.point_node[key] for key in j.ends] for j in joints], dtype=int).reshape(-1, 2),
        np.array([[index[key[0]] for key in j.ends] for j in joints], dtype=int).reshape(-1, 2),
        tuple(j.held for j in joints), tuple(bool(j.elastic) for j in joints),
        tuple(topo.node_name(i) for i in range(len(topo.nodes))),
    )


#: The plans of the last structures compiled (a pose after another reuses it).
_PLANS: list[tuple[Structure, Topology, _GraphPlan]] = []
_PLANS_KEPT = 8


def graph_plan(structure: Structure, topo: Topology) -> _GraphPlan:
    """The plan of ``structure`` with topology ``topo``, built once for the
    last few of them (a structure is never changed after it is built)."""
    for s, t, plan in _PLANS:
        if s is structure and t is topo:
            return plan
    plan = _plan(structure, topo)
    _PLANS.insert(0, (structure, topo, plan))
    del _PLANS[_PLANS_KEPT:]
    return plan


def compile_graph(
    structure: Structure,
    placements: Mapping[str, Placement] | None = None,
    topo: Topology | None = None,
    loads: np.ndarray | None = None,
) -> NodeGraph:
    """The node graph of ``structure`` with its bodies at ``placements``.

    Parameters
    ----------
    placements : body name → :class:`Placement`; missing bodies stay where
        the file puts them.
    topo : the structure's :func:`topology`, if already computed.
    loads : (n_nodes, 6) nodal wrenches replacing the file's loads.
    """
    topo = topo or topology(structure)
    plan = graph_plan(structure, topo)
    placements = placements or {}
    ident = Placement.identity()
    place = [placements.get(name, ident) for name in plan.bodies]
    R = np.array([p.R for p in place], dtype=float).reshape(-1, 3, 3)
    t = np.array([p.t for p in place], dtype=float).reshape(-1, 3)

    # points with their bodies; beam stations evenly between their beam's ends
    pos = np.einsum("nij,nj->ni", R[plan.node_body], plan.node_point) + t[plan.node_body]
    s_node, s_a, s_b, s_f = plan.stations
    a, b = pos[s_a], pos[s_b]
    pos[s_node] = a + (b - a) * s_f[:, None]

    frames = _joint_frames(plan, R)
    relations = _rigid_relations(plan, pos) + _joint_relations(plan, frames)
    springs = tuple(
        Spring(nodes=(int(a), int(b)), frame=frame, stiffness=joint.stiffness.copy(), label=joint.name)
        for joint, (a, b), frame, elastic in zip(plan.joints, plan.joint_nodes, frames, plan.joint_elastic)
        if elastic
    )
    if loads is None:
        loads = np.zeros((len(pos), 6))
        for load in structure.loads:  # world axes: a pose does not turn them
            loads[topo.point_node[load.point]] += load.wrench
    return NodeGraph(
        positions=pos,
        names=plan.names,
        bodies=tuple(plan.bodies[i] for i in plan.node_body),
        fixed=plan.fixed.copy(),
        beams=_beams(plan, pos, R),
        relations=tuple(relations),
        springs=springs,
        loads=loads,
    )


def _beams(plan: _GraphPlan, pos: np.ndarray, R: np.ndarray) -> tuple[Beam, ...]:
    """The beam elements: each beam's frame along its ends, its local z
    turned with its body; its elements of equal length."""
    if not plan.beams:
        return ()
    ends = np.array([(chain[0], chain[-1]) for _, _, _, _, chain in plan.beams], dtype=int)
    d = pos[ends[:, 1]] - pos[ends[:, 0]]
    z = np.array([np.full(3, np.nan) if bdef.z_axis is None else R[i] @ bdef.z_axis
                  for i, bdef, _, _, _ in plan.beams])
    frames = beam_frames(d, z)
    # a placement moves a body rigidly: the lengths are the file's, the same
    # numbers at every pose (so are the elements' local matrices)
    lengths = np.linalg.norm(plan.node_point[ends[:, 1]] - plan.node_point[ends[:, 0]], axis=1)
    out = []
    for (_, bdef, body, k, chain), frame, length in zip(plan.beams, frames, lengths):
        m = len(chain) - 1
        s = bdef.section
        out += [Beam(
            nodes=(chain[e], chain[e + 1]), frame=frame, length=float(length) / m,
            E=bdef.E, G=bdef.G, A=s.A, Iy=s.Iy, Iz=s.Iz, J=s.J,
            label=f"{body}.beams[{k}]" + (f"#{e}" if m > 1 else ""),
        ) for e in range(m)]
    return tuple(out)


def _rigid_relations(plan: _GraphPlan, pos: np.ndarray) -> list[Relation]:
    slaves, masters, labels = plan.rigid
    rows = rigid_rows(pos[slaves], pos[masters])
    return [Relation(kind=RelationKind.RIGID, nodes=(int(s), int(m)), rows=r, label=label,
                     frame=np.eye(3), directions=tuple(range(6)))
            for s, m, r, label in zip(slaves, masters, rows, labels)]


def _joint_frames(plan: _GraphPlan, R: np.ndarray) -> np.ndarray:
    """(j, 3, 3) every joint's frame at the pose (see :func:`joint_frames`)."""
    frames = np.array([j.frame for j in plan.joints], dtype=float).reshape(-1, 3, 3)
    universal = np.array([j.type is JointType.UNIVERSAL for j in plan.joints], dtype=bool)
    return joint_frames(frames, R[plan.joint_bodies[:, 0]], R[plan.joint_bodies[:, 1]], universal)


def _joint_relations(plan: _GraphPlan, frames: np.ndarray) -> list[Relation]:
    return [Relation(kind=RelationKind.JOINT, nodes=(int(a), int(b)), rows=joint_rows(frame, held),
                     label=joint.name, frame=frame, directions=held)
            for joint, (a, b), frame, held in zip(plan.joints, plan.joint_nodes, frames, plan.joint_held) if held]


class GeometryMap:
    """The numbers of :func:`compile_graph` for a batch of placements at
    once: node positions, beam and joint frames, in the same order as the
    graph's nodes, beams, relations and springs.

    ``bodies``: the moving bodies, in the order of the placement arrays;
    ``reference``: the graph in the file's configuration.
    """

    def __init__(self, structure: Structure, topo: Topology, bodies: list[str], reference: NodeGraph):
        index = {n: i for i, n in enumerate(bodies)}
        ref = reference
        self.p0 = ref.positions
        self.node_body = np.array([index.get(nd[0], -1) for nd in topo.nodes], dtype=int)
        body, d0, z0 = [], [], []  # per beam element: its body, the whole beam, its z axis
        for (name, k), chain in topo.beam_nodes.items():
            bdef = structure.bodies[name].beams[k]
            for _ in range(len(chain) - 1):
                body.append(index.get(name, -1))
                d0.append(self.p0[chain[-1]] - self.p0[chain[0]])
                z0.append(np.full(3, np.nan) if bdef.z_axis is None else bdef.z_axis)
        self.beam_body = np.array(body, dtype=int)
        self.beam_d0 = np.array(d0).reshape(-1, 3)
        self.beam_z0 = np.array(z0).reshape(-1, 3)  # NaN where the file gives none
        self.n_rigid = sum(r.kind is RelationKind.RIGID for r in ref.relations)
        held = [j for j in structure.joints.values() if j.held]
        elastic = [j for j in structure.joints.values() if j.elastic]
        self.joints = self._joint_table(held, index)
        self.springs = self._joint_table(elastic, index)

    @staticmethod
    def _joint_table(joints, index):
        """(frames (k, 3, 3), body 1 (k,), body 2 (k,), universal (k,))."""
        frames = np.array([j.frame for j in joints]).reshape(-1, 3, 3)
        b1 = np.array([index.get(j.ends[0][0], -1) for j in joints], dtype=int)
        b2 = np.array([index.get(j.ends[1][0], -1) for j in joints], dtype=int)
        universal = np.array([j.type is JointType.UNIVERSAL for j in joints], dtype=bool)
        return frames, b1, b2, universal

    @staticmethod
    def _joint_frames(table, Rg: np.ndarray) -> np.ndarray:
        frames, b1, b2, universal = table
        return joint_frames(frames, Rg[:, b1], Rg[:, b2], universal)

    def __call__(self, R: np.ndarray, t: np.ndarray):
        """:class:`~pkmcli.fem.reduced.Geometry` of placements ``R``
        (P, nb, 3, 3), ``t`` (P, nb, 3)."""
        P = R.shape[0]
        Rg = np.concatenate([R, np.broadcast_to(np.eye(3), (P, 1, 3, 3))], axis=1)  # index −1: ground
        tg = np.concatenate([t, np.zeros((P, 1, 3))], axis=1)
        pos = (Rg[:, self.node_body] @ self.p0[None, :, :, None])[..., 0] + tg[:, self.node_body]
        Rb = Rg[:, self.beam_body]
        x = (Rb @ self.beam_d0[None, :, :, None])[..., 0]
        z = (Rb @ self.beam_z0[None, :, :, None])[..., 0]  # NaN stays NaN
        beams = beam_frames(x, z)
        rel = np.concatenate([np.broadcast_to(np.eye(3), (P, self.n_rigid, 3, 3)),
                              self._joint_frames(self.joints, Rg)], axis=1)
        return Geometry(positions=pos, beam_frames=beams, relation_frames=rel,
                        spring_frames=self._joint_frames(self.springs, Rg))
