"""Properties that hold for every structure (hypothesis-generated frames):
K is symmetric positive semi-definite; the condensed 6×6 of a constrained
structure is symmetric positive definite; rotating the whole structure by R
maps the 6×6 to blockdiag(R, R)·K·blockdiag(R, R)ᵀ; a file in mm gives the
same SI results as the same file in m."""

import copy

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from pkmcli.fem.assembly import assemble
from pkmcli.model.compile import compile_graph

from helpers import robot_from_dict

coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord, coord)
positive = st.floats(0.5, 2.0)


@st.composite
def frames(draw):
    """A flexible frame: a random tree of beams from clamped ground points,
    plus extra beams closing loops (hyper-static), with random sections,
    section orientations and elastic or exact joints."""
    n_ground = draw(st.integers(1, 2))
    n_free = draw(st.integers(1, 4))
    pts = draw(st.lists(point, min_size=n_ground + n_free, max_size=n_ground + n_free))
    p = np.array(pts)
    dist = np.linalg.norm(p[:, None] - p[None, :], axis=-1) + np.eye(len(p)) * 9
    assume(dist.min() > 0.2)
    names = [f"n{i}" for i in range(len(p))]
    # every free node hangs from an earlier node; every ground node carries a beam
    edges = [(0, n_ground)] + [(draw(st.integers(0, i - 1)), i) for i in range(n_ground + 1, len(p))]
    edges += [(i, draw(st.integers(n_ground, len(p) - 1))) for i in range(1, n_ground)]
    extra = draw(st.lists(st.tuples(st.integers(0, len(p) - 1), st.integers(n_ground, len(p) - 1)), max_size=2))
    edges += [(a, b) for a, b in extra if a != b]
    edges = list(dict.fromkeys(tuple(sorted(e)) for e in edges))
    beams = []
    for a, b in edges:
        d = p[b] - p[a]
        z = np.array(draw(point)) + 1e-3
        assume(np.linalg.norm(np.cross(d, z)) > 0.2 * np.linalg.norm(d) * np.linalg.norm(z))
        beams.append({"between": [names[a], names[b]], "section": f"s{len(beams) % 2}",
                      "material": "m", "z_axis": z.tolist(), "elements": draw(st.integers(1, 2))})
    sections = {
        f"s{i}": {"A": 1e-4 * draw(positive), "Iy": 1e-8 * draw(positive),
                  "Iz": 1e-8 * draw(positive), "J": 1e-8 * draw(positive)} for i in range(2)
    }
    joints = {}
    for i in range(n_ground):
        j = {"type": "fixed", "between": [f"ground.{names[i]}", f"frame.{names[i]}"]}
        if draw(st.booleans()):
            j["axis"] = (np.array(draw(point)) + [2.0, 0, 0]).tolist()
            j["y_axis"] = (np.array(draw(point)) + [0, 2.0, 0]).tolist()
            j["stiffness"] = {"rx": 1e4 * draw(positive), "ty": 1e7 * draw(positive)}
        joints[f"clamp{i}"] = j
    return {
        "materials": {"m": {"E": 2e11 * draw(positive), "nu": 0.3}},
        "sections": sections,
        "bodies": {
            "ground": {"type": "ground", "points": {names[i]: list(pts[i]) for i in range(n_ground)}},
            "frame": {"type": "flexible", "points": dict(zip(names, map(list, pts))), "beams": beams},
        },
        "joints": joints,
        "tcp": f"frame.{names[-1]}",
    }


def rotated(doc, R):
    doc = copy.deepcopy(doc)
    for body in doc["bodies"].values():
        body["points"] = {k: (R @ v).tolist() for k, v in body["points"].items()}
        for b in body.get("beams", []):
            b["z_axis"] = (R @ b["z_axis"]).tolist()
    for j in doc["joints"].values():
        for key in ("axis", "y_axis"):
            if key in j:
                j[key] = (R @ j[key]).tolist()
    return doc


def in_mm(doc):
    """The same structure written in mm (moduli in N/mm², stiffness N/mm,
    N·mm/rad)."""
    doc = copy.deepcopy(doc)
    doc["units"] = {"length": "mm"}
    for body in doc["bodies"].values():
        body["points"] = {k: [1e3 * c for c in v] for k, v in body["points"].items()}
    for m in doc["materials"].values():
        m["E"] *= 1e-6
    for s in doc["sections"].values():
        s.update(A=s["A"] * 1e6, Iy=s["Iy"] * 1e12, Iz=s["Iz"] * 1e12, J=s["J"] * 1e12)
    for j in doc["joints"].values():
        for d in j.get("stiffness", {}):
            j["stiffness"][d] *= 1e-3 if d.startswith("t") else 1e3
    return doc


def scaled_close(a, b, rtol):
    scale = np.sqrt(np.outer(np.abs(np.diag(b)), np.abs(np.diag(b))))
    return (np.abs(a - b) <= rtol * np.maximum(np.abs(b), scale)).all()


SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])


@SETTINGS
@given(frames())
def test_assembled_stiffness_is_symmetric_positive_semidefinite(doc):
    robot = robot_from_dict(doc)
    K = assemble(compile_graph(robot.structure)).K.toarray()
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    w = np.linalg.eigvalsh(K)
    assert w.min() >= -1e-10 * w.max()


@SETTINGS
@given(frames())
def test_condensed_stiffness_is_symmetric_positive_definite(doc):
    res = robot_from_dict(doc).solve()
    K = res.stiffness
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    np.linalg.cholesky(K)  # raises unless positive definite
    assert scaled_close(res.compliance @ K, np.eye(6), 1e-8)


@SETTINGS
@given(frames(), st.tuples(coord, coord, coord), st.floats(0.1, 3.0))
def test_rigid_rotation_of_the_structure_rotates_the_stiffness(doc, axis, angle):
    assume(np.linalg.norm(axis) > 0.1)
    k = np.array(axis) / np.linalg.norm(axis)
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx
    K0 = robot_from_dict(doc).solve().stiffness
    K1 = robot_from_dict(rotated(doc, R)).solve().stiffness
    B = np.kron(np.eye(2), R)
    assert scaled_close(K1, B @ K0 @ B.T, 1e-8)


@SETTINGS
@given(frames())
def test_a_file_in_mm_gives_the_same_si_results(doc):
    a = robot_from_dict(doc).solve(wrench=[10, -20, 30, 1, 2, 3])
    b = robot_from_dict(in_mm(doc)).solve(wrench=[10, -20, 30, 1, 2, 3])
    assert scaled_close(b.stiffness, a.stiffness, 1e-9)
    np.testing.assert_allclose(b.displacement, a.displacement, rtol=1e-9, atol=1e-12 * np.abs(a.displacement).max())
    np.testing.assert_allclose(b.position, a.position, rtol=1e-12, atol=1e-15)


@SETTINGS
@given(frames())
def test_reduced_model_equals_the_lagrange_solve(doc):
    """The compiled path (relations eliminated by substitution, block
    condensation) equals the plain Lagrange solve to 1e-10 (issue 6) on
    every generated frame, springs and loops closed by beams included."""
    robot = robot_from_dict(doc)
    w = np.array([10.0, -20.0, 30.0, 1.0, -2.0, 3.0])
    fast = robot.compiled().evaluate(None, None, w)
    plain = robot.solve(wrench=w, exact=True)
    assert fast.status == ["ok"]
    assert scaled_close(fast.stiffness[0], plain.stiffness, 1e-10)
    assert np.abs(fast.displacement[0] - plain.displacement).max() <= 1e-10 * np.abs(plain.displacement).max()
