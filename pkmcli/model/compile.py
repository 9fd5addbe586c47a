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

    nodes: tuple[tuple[str, str | None, tuple[int, int, int] | None], ...]
    point_node: dict[PointKey, int]
    beam_nodes: dict[tuple[str, int], tuple[int, ...]]

    def node_name(self, i: int) -> str:
        body, point, station = self.nodes[i]
        if point is not None:
            return point_name((body, point))
        _, k, e = station
        return f"{body}.beams[{k}]#{e}"


def topology(structure: Structure) -> Topology:
    """Number the nodes of ``structure``."""
    nodes: list[tuple[str, str | None, tuple[int, int, int] | None]] = []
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
    placements = placements or {}
    ident = Placement.identity()
    place = {name: placements.get(name, ident) for name in structure.bodies}

    n = len(topo.nodes)
    pos = np.zeros((n, 3))
    for i, (body, point, station) in enumerate(topo.nodes):
        if point is not None:
            pos[i] = place[body].point(structure.bodies[body].points[point])
    beams: list[Beam] = []
    for (body, k), chain in topo.beam_nodes.items():
        bdef = structure.bodies[body].beams[k]
        a, b = pos[chain[0]], pos[chain[-1]]
        m = len(chain) - 1
        for e in range(1, m):
            pos[chain[e]] = a + (b - a) * (e / m)
        z = np.full(3, np.nan) if bdef.z_axis is None else place[body].R @ bdef.z_axis
        frame = beam_frames((b - a)[None], z[None])[0]
        length = float(np.linalg.norm(b - a)) / m
        s = bdef.section
        for e in range(m):
            beams.append(Beam(
                nodes=(chain[e], chain[e + 1]), frame=frame, length=length,
                E=bdef.E, G=bdef.G, A=s.A, Iy=s.Iy, Iz=s.Iz, J=s.J,
                label=f"{body}.beams[{k}]" + (f"#{e}" if m > 1 else ""),
            ))

    relations: list[Relation] = []
    fixed = np.zeros(n, dtype=bool)
    for name, body in structure.bodies.items():
        members = [i for i, nd in enumerate(topo.nodes) if nd[0] == name]
        if body.kind is BodyKind.GROUND:
            fixed[members] = True
        elif body.kind is BodyKind.RIGID and len(members) > 1:
            master = members[0]
            for slave in members[1:]:
                relations.append(Relation(
                    kind=RelationKind.RIGID, nodes=(slave, master),
                    rows=rigid_rows(pos[slave], pos[master]), label=name,
                    frame=np.eye(3), directions=tuple(range(6)),
                ))

    springs: list[Spring] = []
    for joint in structure.joints.values():
        a, b = (topo.point_node[key] for key in joint.ends)
        frame = joint_frames(joint.frame[None], place[joint.ends[0][0]].R[None], place[joint.ends[1][0]].R[None],
                             np.array([joint.type is JointType.UNIVERSAL]))[0]
        if joint.held:
            relations.append(Relation(
                kind=RelationKind.JOINT, nodes=(a, b), rows=joint_rows(frame, joint.held),
                label=joint.name, frame=frame, directions=joint.held,
            ))
        if joint.elastic:
            springs.append(Spring(nodes=(a, b), frame=frame, stiffness=joint.stiffness.copy(), label=joint.name))

    if loads is None:
        loads = np.zeros((n, 6))
        for load in structure.loads:  # world axes: a pose does not turn them
            loads[topo.point_node[load.point]] += load.wrench
    return NodeGraph(
        positions=pos,
        names=tuple(topo.node_name(i) for i in range(n)),
        bodies=tuple(nd[0] for nd in topo.nodes),
        fixed=fixed,
        beams=tuple(beams),
        relations=tuple(relations),
        springs=tuple(springs),
        loads=loads,
    )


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
        from pkmcli.fem.reduced import Geometry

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
