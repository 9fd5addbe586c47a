"""Rendering of results: JSON for programs (SI), tables for people."""

from __future__ import annotations

from typing import Any

import numpy as np

from pkmcli.engine.exact import StaticResult
from pkmcli.io.display import MICRON, MICRORAD, MM, N_PER_MICRON, NM_PER_MICRORAD, joint_value, task_value


def _list(a: np.ndarray | None) -> Any:
    return None if a is None else np.asarray(a, dtype=float).tolist()


def result_json(r: StaticResult, pose: dict | None = None) -> dict[str, Any]:
    """The fixed JSON object of ``pkm solve`` (SI, world axes)."""
    return {
        "point": r.point,
        "position": _list(r.position),
        "stiffness": _list(r.stiffness),
        "compliance": _list(r.compliance),
        "wrench": _list(r.wrench),
        "displacement": _list(r.displacement),
        "pose": pose,
        "reactions": {
            j.joint: {"force": _list(j.force), "moment": _list(j.moment)} for j in r.reactions
        },
        "node_displacements": None if r.node_displacements is None else {
            name: _list(d) for name, d in zip(r.node_names, r.node_displacements)
        },
        "free_directions": _list(r.free_directions),
        "held_directions": _list(r.held_directions),
        "idle": list(r.idle),
        "condition": r.condition,
        "units": "SI (m, rad, N, N·m); DOF order x, y, z, θx, θy, θz; world axes",
    }


def solve_json(report) -> dict[str, Any]:
    """``pkm solve --format json``: :func:`result_json` with the pose's
    kinematic condition (null where it could not be evaluated) and the
    warnings."""
    r, kc = report.result, report.kinematic_condition
    out = result_json(r.static, pose_json(r.pose))
    out["kinematic_condition"] = kc if kc == kc else None
    out["warnings"] = [report.warning] if report.warning else []
    return out


def solve_table(report, file: str, robot) -> str:
    """``pkm solve``'s table: :func:`result_table`, and at a pose its
    kinematic condition and warning."""
    r, kc = report.result, report.kinematic_condition
    table = result_table(r.static, file, r.pose, robot)
    if r.pose is not None:
        table += f"\nkinematic condition: {kc:.3g}" if kc == kc else "\nkinematic condition: n/a"
        table += f"\nwarning: {report.warning}" if report.warning else ""
    return table


def _fmt(v: float, width: int = 11, digits: int = 4) -> str:
    return f"{v + 0.0:{width}.{digits}g}"  # + 0.0 turns -0 into 0


def _entry(v: float, width: int = 11, spec: str = "11.4g") -> str:
    """A stiffness entry, or ``held`` where it is infinite (NaN)."""
    return f"{'held':>{width}}" if np.isnan(v) else f"{v + 0.0:{spec}}"


def _directions(vectors: np.ndarray) -> list[str]:
    """Unit DOF vectors, one line each."""
    return ["  " + "".join(f"{c + 0.0:8.3f}" for c in v) + "   (x, y, z, θx, θy, θz)" for v in vectors]


def result_table(r: StaticResult, file: str = "", pose=None, robot=None) -> str:
    """A human-readable report (µm, µrad, N/µm, N·m/µrad)."""
    lines = []
    title = f"{file}: point {r.point}" if file else f"point {r.point}"
    lines.append(title)
    lines += pose_lines(pose, robot)
    lines.append(f"position ({MM.symbol}): " + "  ".join(f"{MM.of(c):.3f}" for c in r.position))
    if r.displacement is not None:
        d = r.displacement
        if r.wrench is not None:
            lines.append("wrench (N, N·m): " + "  ".join(f"{c:g}" for c in r.wrench))
        else:
            lines.append("load case: the file's loads")
        lines.append("")
        lines.append(f"{'':13}{'u':>11}{'v':>11}{'w':>11}   {'':7}{'θx':>11}{'θy':>11}{'θz':>11}")
        # in µm and µrad, unless that would overflow (a load of 1e308 N): then SI
        scale, units = ((MICRON.factor, (MICRON.symbol, MICRORAD.symbol)) if all(abs(c) <= 1e300 for c in d)
                        else (1.0, ("m", "rad")))
        lines.append(
            f"{'displacement':13}" + "".join(_fmt(scale * c, 11, 6) for c in d[:3]) + f"   {units[0]:7}"
            + "".join(_fmt(scale * c, 11, 6) for c in d[3:]) + f"   {units[1]}"
        )
    lines.append("")
    lines.append("stiffness diagonal:" + ("  (held: infinite, exact relations hold the point)"
                                          if len(r.held_directions) else ""))
    k = np.diag(r.stiffness)
    lines.append(f"  kx, ky, kz ({N_PER_MICRON.symbol}):        " + "".join(_entry(N_PER_MICRON.of(c)) for c in k[:3]))
    lines.append(f"  kθx, kθy, kθz ({NM_PER_MICRORAD.symbol}): " + "".join(_entry(NM_PER_MICRORAD.of(c)) for c in k[3:]))
    lines.append("")
    lines.append("stiffness 6×6 (SI: N/m, N/rad, N·m/rad):")
    for row in r.stiffness:
        lines.append("  " + "".join(_entry(c, 12, "12.4e") for c in row))
    if r.compliance is not None:
        lines.append("compliance 6×6 (SI: m/N, m/(N·m), rad/(N·m)):")
        for row in r.compliance:
            lines.append("  " + "".join(f"{c + 0.0:12.4e}" for c in row))
    else:
        lines.append("compliance: unbounded; the point has no stiffness along")
        lines += _directions(r.free_directions)
    if len(r.held_directions):
        lines.append("held rigidly by exact relations along (no displacement, compliance 0; "
                     "the joints' reactions take the load there):")
        lines += _directions(r.held_directions)
    if r.idle:
        lines.append("idle motions (move nothing at the point; removed): " + "; ".join(r.idle))
    if r.reactions:
        lines.append("")
        lines.append("joint reactions on the second body (N, N·m, world axes):")
        w = max(len(j.joint) for j in r.reactions)
        for j in r.reactions:
            lines.append(
                f"  {j.joint:{w}}  F " + "".join(" " + _fmt(c, 10) for c in j.force)
                + "   M " + "".join(" " + _fmt(c, 10) for c in j.moment)
            )
    lines.append(f"condition estimate: {r.condition:.3g}")
    return "\n".join(lines)


def pose_json(pose) -> dict[str, Any] | None:
    """``{"q": [...], "tcp": [...], "joints": {...}}`` in SI, or None."""
    if pose is None:
        return None
    return {
        "q": _list(pose.q),
        "tcp": _list(pose.task_values),  # None without a tcp
        "joints": {k: float(v) for k, v in pose.joints.items()},
    }


def pose_lines(pose, robot) -> list[str]:
    if pose is None:
        return []
    q = [f"{name} = {joint_value(v, robot.is_revolute(name), '.6f')}" for name, v in zip(robot.actuated, pose.q)]
    if pose.task_values is None:
        return ["pose: " + ", ".join(q)]
    names = robot.task_names
    tcp = [f"{n} = {task_value(n, v, '.6f')}" for n, v in zip(names, pose.task_values)]
    return ["pose: " + ", ".join(q), "task: " + ", ".join(tcp)]


def info_table(robot, file: str) -> str:
    """What ``pkm info`` prints."""
    s = robot.structure
    mob, idle = robot.mobility()
    kinds: dict[str, int] = {}
    for b in s.bodies.values():
        kinds[b.kind.value] = kinds.get(b.kind.value, 0) + 1
    jtypes: dict[str, int] = {}
    for j in s.joints.values():
        jtypes[j.type.value] = jtypes.get(j.type.value, 0) + 1
    lines = [f"{file}: {s.name}" if s.name else file]
    lines.append(f"bodies: {len(s.bodies)} (" + ", ".join(f"{v} {k}" for k, v in kinds.items()) + ")")
    lines.append(f"joints: {len(s.joints)} (" + ", ".join(f"{v} {k}" for k, v in jtypes.items()) + ")")
    lines.append(f"loops: {mob.loops} (closed by " + (", ".join(robot.mechanism.closures) or "none") + ")")
    lines.append(f"closure equations: {mob.equations}, rank {mob.rank}")
    lines.append(f"mobility: {mob.mobility}")
    lines.append(f"hyper-staticity (redundant equations): {mob.redundant}")
    lines.append(f"idle mobilities: {mob.idle.shape[1]}")
    for parts in idle:
        lines.append("  - " + "; ".join(parts[:3]) + (" ..." if len(parts) > 3 else ""))
    lines.append("actuated joints: " + (", ".join(s.actuated) or "none"))
    lines.append("task coordinates: " + (", ".join(robot.task) or "none")
                 + (f" of the tcp {s.tcp[0]}.{s.tcp[1]}" if s.tcp else ""))
    if s.hold:
        names = ("x", "y", "z", "rx", "ry", "rz")
        lines.append("held coordinates: " + ", ".join(f"{names[i]} = {v:.6g}" for i, v in s.hold) + " (SI)")
    spins = robot.gauged.spins
    if spins:
        joints = list(dict.fromkeys(sp.joint for sp in spins))
        lines.append(f"idle spins gauged: {len(spins)}, each held at the first ball joint it turns ("
                     + ", ".join(joints[:6]) + (", ..." if len(joints) > 6 else "") + ")")
    if s.actuated and mob.controlled != len(s.actuated):
        lines.append(f"note: {len(s.actuated)} actuated joints for {mob.controlled} controlled mobilities")
    d = robot.determinacy
    if d is not None and not d.exact:
        lines.append("note: the pose cannot follow from the task coordinates: " + d.describe())
    return "\n".join(lines)


def fea_json(c) -> dict[str, Any]:
    """``pkm fea --format json``: SI displacements of the point."""
    out = {
        "point": c.point,
        "ours": _list(c.ours),
        "opensees": _list(c.opensees),
        "relative_difference": _list(c.relative),
        "opensees_raw": _list(c.raw),
        "penalties": [[p.translational, p.rotational] for p in c.penalties],
        "extrapolated": True,
        "note": "exact joint relations are zeroLength penalty springs in OpenSees; "
                "the penalty error is removed by Richardson extrapolation over the two penalties",
    }
    if c.stiffness_ours is not None:
        out["stiffness_ours"] = _list(c.stiffness_ours)
        out["stiffness_opensees"] = _list(c.stiffness_opensees)
    return out


def fea_table(c, file: str) -> str:
    """The layout of the paper's Table II: u, v, w (µm), θx, θy, θz (µrad)."""
    head = f"{'':16}" + "".join(f"{h:>13}" for h in ("u (µm)", "v (µm)", "w (µm)", "θx (µrad)", "θy (µrad)", "θz (µrad)"))
    lines = [f"{file}: displacement of {c.point}", "", head]
    lines.append(f"{'pkmcli':16}" + "".join(f" {MICRON.of(v) + 0.0:12.8g}" for v in c.ours))
    lines.append(f"{'OpenSees':16}" + "".join(f" {MICRON.of(v) + 0.0:12.8g}" for v in c.opensees))
    lines.append(f"{'difference':16}" + "".join(f" {v + 0.0:12.2e}" for v in c.relative) + "   (relative)")
    p1, p2 = c.penalties
    lines += [
        "",
        "OpenSees: exact joint relations as zeroLength penalty springs of "
        f"{p1.translational:.3g} and {p2.translational:.3g} N/m ({p1.rotational:.3g} and "
        f"{p2.rotational:.3g} N·m/rad); the penalty error was removed by Richardson extrapolation.",
    ]
    if c.stiffness_ours is not None:
        rel = np.abs(c.stiffness_opensees - c.stiffness_ours) / np.sqrt(
            np.outer(np.abs(np.diag(c.stiffness_ours)), np.abs(np.diag(c.stiffness_ours))))
        lines += ["", "stiffness 6×6, OpenSees (SI):"]
        lines += ["  " + "".join(f"{v + 0.0:12.4e}" for v in row) for row in c.stiffness_opensees]
        # pkmcli's entries are NaN (infinite) along held directions: compared where the point can move
        held = " (where the point is not held)" if np.isnan(rel).any() else ""
        lines.append(f"largest difference from pkmcli's 6×6 (scaled by √(K_ii K_jj)){held}: "
                     f"{np.nanmax(rel, initial=0.0):.2e}")
    return "\n".join(lines)
