"""One static analysis: condensed 6×6 at a point, deflection, reactions."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pkmcli.errors import AnalysisError, Failure, MechanismError
from pkmcli.fem.frames import extent
from pkmcli.fem.graph import NodeGraph, RelationKind
from pkmcli.fem.motion import describe_twist
from pkmcli.fem.relations import spring_matrix
from pkmcli.io.yaml_source import dotted
from pkmcli.model.structure import Structure

if TYPE_CHECKING:
    from pkmcli.fem.assembly import LinearSystem



@dataclass(frozen=True)
class JointReaction:
    """Force (3,) N and moment (3,) N·m, world axes, that a joint's first
    body exerts on its second body, at the joint point."""

    joint: str
    force: np.ndarray
    moment: np.ndarray


@dataclass(frozen=True)
class StaticResult:
    """Result at one output point, SI units, world axes, DOF order
    [x, y, z, θx, θy, θz].

    stiffness : (6, 6) condensed at the point.
    compliance : (6, 6) its inverse, or None when the point has free
        directions (``free_directions``, rows of unit DOF vectors), which
        only happens for directions outside the task coordinates.
    wrench : (6,) applied at the point, or None (file loads or no load).
    displacement : (6,) of the point under the load case, or None.
    node_displacements : (n_nodes, 6) under the load case, or None.
    reactions : joint reactions under the load case (empty without load).
    idle : descriptions of the idle motions (free motions that do not move
        the point, e.g. a rod spinning between two ball joints), removed
        from the solve.
    condition : condition estimate of the equilibrated Lagrange system.
    unit_motions : (n_nodes, 6, 6) every node's displacement [node, DOF,
        k] when the point moves by the unit motion k with every relation
        satisfied and no load elsewhere: the condensation's own fields
        (K_c = Φᵀ K Φ), for sensitivities.
    """

    point: str
    position: np.ndarray
    stiffness: np.ndarray
    compliance: np.ndarray | None
    free_directions: np.ndarray
    wrench: np.ndarray | None
    displacement: np.ndarray | None
    node_displacements: np.ndarray | None
    node_names: tuple[str, ...]
    reactions: tuple[JointReaction, ...]
    idle: tuple[str, ...]
    condition: float
    unit_motions: np.ndarray


def _describe_motion(graph: NodeGraph, system: LinearSystem, mode: np.ndarray) -> tuple[str, str | None]:
    """A sentence naming the bodies that move in ``mode`` and how: a
    rotation about an axis through a point, or a translation."""
    L = extent(graph.positions)
    full = np.zeros(6 * graph.n_nodes)
    full[system.free_dofs] = mode
    full = full.reshape(-1, 6)
    amp = np.maximum(np.abs(full[:, :3]).max(axis=1), L * np.abs(full[:, 3:]).max(axis=1))
    top = amp.max()
    parts = []
    for body in dict.fromkeys(graph.bodies):
        idx = [i for i, b in enumerate(graph.bodies) if b == body]
        i = max(idx, key=lambda j: amp[j])
        if amp[i] < 1e-3 * top:
            continue
        text = describe_twist(full[i, :3], full[i, 3:], graph.positions[i], L)
        parts.append((amp[i], body, f"{body!r} ({text})"))
    parts.sort(key=lambda p: -p[0])
    shown = [p[2] for p in parts[:4]]
    more = f" and {len(parts) - 4} more bodies" if len(parts) > 4 else ""
    return "free motion of " + "; ".join(shown) + more, (parts[0][1] if parts else None)


def _mechanism(structure: Structure, graph: NodeGraph, system: LinearSystem, mode: np.ndarray, condition: float) -> MechanismError:
    text, body = _describe_motion(graph, system, mode)
    where = ""
    if body is not None and body in structure.bodies:
        path = structure.bodies[body].path
        loc = structure.source.key(path) if structure.source else None
        where = f"{loc}: {dotted(path)}: " if loc else f"{dotted(path)}: "
    nearly = "" if not np.isfinite(condition) else (
        f"; condition estimate {condition:.2g}: stiffness this small is a mechanism for practical purposes"
    )
    return MechanismError(f"{where}the structure is not fully constrained (a mechanism): {text}{nearly}")


def _reactions(graph: NodeGraph, system: LinearSystem, x_full: np.ndarray, lam: np.ndarray) -> tuple[JointReaction, ...]:
    out: dict[str, np.ndarray] = {}
    for row, (rel_id, k) in enumerate(zip(system.row_relation, system.row_index)):
        rel = graph.relations[rel_id]
        if rel.kind is not RelationKind.JOINT:
            continue
        d = rel.directions[k]
        w = out.setdefault(rel.label, np.zeros(6))
        off = 0 if d < 3 else 3
        w[off : off + 3] -= lam[row] * rel.frame[d % 3]
    for spring in graph.springs:
        a, b = spring.nodes
        f = spring_matrix(spring.frame, spring.stiffness) @ np.concatenate([x_full[a], x_full[b]])
        w = out.setdefault(spring.label, np.zeros(6))
        w -= f[6:]
    return tuple(JointReaction(name, w[:3].copy(), w[3:].copy()) for name, w in out.items())


def analyse(
    structure: Structure,
    graph: NodeGraph,
    node: int,
    point: str,
    wrench: np.ndarray | None = None,
    task: np.ndarray | None = None,
) -> StaticResult:
    """Condense onto ``node`` and solve the load case.

    The load case is ``wrench`` (6,) at the node when given, else the
    graph's own loads (the file's), else none. ``task`` (6,) bool marks the
    point's DOFs that must have stiffness (default all): a free direction
    with a component there is a mechanism; one outside it is reported.
    """
    # the sparse Lagrange solver (SciPy), imported only when a pose is
    # solved exactly: maps of the compiled robot start without it
    from pkmcli.fem.assembly import assemble
    from pkmcli.fem.condense import Condensation, HeldPoint
    from pkmcli.fem.solve import IllConditioned, SingularSystem

    system = assemble(graph)
    L = extent(graph.positions)
    try:
        cond = Condensation(system, node, L)
    except SingularSystem as exc:
        raise _mechanism(structure, graph, system, exc.mode, exc.condition) from None
    except HeldPoint as exc:
        why = "it is a point of the ground" if exc.ground else (
            f"exact relations hold it in {exc.count} of its 6 directions"
        )
        raise AnalysisError(
            f"point {point} is held rigidly (infinite stiffness): {why}; "
            "its stiffness is not defined there: choose a point that can deflect"
        ) from None
    except IllConditioned as exc:
        raise AnalysisError(f"the system is ill-conditioned: {exc}", Failure.ILL_CONDITIONED) from None

    task = np.ones(6, dtype=bool) if task is None else np.asarray(task, dtype=bool)
    for v in cond.free.T:
        if np.abs(v[task]).max() > 1e-6:
            mode = cond.motion(v)
            raise _mechanism(structure, graph, system, mode / np.abs(mode).max(), np.inf)
    idle = tuple(_describe_motion(graph, system, m)[0].removeprefix("free motion of ") for m in cond.solver.idle.T)

    if wrench is not None:
        F = np.zeros(system.n)
        F[system.dof_index[6 * node + np.arange(6)]] = wrench
    else:
        F = system.F
    # an idle motion is gauged out of the solve: right only when no load
    # works on it, otherwise the structure is a mechanism under that load
    idle_modes = cond.solver.idle
    if idle_modes.shape[1] and np.any(F != 0.0):
        work = np.abs(idle_modes.T @ F) / (np.linalg.norm(idle_modes, axis=0) * np.linalg.norm(F))
        if work.max() > 1e-9:
            mode = idle_modes[:, int(np.argmax(work))]
            text, _ = _describe_motion(graph, system, mode)
            raise MechanismError(f"the load works on a motion nothing resists: {text.removeprefix('free motion of ')}")
    displacement = node_disp = None
    reactions: tuple[JointReaction, ...] = ()
    if np.any(F != 0.0):
        try:
            resp = cond.respond(F)
        except IllConditioned as exc:
            raise AnalysisError(f"the system is ill-conditioned: {exc}", Failure.ILL_CONDITIONED) from None
        except ValueError:
            raise AnalysisError(
                f"the load moves point {point} along a direction in which it has no stiffness"
            ) from None
        full = np.zeros(6 * graph.n_nodes)
        full[system.free_dofs] = resp.x
        node_disp = full.reshape(-1, 6)
        # the point's own motion from the condensed 6×6 solve (exact to its
        # conditioning), not read back from the full system's solution
        node_disp[node] = resp.u
        displacement = resp.u.copy()
        reactions = _reactions(graph, system, node_disp, resp.lam)
    unit = np.zeros((6 * graph.n_nodes, 6))
    unit[system.free_dofs] = cond.motion(np.eye(6))
    return StaticResult(
        point=point,
        position=graph.positions[node].copy(),
        stiffness=cond.stiffness,
        compliance=cond.compliance,
        free_directions=cond.free.T.copy(),
        wrench=None if wrench is None else np.asarray(wrench, float),
        displacement=displacement,
        node_displacements=node_disp,
        node_names=graph.names,
        reactions=reactions,
        idle=idle,
        condition=cond.solver.condition,
        unit_motions=unit.reshape(graph.n_nodes, 6, 6),
    )
