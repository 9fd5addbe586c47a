"""One static analysis: condensed 6×6 at a point, deflection, reactions."""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from pkmcli.errors import AnalysisError, Failure, MechanismError
from pkmcli.fem.frames import extent
from pkmcli.fem.graph import NodeGraph, RelationKind
from pkmcli.fem.motion import describe_twist, simple_basis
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

    stiffness : (6, 6) condensed at the point; NaN (infinite, undefined)
        in the rows and columns of the DOFs that have a component along a
        held direction.
    compliance : (6, 6) its inverse, or None when the point has free
        directions (``free_directions``, rows of unit DOF vectors), which
        only happens for directions outside the task coordinates. Zero
        along the held directions: ``C h = 0`` for each (for a roller, a
        pin at the point or a joint point, their rows and columns).
    held_directions : (h, 6) unit vectors ``h`` with ``h·u = 0`` for every
        motion ``u`` of the point: exact relations hold it along them (they
        are DOF axes unless it is held through a lever, e.g. a plate pinned
        elsewhere); the reactions they take are in ``reactions``.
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
        (K_c = Φᵀ K Φ), for sensitivities; zero for a motion along a held
        DOF axis, which the point cannot make.
    """

    point: str
    position: np.ndarray
    stiffness: np.ndarray
    compliance: np.ndarray | None
    free_directions: np.ndarray
    held_directions: np.ndarray
    wrench: np.ndarray | None
    displacement: np.ndarray | None
    node_displacements: np.ndarray | None
    node_names: tuple[str, ...]
    reactions: tuple[JointReaction, ...]
    idle: tuple[str, ...]
    condition: float
    unit_motions: np.ndarray


def _nodal(graph: NodeGraph, system: LinearSystem, modes: np.ndarray) -> np.ndarray:
    """Motions (n, k) over the free DOFs as every node's (n_nodes, 6, k)."""
    full = np.zeros((6 * graph.n_nodes, modes.shape[1]))
    full[system.free_dofs] = modes
    return full.reshape(graph.n_nodes, 6, -1)


def _listed(parts: list[str], sep: str) -> str:
    """Parts of a message about bodies: the first four, then how many more."""
    more = f" and {len(parts) - 4} more bodies" if len(parts) > 4 else ""
    return sep.join(parts[:4]) + more


def _describe_motion(graph: NodeGraph, system: LinearSystem, mode: np.ndarray) -> tuple[str, str | None]:
    """A sentence naming the bodies that move in ``mode`` (over the free
    DOFs) and how: a rotation about an axis through a point, or a
    translation; and the body that moves most."""
    return _describe_nodal(graph, _nodal(graph, system, mode[:, None])[:, :, 0])


def _describe_nodal(graph: NodeGraph, full: np.ndarray) -> tuple[str, str | None]:
    """:func:`_describe_motion` of every node's motion ``full`` (n_nodes, 6)."""
    L = extent(graph.positions)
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
    return "free motion of " + _listed([p[2] for p in parts], "; "), (parts[0][1] if parts else None)


def _describe_motions(graph: NodeGraph, system: LinearSystem, modes: np.ndarray, ignore: np.ndarray,
                      node: int) -> tuple[str, str | None]:
    """A sentence for k ≥ 2 independent free motions ``modes`` (n, k) over
    the free DOFs, modulo the motions ``ignore`` (n, j): their number and a
    simple basis, the rigid motions of the moving bodies along and about
    the world axes first (an axis through ``node`` if it can), then the
    others as :func:`_describe_motion` says them; and the first body."""
    L = extent(graph.positions)
    basis = simple_basis(_nodal(graph, system, modes), _nodal(graph, system, ignore), graph.positions, L, node)
    clauses, first = [], None
    if basis.rigid:
        names = list(dict.fromkeys(b for b, moves in zip(graph.bodies, basis.moving) if moves))
        clauses.append(f"free motion of {_listed([repr(b) for b in names], ', ')} "
                       + ", ".join(f"({m.describe(L)})" for m in basis.rigid))
        first = names[0]
    for i in range(basis.rest.shape[2]):
        text, body = _describe_nodal(graph, basis.rest[:, :, i])
        clauses.append(text)
        first = first or body
    return "; independently, ".join(clauses) + f": {basis.size} independent free motions", first


def _mechanism(structure: Structure, graph: NodeGraph, system: LinearSystem, modes: np.ndarray, condition: float,
               ignore: np.ndarray | None = None, node: int = 0) -> MechanismError:
    """The mechanism error of the free motions ``modes`` (n,) or (n, k)
    over the free DOFs (several: modulo the motions ``ignore`` (n, j)),
    located at the body that moves most."""
    modes = modes.reshape(system.n, -1)
    if modes.shape[1] == 1:
        text, body = _describe_motion(graph, system, modes[:, 0])
    else:
        assert ignore is not None  # (several modes come from the task check, with the motions to ignore)
        text, body = _describe_motions(graph, system, modes, ignore, node)
    where = ""
    if body is not None and body in structure.bodies:
        path = structure.bodies[body].path
        loc = structure.source.key(path) if structure.source else None
        where = f"{loc}: {dotted(path)}: " if loc else f"{dotted(path)}: "
    nearly = "" if not np.isfinite(condition) else (
        f"; condition estimate {condition:.2g}: stiffness this small is a mechanism for practical purposes"
    )
    return MechanismError(f"{where}the structure is not fully constrained (a mechanism): {text}{nearly}")


def _task_motions(free: np.ndarray, task: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point's free directions ``free`` (6, k) split into a basis of
    those that move it along the ``task`` DOFs (a mechanism) and of those
    that do not (reported): (6, k_m), (6, k − k_m)."""
    if free.shape[1] == 0:
        return free, free
    _, s, Vt = np.linalg.svd(free[task], full_matrices=True)
    k = int(np.sum(s > 1e-6))
    mech = free @ Vt[:k].T
    if k:
        # oriented as the first free direction with a task component (the
        # one a single free motion has always been described by)
        first = free[:, int(np.argmax(np.abs(free[task]).max(axis=0) > 1e-6))]
        mech *= np.where(first @ mech < 0.0, -1.0, 1.0)
    return mech, free @ Vt[k:].T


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


def sparse_solver() -> tuple[ModuleType, ModuleType, ModuleType]:
    """The sparse Lagrange solver (SciPy), imported when a pose is first
    solved exactly: maps of the compiled robot start without it. Its
    modules ``assembly``, ``condense`` and ``solve`` of :mod:`pkmcli.fem`."""
    from pkmcli.fem import assembly, condense, solve  # noqa: PLC0415 -- SciPy: the exact solve only

    return assembly, condense, solve


def _condense(structure: Structure, graph: NodeGraph, system, node: int, point: str, condense: ModuleType,
              solve: ModuleType):
    """The condensation of ``system`` onto ``node``, or the AnalysisError
    that says why there is none."""
    L = extent(graph.positions)
    try:
        return condense.Condensation(system, node, L)
    except solve.SingularSystem as exc:
        raise _mechanism(structure, graph, system, exc.mode, exc.condition) from None
    except condense.HeldPoint as exc:
        # held in all six directions: no direction in which to report a
        # compliance (a point held in some is reported, see held_directions)
        why = "it is a point of the ground" if exc.ground else "exact relations hold it in all 6 of its directions"
        raise AnalysisError(
            f"point {point} is held rigidly (infinite stiffness): {why}; "
            "nothing can deflect there: choose a point that can"
        ) from None
    except solve.IllConditioned as exc:
        raise AnalysisError(f"the system is ill-conditioned: {exc}", Failure.ILL_CONDITIONED) from None


def _check_idle_work(graph: NodeGraph, system, idle_modes: np.ndarray, F: np.ndarray) -> None:
    """An idle motion is gauged out of the solve: right only when no load
    works on it, otherwise the structure is a mechanism under that load."""
    if idle_modes.shape[1] and np.any(F != 0.0):
        work = np.abs(idle_modes.T @ F) / (np.linalg.norm(idle_modes, axis=0) * np.linalg.norm(F))
        if work.max() > 1e-9:
            mode = idle_modes[:, int(np.argmax(work))]
            text, _ = _describe_motion(graph, system, mode)
            raise MechanismError(f"the load works on a motion nothing resists: {text.removeprefix('free motion of ')}")


def _load_case(graph: NodeGraph, system, cond, node: int, point: str, F: np.ndarray, solve: ModuleType):
    """The point's displacement (6,), the node displacements (nodes, 6)
    and the joint reactions under the loads ``F``."""
    try:
        resp = cond.respond(F)
    except solve.IllConditioned as exc:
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
    return displacement, node_disp, _reactions(graph, system, node_disp, resp.lam)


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
    assembly, condense, solve = sparse_solver()
    system = assembly.assemble(graph)
    cond = _condense(structure, graph, system, node, point, condense, solve)
    task = np.ones(6, dtype=bool) if task is None else np.asarray(task, dtype=bool)
    mech, allowed = _task_motions(cond.free, task)
    if mech.shape[1]:
        modes = cond.motion(mech)
        ignore = np.column_stack([cond.motion(allowed), cond.solver.idle])
        raise _mechanism(structure, graph, system, modes / np.abs(modes).max(axis=0), np.inf, ignore, node)
    idle = tuple(_describe_motion(graph, system, m)[0].removeprefix("free motion of ") for m in cond.solver.idle.T)

    if wrench is not None:
        F = np.zeros(system.n)
        F[system.dof_index[6 * node + np.arange(6)]] = wrench
    else:
        F = system.F
    _check_idle_work(graph, system, cond.solver.idle, F)
    displacement = node_disp = None
    reactions: tuple[JointReaction, ...] = ()
    if np.any(F != 0.0):
        displacement, node_disp, reactions = _load_case(graph, system, cond, node, point, F, solve)
    unit = np.zeros((6 * graph.n_nodes, 6))
    unit[system.free_dofs] = cond.motion(np.eye(6))
    return StaticResult(
        point=point,
        position=graph.positions[node].copy(),
        stiffness=cond.stiffness,
        compliance=cond.compliance,
        free_directions=cond.free.T.copy(),
        held_directions=cond.held.T.copy(),
        wrench=None if wrench is None else np.asarray(wrench, float),
        displacement=displacement,
        node_displacements=node_disp,
        node_names=graph.names,
        reactions=reactions,
        idle=idle,
        condition=cond.solver.condition,
        unit_motions=unit.reshape(graph.n_nodes, 6, 6),
    )
