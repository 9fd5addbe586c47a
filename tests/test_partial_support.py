"""Output at partly supported points (issue 18, item 4) and the count of
a mechanism's free motions (item 5).

tests/cases/two-span-beam.yaml: a continuous beam along x over two spans
a = AB and b = BC, pinned at A (tx, ty, tz and the torsion rx held), on
rollers at B and C (ty, tz held). Its point B can move along x, turn
about x, y and z, and is held along y and z. Euler–Bernoulli closed forms,
E, G, A, Iy, Iz, J as in the file (Iy: bending in the x–z plane, w and θy;
Iz: in the x–y plane, v and θz):

- axial and torsional compliance at B: span AB alone, held at A:
  a/EA and a/GJ (a bar and a shaft fixed at one end; Gere & Goodno,
  Mechanics of Materials, §2.2 and §3.3).
- rotational compliance at the interior support B: each span is a beam
  simply supported at both ends, turned at B by its share of the moment;
  its rotational stiffness there is 3EI/L (far end pinned: the modified
  stiffness factor of moment distribution, Hibbeler, Structural
  Analysis, §12.3; from a simply supported beam's end rotation under an
  end moment, θ = M L/3EI, Gere & Goodno, Appendix G). The spans act in
  parallel: C_θθ = 1 / (3EI/a + 3EI/b) = a b / (3EI (a + b)).
- carry-over: the far, pinned end of a span turned by θ at B turns by
  −θ/2 (slope-deflection, M_far = (2EI/L)(2θ_far + θ_near) = 0; Hibbeler
  §11.1).
- reactions of a moment M at B: span AB takes M_AB = M b/(a+b) and
  span BC M_BC = M a/(a+b) (shares of 3EI/a and 3EI/b), each balanced by a
  couple of its support forces: ±M_AB/a at A, ±M_BC/b at C; a force at B
  along a held direction goes straight into B's roller.
"""

import json

import numpy as np
import pytest

from pkmcli.cli.render import result_table
from pkmcli.errors import AnalysisError, MechanismError
from pkmcli.robot import load

from helpers import ROOT, robot_from_yaml, run

CASES = ROOT / "tests" / "cases"
BEAM = CASES / "two-span-beam.yaml"
# the file's numbers (SI)
E, G, AREA, IY, IZ, J = 210e9, 80e9, 8.0e-4, 1.2e-7, 3.0e-8, 5.0e-8
SPAN_A, SPAN_B = 0.6, 0.9
WRENCH = np.array([1000.0, 300.0, -2000.0, 50.0, 80.0, -40.0])
RTOL = 1e-9


def _bending(I: float) -> float:
    """Rotational compliance at B of the two spans in parallel (module
    docstring): a b / (3EI (a + b))."""
    return SPAN_A * SPAN_B / (3.0 * E * I * (SPAN_A + SPAN_B))


#: the compliance at B: zero along the held y and z
COMPLIANCE_B = np.diag([SPAN_A / (E * AREA), 0.0, 0.0, SPAN_A / (G * J), _bending(IY), _bending(IZ)])


def _close(actual, expected, scale: float) -> None:
    """Equal to RTOL relative to ``scale`` (the size of the quantity)."""
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


@pytest.fixture(scope="module")
def beam():
    return load(BEAM)


@pytest.fixture(scope="module")
def loaded(beam):
    return beam.solve(wrench=WRENCH)


def test_roller_point_compliance_in_its_free_directions(loaded):
    """At the roller B: the closed-form compliance in x, θx, θy, θz, zero
    in the held y and z; the stiffness NaN (infinite) in their rows and
    columns and the inverse of the compliance elsewhere."""
    np.testing.assert_array_equal(loaded.held_directions, [[0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0]])
    assert loaded.free_directions.shape == (0, 6)
    _close(loaded.compliance, COMPLIANCE_B, COMPLIANCE_B.max())
    K = loaded.stiffness
    held = np.array([False, True, True, False, False, False])
    assert np.isnan(K[held]).all() and np.isnan(K[:, held]).all()
    movable = np.ix_(~held, ~held)
    expected = np.diag(1.0 / np.diag(COMPLIANCE_B)[~held])
    _close(K[movable], expected, expected.max())


def test_roller_point_displacement_and_node_displacements(loaded):
    """Under the wrench at B: B moves by the compliance times the wrench
    (nothing along y and z); A and C turn by −1/2 of B's bending rotations
    (carry-over), C slides with B along x and twists with it."""
    u = COMPLIANCE_B @ WRENCH
    _close(loaded.displacement, u, np.abs(u).max())
    nodes = dict(zip(loaded.node_names, loaded.node_displacements))
    _close(nodes["beam.B"], u, np.abs(u).max())
    expected_a = [0.0, 0.0, 0.0, 0.0, -u[4] / 2, -u[5] / 2]  # the pin holds tx and the torsion
    expected_c = [u[0], 0.0, 0.0, u[3], -u[4] / 2, -u[5] / 2]
    _close(nodes["beam.A"], expected_a, np.abs(u).max())
    _close(nodes["beam.C"], expected_c, np.abs(u).max())


def test_reactions_at_the_held_directions_balance_the_load(loaded):
    """The supports' reactions (closed forms of the module docstring), and
    with the wrench at B they are in equilibrium: the force and the moment
    about B sum to zero."""
    Fx, _, _, Mx, My, Mz = WRENCH
    a, b = SPAN_A, SPAN_B
    ra = np.array([-Fx, Mz * b / (a * (a + b)), -My * b / (a * (a + b))])
    rc = np.array([0.0, -Mz * a / (b * (a + b)), My * a / (b * (a + b))])
    rb = -WRENCH[:3] - ra - rc  # what the pin and roller C leave to B (0 along x)
    r = {j.joint: j for j in loaded.reactions}
    size = np.abs(WRENCH).max()
    for name, force in (("pin", ra), ("roller_b", rb), ("roller_c", rc)):
        _close(r[name].force, force, size)
    _close(r["pin"].moment, [-Mx, 0.0, 0.0], size)
    _close(r["roller_b"].moment, 0.0, size)
    # equilibrium of the beam about B (x_B = a): sum of F and of (x − x_B) × F + M
    at = {"pin": [-a, 0.0, 0.0], "roller_b": [0.0, 0.0, 0.0], "roller_c": [b, 0.0, 0.0]}
    force = WRENCH[:3] + sum(r[n].force for n in at)
    moment = WRENCH[3:] + sum(np.cross(at[n], r[n].force) + r[n].moment for n in at)
    _close(force, 0.0, size)
    _close(moment, 0.0, size)


def test_a_spring_support_direction_is_not_held(beam):
    """roller_c made elastic along z (1e6 N/m): the point C is held along y
    only, and its compliance along z is the spring in parallel with the
    beam: the overhang BC a cantilever from B (b³/3EI), B turned by span
    AB (3EI/a, far end pinned): w/F = b²(a + b)/3EI (Gere & Goodno,
    Appendix G; Hibbeler §12.3)."""
    spring = 1e6
    text = BEAM.read_text().replace(
        "roller_c: {type: fixed, between: [ground.C, beam.C], stiffness: {tx: 0, rx: 0, ry: 0, rz: 0}}",
        "roller_c: {type: fixed, between: [ground.C, beam.C], axis: [1, 0, 0], y_axis: [0, 1, 0],\n"
        f"             stiffness: {{tx: 0, tz: {spring}, rx: 0, ry: 0, rz: 0}}}}",
    )
    assert text != BEAM.read_text()
    res = robot_from_yaml(text).solve(point="end")
    np.testing.assert_array_equal(res.held_directions, [[0, 1, 0, 0, 0, 0]])
    beam_stiffness = 3.0 * E * IY / (SPAN_B**2 * (SPAN_A + SPAN_B))
    _close(res.compliance[2, 2], 1.0 / (spring + beam_stiffness), 1.0 / spring)
    assert np.isfinite(res.stiffness[2, 2]) and np.isnan(res.stiffness[1]).all()


def test_pkm_solve_json_and_table_at_the_roller():
    """One real run of ``pkm solve --format json``: held_directions, the
    stiffness null where infinite, the compliance 0 there, every earlier
    key kept; and the table marks the held entries."""
    r = run("solve", BEAM, "--wrench", ",".join(map(str, WRENCH)), "--format", "json")
    assert r.exit_code == 0, r.output + r.stderr
    out = json.loads(r.stdout)
    for key in ("point", "position", "stiffness", "compliance", "wrench", "displacement", "pose", "reactions",
                "node_displacements", "free_directions", "idle", "condition", "units"):
        assert key in out
    assert out["held_directions"] == [[0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0]]
    assert out["free_directions"] == []
    K = out["stiffness"]
    assert all(K[i][j] is None for i in range(6) for j in range(6) if 1 in (i, j) or 2 in (i, j))
    assert all(K[i][j] is not None for i in (0, 3, 4, 5) for j in (0, 3, 4, 5))
    C = np.array(out["compliance"])
    assert (C[[1, 2]] == 0.0).all() and (C[:, [1, 2]] == 0.0).all()
    u = COMPLIANCE_B @ WRENCH
    _close(out["displacement"], u, np.abs(u).max())


def test_table_shows_the_held_directions(loaded):
    text = result_table(loaded.static, "two-span-beam.yaml")
    assert "held rigidly by exact relations along" in text
    rows = {line.split()[0]: line.split()[1:4] for line in text.splitlines() if line.split()[:1] in (["Kᵢᵢ"], ["1/Cᵢᵢ"])}
    assert rows["Kᵢᵢ"][1:] == ["held", "held"] and rows["1/Cᵢᵢ"][1:] == ["held", "held"]
    # Kᵢᵢ and 1/Cᵢᵢ along y, z; two principal stiffnesses; rows y, z and columns y, z of the 6×6
    assert text.count("held") >= 2 + 2 + 2 + 6 + 6 + 4 + 4


def test_a_point_of_the_ground_keeps_its_error(beam):
    """Held in all six directions, nothing can be reported: exit 1's reason."""
    with pytest.raises(AnalysisError, match="held rigidly .* a point of the ground"):
        beam.solve(point="ground.B")


SLIDER = """
materials: {steel: {E: 210e9, nu: 0.3}}
sections: {bar: {shape: rectangle, width: 0.02, height: 0.05}}
bodies:
  ground: {type: ground, points: {root: [0, 0, 0]}}
  beam:
    type: flexible
    points: {root: [0, 0, 0], tip: [1, 0, 0]}
    beams: [{between: [root, tip], section: bar, material: steel, z_axis: [0, 0, 1]}]
joints:
  clamp: {type: fixed, between: [ground.root, beam.root], stiffness: CLAMP}
tcp: beam.tip
"""


def test_a_mechanism_counts_its_free_motions_and_names_a_simple_basis():
    """A beam whose clamp holds its rotations only can translate freely in
    x, y and z: three independent free motions, named as pure translations
    (not one skewed motion). With its translations held and its rotations
    free it turns about y and z through the clamp (its rotation about x
    moves the tip along no task coordinate: it is a free direction)."""
    translating = robot_from_yaml(SLIDER.replace("CLAMP", "{tx: 0, ty: 0, tz: 0}"))
    with pytest.raises(MechanismError) as exc:
        translating.solve()
    msg = str(exc.value)
    assert "3 independent free motions" in msg, msg
    assert ("free motion of 'beam' (translation along (1.000, 0.000, 0.000)), (translation along "
            "(0.000, 1.000, 0.000)), (translation along (0.000, 0.000, 1.000))") in msg, msg
    turning = robot_from_yaml(SLIDER.replace("CLAMP", "{rx: 0, ry: 0, rz: 0}"))
    with pytest.raises(MechanismError) as exc:
        turning.solve()
    msg = str(exc.value)
    assert ("free motion of 'beam' (rotation about (0.000, 1.000, 0.000) through (0, 0, 0) m), "
            "(rotation about (0.000, 0.000, 1.000) through (0, 0, 0) m): 2 independent free motions") in msg, msg
