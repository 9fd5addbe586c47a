"""The node graph as an OpenSees model (OpenSeesPy, extra ``[fea]``).

The model is a list of OpenSees commands, executed by OpenSeesPy or
written out as a standalone script (:func:`script`), so both are the same
model:

* beams: ``elasticBeamColumn`` with a ``Linear`` transformation whose
  ``vecxz`` is the section's local z axis;
* joint springs and exact joint relations: ``zeroLength`` elements oriented
  in the joint frame (``-orient``); an exact relation becomes a stiff
  penalty spring and a free direction has no spring at all;
* rigid bodies: ``rigidLink beam`` from the body's first node to each
  other, with the ``Transformation`` constraint handler;
* ground nodes: ``fix``.

OpenSees has no exact constraint in a rotated frame, so the penalty error
(linear in 1/penalty) is removed by Richardson extrapolation over two
penalties (:func:`extrapolate`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from pkmcli.fem.graph import NodeGraph, RelationKind

Command = tuple[str, tuple]

#: Penalty stiffness as multiples of the structure's stiffest element.
PENALTY_FACTORS = (1e3, 1e4)


class Symbol(float):
    """A number that a script writes by name (``kt``, ``kr``)."""

    name: str

    def __new__(cls, name: str, value: float):
        obj = super().__new__(cls, value)
        obj.name = name
        return obj

    def __repr__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Penalty:
    """Penalty stiffness of exact relations: translations (N/m) and
    rotations (N·m/rad)."""

    translational: float
    rotational: float


def reference_stiffness(graph: NodeGraph) -> Penalty:
    """The stiffest element terms of the graph (N/m, N·m/rad)."""
    kt = [b.E * b.A / b.length for b in graph.beams] + [b.E * 12 * max(b.Iy, b.Iz) / b.length**3 for b in graph.beams]
    kr = [max(b.E * max(b.Iy, b.Iz), b.G * b.J) / b.length for b in graph.beams]
    for s in graph.springs:
        kt += [float(v) for v in s.stiffness[:3] if v > 0]
        kr += [float(v) for v in s.stiffness[3:] if v > 0]
    kt_ref = max(kt) if kt else 1e9
    kr_ref = max(kr) if kr else kt_ref * 1e-2
    return Penalty(kt_ref, kr_ref)


def penalties(graph: NodeGraph, factors: tuple[float, ...] = PENALTY_FACTORS) -> list[Penalty]:
    ref = reference_stiffness(graph)
    return [Penalty(f * ref.translational, f * ref.rotational) for f in factors]


def commands(graph: NodeGraph, penalty: Penalty, loads: np.ndarray | None = None) -> list[Command]:
    """OpenSees commands building ``graph`` with exact relations as
    ``penalty`` springs, and a load pattern of ``loads`` (n_nodes, 6)."""
    out: list[Command] = [("wipe", ()), ("model", ("basic", "-ndm", 3, "-ndf", 6))]
    for i, x in enumerate(graph.positions):
        out.append(("node", (i + 1, *map(float, x))))
    for node in np.flatnonzero(graph.fixed):
        out.append(("fix", (int(node) + 1, 1, 1, 1, 1, 1, 1)))
    ele = 0
    mat = 0

    def material(k: float) -> int:
        nonlocal mat
        mat += 1
        out.append(("uniaxialMaterial", ("Elastic", mat, k if isinstance(k, Symbol) else float(k))))
        return mat

    for tag, beam in enumerate(graph.beams, start=1):
        out.append(("geomTransf", ("Linear", tag, *map(float, beam.frame[2]))))
        ele += 1
        i, j = beam.nodes
        out.append(("element", ("elasticBeamColumn", ele, i + 1, j + 1, beam.A, beam.E, beam.G,
                                beam.J, beam.Iy, beam.Iz, tag)))

    def zero_length(nodes, frame, dirs_k):
        nonlocal ele
        if not dirs_k:
            return
        mats = [material(k) for _, k in dirs_k]
        dirs = [d + 1 for d, _ in dirs_k]
        ele += 1
        out.append(("element", ("zeroLength", ele, nodes[0] + 1, nodes[1] + 1, "-mat", *mats,
                                "-dir", *dirs, "-orient", *map(float, frame[0]), *map(float, frame[1]))))

    for rel in graph.relations:
        if rel.kind is RelationKind.RIGID:
            slave, master = rel.nodes
            out.append(("rigidLink", ("beam", master + 1, slave + 1)))
        else:
            kt, kr = Symbol("kt", penalty.translational), Symbol("kr", penalty.rotational)
            zero_length(rel.nodes, rel.frame, [(d, kt if d < 3 else kr) for d in rel.directions])
    for spring in graph.springs:
        zero_length(spring.nodes, spring.frame, [(d, float(k)) for d, k in enumerate(spring.stiffness) if k > 0])

    loads = graph.loads if loads is None else loads
    out += [("timeSeries", ("Linear", 1)), ("pattern", ("Plain", 1, 1))]
    for node in np.flatnonzero(np.any(loads != 0.0, axis=1)):
        out.append(("load", (int(node) + 1, *map(float, loads[node]))))
    out += [
        ("constraints", ("Transformation",)),
        ("numberer", ("RCM",)),
        ("system", ("UmfPack",)),
        ("test", ("NormDispIncr", 1e-12, 10)),
        ("algorithm", ("Linear",)),
        ("integrator", ("LoadControl", 1.0)),
        ("analysis", ("Static",)),
    ]
    return out


class OpenSeesError(RuntimeError):
    """OpenSees could not build or solve the model."""


def opensees() -> ModuleType:
    """OpenSeesPy's ``openseespy.opensees``: the gateway to the optional
    dependency (extra ``[fea]``), imported on first use. Raises what its
    import raises (ImportError, or OSError where a system library such as
    libblas3 is missing)."""
    import openseespy.opensees as ops  # noqa: PLC0415  (optional and heavy: only pkm fea and bench load it)

    return ops


def run(cmds: list[Command], nodes: list[int]) -> np.ndarray:
    """Execute ``cmds`` in OpenSeesPy, analyse, and return the displacements
    (len(nodes), 6) of the given node indices (0-based)."""
    ops = opensees()

    try:
        ops.logFile(os.devnull, "-noEcho")  # keep OpenSees' chatter off the terminal
        for name, args in cmds:
            getattr(ops, name)(*args)
        if ops.analyze(1) != 0:
            raise OpenSeesError("OpenSees analysis failed (singular stiffness?)")
        out = np.array([[ops.nodeDisp(i + 1, d + 1) for d in range(6)] for i in nodes])
    except OpenSeesError:
        raise
    except Exception as exc:  # OpenSeesPy raises a bare OpenSeesError type of its own
        raise OpenSeesError(f"OpenSees failed: {exc}") from None
    finally:
        ops.wipe()
    return out


def extrapolate(values: list[np.ndarray], pens: list[Penalty]) -> np.ndarray:
    """Richardson extrapolation to infinite penalty of results at two
    penalties p1 < p2 whose error is linear in 1/p:
    ``u∞ = (p2·u2 − p1·u1) / (p2 − p1)``."""
    (u1, u2), (p1, p2) = values, (pens[0].translational, pens[1].translational)
    return (p2 * u2 - p1 * u1) / (p2 - p1)


def script(graph: NodeGraph, loads: np.ndarray, point: int, title: str) -> str:
    """A standalone OpenSeesPy script of ``graph`` under ``loads`` that
    analyses it at the two penalties, extrapolates, and prints the
    displacement of node index ``point``."""
    pens = penalties(graph)
    body = [f"    ops.{name}({', '.join(repr(a) for a in args)})" for name, args in commands(graph, pens[0], loads)]
    (p1, p2) = pens
    # text from the robot file (its name, in the title) is data: it enters
    # the script only as a Python string literal written by repr, never as
    # code or inside the docstring, whatever quotes or backslashes it holds
    return "\n".join([
        '"""An OpenSees model written by pkmcli (pkm export --to opensees): see TITLE.',
        "",
        "Units: SI (m, N, rad).",
        "Exact joint relations are stiff zeroLength penalty springs (kt N/m, kr N·m/rad);",
        "their error is linear in 1/penalty and removed by Richardson extrapolation",
        "over two penalties, as pkm fea does.",
        '"""',
        "",
        "import openseespy.opensees as ops",
        "",
        f"TITLE = {title!r}",
        "",
        "",
        "def build(kt, kr):",
        *body,
        "",
        "",
        "def displacement(kt, kr, node):",
        "    build(kt, kr)",
        "    if ops.analyze(1) != 0:",
        "        raise RuntimeError('OpenSees analysis failed')",
        "    d = [ops.nodeDisp(node, k) for k in range(1, 7)]",
        "    ops.wipe()",
        "    return d",
        "",
        "",
        f"P1 = ({p1.translational!r}, {p1.rotational!r})",
        f"P2 = ({p2.translational!r}, {p2.rotational!r})",
        f"NODE = {point + 1}",
        "",
        'if __name__ == "__main__":',
        "    d1 = displacement(*P1, NODE)",
        "    d2 = displacement(*P2, NODE)",
        "    p1, p2 = P1[0], P2[0]",
        "    d = [(p2 * b - p1 * a) / (p2 - p1) for a, b in zip(d1, d2)]",
        "    print(TITLE)",
        "    print('displacement of node', NODE, '(m, rad):', d)",
        "",
    ])
