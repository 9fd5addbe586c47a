"""From a validated :class:`RobotSpec` to a resolved :class:`Structure`.

Checks every reference (material, section, body, point, template) with a
did-you-mean hint, expands template instances under their rigid motions,
converts joints to frames and per-direction states, and checks the
geometry of the file's configuration. All problems are collected and raised
together as one :class:`InputError`, each located in the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pkmcli.errors import InputError, Problem, did_you_mean
from pkmcli.fem.beam import beam_factor
from pkmcli.fem.frames import extent, frame_from_x, frame_from_xy, rotation_about
from pkmcli.io.yaml_source import SourceMap, dotted
from pkmcli.model.sections import properties
from pkmcli.model.structure import (
    FREE_DIRECTIONS,
    BeamDef,
    BodyDef,
    BodyKind,
    DirectionState,
    JointDef,
    JointType,
    LoadDef,
    PointKey,
    Structure,
)
from pkmcli.schema import RobotSpec
from pkmcli.schema.bodies import FlexibleBody
from pkmcli.schema.joints import InlinePoint, JointDirection, UniversalJoint
from pkmcli.schema.robot import TaskCoordinate

#: Joint points closer than this fraction of the structure's size coincide.
COINCIDENCE_TOL = 1e-9
#: |cos| between the two axes of a universal joint above which it is refused.
ORTHOGONALITY_TOL = 1e-6


@dataclass(frozen=True)
class _Scope:
    """Where a body or joint comes from: the top level or an instance."""

    prefix: str  # "" or "INSTANCE."
    R: np.ndarray
    t: np.ndarray
    local: frozenset[str]  # body names defined in the template
    base: tuple[Any, ...]  # source path of the enclosing mapping
    instance: str | None

    def body(self, name: str) -> str:
        return self.prefix + name if name in self.local else name

    def point(self, x: Any) -> np.ndarray:
        return self.R @ np.asarray(x, dtype=float) + self.t

    def direction(self, v: Any) -> np.ndarray | None:
        return None if v is None else self.R @ np.asarray(v, dtype=float)


_TOP = _Scope("", np.eye(3), np.zeros(3), frozenset(), (), None)


class _Problems:
    def __init__(self, source: SourceMap | None):
        self.source = source
        self.items: list[Problem] = []

    def add(self, path: tuple[Any, ...], message: str, scope: _Scope = _TOP, key: bool = False) -> None:
        if scope.instance:
            message += f" (in instance {scope.instance!r})"
        loc = None
        if self.source is not None:
            loc = self.source.key(path) if key else self.source.value(path)
        p = Problem(dotted(path), message, loc)
        if p not in self.items:
            self.items.append(p)


def split_ref(ref: str) -> tuple[str, str]:
    """``"c1.arm.tip"`` → ``("c1.arm", "tip")``: the point is after the last dot."""
    body, _, point = ref.rpartition(".")
    return body, point


def build_structure(spec: RobotSpec, source: SourceMap | None = None) -> Structure:
    """Resolve ``spec``; raise :class:`InputError` listing every problem."""
    probs = _Problems(source)

    # -- scopes: the top level and one per instance ---------------------------
    entries_b: list[tuple[str, Any, _Scope, tuple]] = []
    entries_j: list[tuple[str, Any, _Scope, tuple]] = []
    for name, body in spec.bodies.items():
        entries_b.append((name, body, _TOP, ("bodies", name)))
    for name, joint in spec.joints.items():
        entries_j.append((name, joint, _TOP, ("joints", name)))
    for iname, inst in spec.instances.items():
        tpl = spec.templates.get(inst.template)
        if tpl is None:
            probs.add(("instances", iname, "template"),
                      f"unknown template {inst.template!r}" + did_you_mean(inst.template, spec.templates))
            continue
        try:
            R = np.eye(3) if inst.rotate is None else rotation_about(inst.rotate.axis, inst.rotate.angle)
        except ValueError as exc:
            probs.add(("instances", iname, "rotate", "axis"), str(exc))
            continue
        base = ("templates", inst.template)
        scope = _Scope(iname + ".", R, np.asarray(inst.translate, float), frozenset(tpl.bodies), base, iname)
        for name, body in tpl.bodies.items():
            entries_b.append((scope.prefix + name, body, scope, base + ("bodies", name)))
        for name, joint in tpl.joints.items():
            entries_j.append((scope.prefix + name, joint, scope, base + ("joints", name)))

    points: dict[str, dict[str, np.ndarray]] = {}
    kinds: dict[str, BodyKind] = {}
    for name, body, scope, path in entries_b:
        kinds[name] = BodyKind(body.type)
        points[name] = {p: scope.point(x) for p, x in body.points.items()}

    all_points = [x for pts in points.values() for x in pts.values()]
    size = extent(all_points)

    def ref(r: str, path: tuple, scope: _Scope = _TOP) -> PointKey | None:
        b, p = split_ref(r)
        b = scope.body(b)
        if b not in points:
            probs.add(path, f"unknown body {b!r}" + did_you_mean(b, points), scope)
            return None
        if p not in points[b]:
            probs.add(path, f"body {b!r} has no point {p!r}" + did_you_mean(p, points[b]), scope)
            return None
        return (b, p)

    # -- beams ----------------------------------------------------------------
    beams: dict[str, list[BeamDef]] = {name: [] for name in points}
    for name, body, scope, path in entries_b:
        if not isinstance(body, FlexibleBody):
            continue
        for k, beam in enumerate(body.beams):
            bpath = path + ("beams", k)
            ok = True
            for e, end in enumerate(beam.between):
                if end not in body.points:
                    probs.add(bpath + ("between", e), f"body {name!r} has no point {end!r}" + did_you_mean(end, body.points), scope)
                    ok = False
            sec = spec.sections.get(beam.section)
            if sec is None:
                probs.add(bpath + ("section",), f"unknown section {beam.section!r}" + did_you_mean(beam.section, spec.sections), scope)
                ok = False
            mat = spec.materials.get(beam.material)
            if mat is None:
                probs.add(bpath + ("material",), f"unknown material {beam.material!r}" + did_you_mean(beam.material, spec.materials), scope)
                ok = False
            if not ok:
                continue
            a, b = (points[name][e] for e in beam.between)
            axis = b - a
            if np.linalg.norm(axis) <= COINCIDENCE_TOL * size:
                probs.add(bpath + ("between",), "zero-length beam: its end points coincide", scope)
                continue
            try:
                props = properties(sec)
                # the element's matrix must be numbers (EA/L … 12EI/L³ of each element)
                with np.errstate(all="ignore"):
                    L = float(np.linalg.norm(axis / np.abs(axis).max())) * float(np.abs(axis).max())
                    B = beam_factor(mat.E, mat.shear_modulus, props.A, props.Iy, props.Iz, props.J, L / beam.elements)
                if not (np.isfinite(L) and np.all(np.isfinite(B)) and np.all(np.isfinite(B.T @ B))):
                    raise OverflowError
            except (OverflowError, ZeroDivisionError, ValueError):
                probs.add(bpath, f"the beam's stiffness overflows: its length, section {beam.section!r} and material "
                                 f"{beam.material!r} give numbers beyond floating point", scope)
                continue
            z = scope.direction(beam.z_axis)
            if z is None and not props.symmetric:
                probs.add(bpath, "z_axis is required for a section with Iy different from Iz", scope)
                continue
            if z is not None:
                try:
                    frame_from_x(axis, z)
                except ValueError:
                    probs.add(bpath + ("z_axis",), "z_axis is parallel to the beam", scope)
                    continue
            beams[name].append(BeamDef(
                ends=tuple(beam.between), section=props, E=mat.E, G=mat.shear_modulus,
                z_axis=z, elements=beam.elements, path=bpath,
            ))

    # -- joints -----------------------------------------------------------------
    joint_types = {name: j.type for name, j, _, _ in entries_j}
    joint_ends = {name: j.between for name, j, _, _ in entries_j}
    scope_of = {name: scope for name, _, scope, _ in entries_j}

    def body_of(end, scope: _Scope) -> str:
        return scope.body(end.body if isinstance(end, InlinePoint) else split_ref(end)[0])

    actuated: list[str] = []
    for k, name in enumerate(spec.actuated):
        if name not in joint_types:
            probs.add(("actuated", k), f"unknown joint {name!r}" + did_you_mean(name, joint_types))
        elif joint_types[name] not in ("revolute", "prismatic"):
            probs.add(("actuated", k), f"an actuated joint must be revolute or prismatic; {name!r} is {joint_types[name]}")
        elif name in actuated:
            probs.add(("actuated", k), f"joint {name!r} is listed twice")
        elif all(kinds.get(body_of(ep, scope_of[name])) is BodyKind.GROUND for ep in joint_ends[name]):
            probs.add(("actuated", k), f"joint {name!r} joins two ground bodies: it cannot move")
        else:
            actuated.append(name)
    joints: dict[str, JointDef] = {}
    for name, joint, scope, path in entries_j:
        ends: list[PointKey | None] = []
        for e, end in enumerate(joint.between):
            epath = path + ("between", e)
            if isinstance(end, InlinePoint):
                b = scope.body(end.body)
                if b not in points:
                    probs.add(epath + ("body",), f"unknown body {b!r}" + did_you_mean(b, points), scope)
                    ends.append(None)
                    continue
                if kinds[b] is BodyKind.FLEXIBLE:
                    probs.add(epath, f"a new point needs a rigid or ground body; {b!r} is flexible (name one of its beam ends)", scope)
                    ends.append(None)
                    continue
                pname = f"[{name}:{e + 1}]"
                points[b][pname] = scope.point(end.at)
                ends.append((b, pname))
            else:
                ends.append(ref(end, epath, scope))
        if None in ends:
            continue
        k1, k2 = ends
        if k1[0] == k2[0]:
            probs.add(path + ("between",), f"a joint needs two different bodies, both ends are on {k1[0]!r}", scope)
            continue
        gap = float(np.linalg.norm(points[k1[0]][k1[1]] - points[k2[0]][k2[1]]))
        if gap > COINCIDENCE_TOL * size:
            probs.add(path + ("between",), f"the joined points do not coincide (distance {gap:.6g} m)", scope)
            continue
        try:
            if isinstance(joint, UniversalJoint):
                a1, a2 = scope.direction(joint.axis), scope.direction(joint.axis2)
                cos = abs(float(a1 @ a2)) / (np.linalg.norm(a1) * np.linalg.norm(a2))
                if cos > ORTHOGONALITY_TOL:
                    probs.add(path + ("axis2",), f"axis2 must be orthogonal to axis (cos = {cos:.3g})", scope)
                    continue
                frame = frame_from_xy(a1, a2)
            else:
                axis = scope.direction(joint.axis)
                y = scope.direction(joint.y_axis)
                if axis is None:
                    frame = np.eye(3) if y is None else frame_from_xy([1.0, 0, 0], y)
                elif y is None:
                    frame = frame_from_x(axis)
                else:
                    frame = frame_from_xy(axis, y)
        except ValueError as exc:
            probs.add(path + ("y_axis",), str(exc), scope)
            continue
        jt = JointType(joint.type)
        # an actuated joint is locked (held) along its own mobility unless a
        # stiffness is given there (an actuator stiffness)
        mimic = getattr(joint, "mimic", None)
        driven = None
        if mimic is not None:
            driven = _mimic(probs, name, joint, mimic, scope, path, actuated, entries_j)
            if driven is None:
                continue
        # a mimic joint is driven by its actuated joint: locked like it
        free_state = DirectionState.HELD if name in actuated or driven else DirectionState.FREE
        states = [free_state if d in FREE_DIRECTIONS[jt] else DirectionState.HELD for d in range(6)]
        stiff = np.zeros(6)
        for d, value in joint.stiffness.items():
            i = JointDirection(d).index
            if value == "rigid":
                states[i] = DirectionState.HELD
            elif value == 0.0:
                states[i] = DirectionState.FREE
            else:
                states[i] = DirectionState.ELASTIC
                stiff[i] = value
        radial_differs = any(
            states[i] is not states[i + 1] or stiff[i] != stiff[i + 1] for i in (1, 4)
        )
        # only an axis given alone leaves the radial directions undefined
        # (frame_from_x picks some perpendicular); without an axis the frame
        # is the world's (or x with y_axis), a universal joint's y is axis2
        if radial_differs and joint.axis is not None and not isinstance(joint, UniversalJoint) \
                and joint.y_axis is None:
            probs.add(path, "y_axis is required: the joint treats its two radial directions "
                      "(ty/tz or ry/rz) differently", scope)
            continue
        joints[name] = JointDef(
            name, jt, (k1, k2), frame, tuple(states), stiff, path,
            reference=float(getattr(joint, "reference", 0.0)), mimic=driven,
        )

    # -- loads and output points ----------------------------------------------
    loads = []
    for k, load in enumerate(spec.loads):
        key = ref(load.at, ("loads", k, "at"))
        if key is not None:
            loads.append(LoadDef(key, np.array([*load.force, *load.moment], float), ("loads", k)))
    tcp = ref(spec.tcp, ("tcp",)) if spec.tcp is not None else None
    outputs = {}
    for name, r in spec.outputs.items():
        key = ref(r, ("outputs", name))
        if key is not None:
            outputs[name] = key

    # -- every point of a flexible body must be a beam end ----------------------
    for name, body, scope, path in entries_b:
        if isinstance(body, FlexibleBody):
            ends = {e for beam in body.beams for e in beam.between}
            for p in body.points:
                if p not in ends:
                    probs.add(path + ("points", p), f"point {p!r} of flexible body {name!r} is "
                              "not the end of any of its beams", scope, key=True)

    task = [c.index for c in spec.task]
    if len(set(task)) != len(task):
        probs.add(("task",), "a task coordinate is listed twice")
    if task and tcp is None:
        probs.add(("task",), "task coordinates need a tcp")
    hold = []
    for c in TaskCoordinate:
        value = getattr(spec.hold, c.value) if spec.hold is not None else None
        if value is None:
            continue
        if c.index in (task or [0, 1, 2]):
            probs.add(("hold", c.value), f"{c.value} is a task coordinate: it cannot also be held")
        hold.append((c.index, float(value)))
    if hold and tcp is None:
        probs.add(("hold",), "held coordinates need a tcp")

    if probs.items:
        raise InputError(probs.items)

    bodies = {
        name: BodyDef(name, kinds[name], dict(points[name]), tuple(beams[name]), path)
        for name, _, _, path in entries_b
    }
    return Structure(
        name=spec.name or "",
        bodies=bodies,
        joints=joints,
        loads=tuple(loads),
        tcp=tcp,
        outputs=outputs,
        actuated=tuple(actuated),
        task=tuple(task),
        hold=tuple(hold),
        source=source,
    )


def _mimic(probs, name, joint, mimic, scope, path, actuated, entries_j) -> tuple[str, float, float] | None:
    """(master, multiplier, offset) of a mimic joint, checked: the master
    is an actuated joint (inside a template, one of its own joints first),
    and the file's configuration satisfies the relation."""
    by_name = {n: j for n, j, _, _ in entries_j}
    master = scope.prefix + mimic.joint if scope.prefix + mimic.joint in by_name else mimic.joint
    where = path + ("mimic", "joint")
    if master not in by_name:
        probs.add(where, f"unknown joint {mimic.joint!r}" + did_you_mean(mimic.joint, by_name), scope)
        return None
    if master == name:
        probs.add(where, "a joint cannot mimic itself", scope)
        return None
    if name in actuated:
        probs.add(path + ("mimic",), f"joint {name!r} is actuated: it has its own value and cannot also mimic", scope)
        return None
    if master not in actuated:
        probs.add(where, f"joint {master!r} is not actuated: only a joint driven by an actuator can be "
                         "mimicked (the elastic model locks the coupling with it)", scope)
        return None
    ref_m = float(getattr(by_name[master], "reference", 0.0))
    ref = float(getattr(joint, "reference", 0.0))
    k, c = float(mimic.multiplier), float(mimic.offset)
    if abs(ref - (k * ref_m + c)) > 1e-9 * (1.0 + abs(ref)):
        probs.add(path + ("mimic",), f"the file's configuration does not satisfy it: reference {ref:.6g} ≠ "
                                     f"{k:.6g} · {ref_m:.6g} + {c:.6g} (SI)", scope)
        return None
    return master, k, c
