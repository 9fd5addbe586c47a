"""Side-by-side comparison with OpenSees (the paper's Table II check)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkmcli.errors import AnalysisError, InputError
from pkmcli.fea import opensees as fo
from pkmcli.fem.graph import NodeGraph


@dataclass(frozen=True)
class Comparison:
    """Displacement (6,) of the point under the load case: ``ours``,
    ``opensees`` (Richardson-extrapolated), ``relative`` difference
    (opensees − ours) / |ours| per component, the raw OpenSees results at
    the two ``penalties``, and with ``matrix`` the two 6×6 stiffnesses."""

    point: str
    ours: np.ndarray
    opensees: np.ndarray
    raw: np.ndarray
    penalties: list
    stiffness_ours: np.ndarray | None
    stiffness_opensees: np.ndarray | None

    @property
    def relative(self) -> np.ndarray:
        return relative_difference(self.opensees, self.ours)


def relative_difference(other: np.ndarray, ours: np.ndarray) -> np.ndarray:
    """(other − ours)/|ours| per component; a component far below the others
    of its kind (translations, rotations: under 1e-3 of the largest) is
    compared to the largest of them, so round-off on a near-zero component
    does not read as a large difference."""
    ours, other = np.asarray(ours, float), np.asarray(other, float)
    out = np.empty_like(ours)
    for group in (slice(0, 3), slice(3, 6)):
        ref = np.maximum(np.abs(ours[group]), 1e-3 * np.abs(ours[group]).max(initial=0.0))
        ref = np.where(ref > 0, ref, 1.0)
        out[group] = (other[group] - ours[group]) / ref
    return out


def _opensees(graph: NodeGraph, node: int, loads: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, list]:
    pens = fo.penalties(graph)
    raw = np.zeros((len(loads), 2, 6))
    for c, load in enumerate(loads):
        for k, pen in enumerate(pens):
            try:
                raw[c, k] = fo.run(fo.commands(graph, pen, load), [node])[0]
            except fo.OpenSeesError as exc:
                raise AnalysisError(str(exc)) from None
    extrapolated = np.array([fo.extrapolate(list(raw[c]), pens) for c in range(len(loads))])
    return extrapolated, raw, pens


def load_case(robot, pose, key, wrench) -> tuple[NodeGraph, int, np.ndarray]:
    """The node graph at ``pose``, the node of point ``key`` and the nodal
    loads (n_nodes, 6): ``wrench`` at the point, else the file's loads."""
    graph = robot.graph(pose, key)
    node = robot.topology.point_node[key]
    loads = graph.loads.copy()
    if wrench is not None:
        loads[:] = 0.0
        loads[node] = wrench
    return graph, node, loads


def export_opensees(robot, point=None, wrench=None, q=None, tcp=None) -> str:
    """A standalone OpenSeesPy script of the robot at a pose (see
    :func:`pkmcli.fea.opensees.script`)."""
    pose = robot.pose(q=q, tcp=tcp)
    graph, node, loads = load_case(robot, pose, robot.point(point), wrench)
    title = f"{robot.name or 'robot'} in OpenSees" + (
        "" if pose is None else " at q = (" + ", ".join(f"{v:.9g}" for v in pose.q) + ") (rad / m)"
    )
    return fo.script(graph, loads, node, title)


def compare(robot, point=None, wrench=None, q=None, tcp=None, matrix: bool = False) -> Comparison:
    """Solve the robot here and in OpenSees at the same pose."""
    try:
        fo.opensees()
    except Exception as exc:
        raise AnalysisError(
            f"OpenSeesPy cannot be imported ({exc}); install it with pip install '.[fea]' "
            "(on Debian it needs the system packages libblas3 and liblapack3)"
        ) from None
    key = robot.point(point)
    result = robot.solve(point=point, wrench=wrench, q=q, tcp=tcp)
    if result.displacement is None:
        raise InputError("pkm fea needs a load case: give --wrench (or loads in the file)")
    if result.idle:
        raise AnalysisError(
            f"the structure has {len(result.idle)} idle motions ({result.idle[0]}, ...): OpenSees "
            "has no way to remove them and its stiffness would be singular; pkm fea compares "
            "structures without idle motions"
        )
    graph, node, loads = load_case(robot, result.pose, key, wrench)
    cases = [loads]
    if matrix:
        for d in range(6):
            unit = np.zeros_like(loads)
            unit[node, d] = 1.0
            cases.append(unit)
    ext, raw, pens = _opensees(graph, node, cases)
    k_os = None
    if matrix:
        C = ext[1:].T  # columns: displacement under unit load d
        k_os = np.linalg.inv(0.5 * (C + C.T))
    return Comparison(
        point=result.point,
        ours=result.displacement,
        opensees=ext[0],
        raw=raw[0],
        penalties=pens,
        stiffness_ours=result.stiffness if matrix else None,
        stiffness_opensees=k_os,
    )
