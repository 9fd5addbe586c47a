"""Cases found in review, each once a silently wrong number
(tests/cases/*.yaml)."""

import numpy as np
import pytest

from helpers import ROOT, run, solve_json

CASES = ROOT / "tests" / "cases"


def test_point_held_by_exact_relations_is_reported_whatever_the_point_order(tmp_path):
    """plate.b of a rigid plate pinned at plate.a can only turn about the
    pin: 3 of its 6 motions are held rigidly, its stiffness is infinite
    there. Once refused, it is now reported (issue 18): 3 held directions
    whatever the order of the plate's points, no displacement under a
    force along one of them (x: b turns about the pin, it cannot move
    along the plate), and the pin takes the force."""
    text = (CASES / "plate-held-by-a-pin.yaml").read_text()
    for order in (text, text.replace("{a: [0, 0, 0], b: [1, 0, 0]}", "{b: [1, 0, 0], a: [0, 0, 0]}")):
        (tmp_path / "plate.yaml").write_text(order)
        out = solve_json(tmp_path / "plate.yaml", "--wrench", "100,0,0,0,0,0")
        assert len(out["held_directions"]) == 3
        np.testing.assert_allclose(out["displacement"], 0.0, atol=1e-15)
        np.testing.assert_allclose(out["reactions"]["pin"]["force"], [-100.0, 0.0, 0.0], atol=1e-9)
        assert out["stiffness"][0][0] is None  # held along x: infinite


def test_a_load_on_an_idle_motion_is_a_mechanism():
    """A flap hinged to the ground moves nothing at the tcp, but a load on
    it is resisted by nothing: exit 1, naming the flap."""
    r = run("solve", CASES / "loaded-idle-flap.yaml")
    assert r.exit_code == 1, r.output
    assert "'flap' (rotation about (0.000, 1.000, 0.000) through (0, 1, 0) m)" in r.stderr


def test_universal_joint_stiffness_after_it_turned_about_its_first_axis():
    """The same arm, turned 30° about the cardan's first axis by the pose
    solver or drawn turned in the file: same compliance. Closed form for a
    moment about x on a 1 m arm tilted by 30° about y: the arm's torsion
    takes cos²30° of it, its bending and the cardan's spring about axis 2
    (50 N·m/deg) sin²30°: C = c²·L/GJ + s²·(L/EI + 1/k₂)."""
    a = solve_json(CASES / "universal-turned.yaml", "--q", "30", "--wrench", "0,0,0,10,0,0")
    b = solve_json(CASES / "universal-drawn-turned.yaml", "--q", "0", "--wrench", "0,0,0,10,0,0")
    np.testing.assert_allclose(a["compliance"], b["compliance"], rtol=1e-9, atol=1e-15)
    E, G, d, L = 210e9, 210e9 / 2.6, 0.03, 1.0
    I = np.pi * d**4 / 64
    k2 = 50 * 180 / np.pi
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    expected = c**2 * L / (G * 2 * I) + s**2 * (L / (E * I) + 1 / k2)
    assert a["compliance"][3][3] == pytest.approx(expected, rel=1e-9)


def _four_bar_without_tcp(tmp_path):
    """robots/four-bar.yaml with its input actuated instead of locked, and
    no tcp."""
    text = (ROOT / "robots" / "four-bar.yaml").read_text()
    text = text.replace("input: {type: fixed, between: [ground.A, crank.A]}",
                        "input: {type: revolute, between: [ground.A, crank.A], axis: [0, 0, 1]}")
    text = text.replace("tcp: coupler.M", "actuated: [input]")
    p = tmp_path / "fb.yaml"
    p.write_text(text)
    return p


def test_actuated_robot_without_tcp(tmp_path):
    fb = _four_bar_without_tcp(tmp_path)
    r = run("solve", fb, "--point", "coupler.M", "--q", "5")
    assert r.exit_code == 0, r.output
    assert "pose: input = 5.000000°" in r.stdout
    assert run("solve", fb, "--point", "coupler.M", "--tcp", "1,2,3").exit_code == 2
    assert run("map", fb, "--point", "coupler.M", "--grid", "x=0:1:2", "-o", tmp_path / "m.csv").exit_code == 2
    poses = tmp_path / "q.csv"
    poses.write_text("input\n0.05\n0.1\n")
    r = run("map", fb, "--point", "coupler.M", "--poses", poses, "-o", tmp_path / "m.csv")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "m.csv").read_text().splitlines()[0].startswith("input,status,")


def test_actuated_joint_between_ground_bodies_is_refused(tmp_path):
    p = tmp_path / "gg.yaml"
    p.write_text(
        "bodies:\n  ground: {type: ground, points: {o: [0, 0, 0]}}\n"
        "  ground2: {type: ground, points: {o: [0, 0, 0]}}\n"
        "joints:\n  gg: {type: revolute, between: [ground.o, ground2.o], axis: [0, 0, 1]}\n"
        "actuated: [gg]\n"
    )
    r = run("validate", p)
    assert r.exit_code == 2 and "joins two ground bodies" in r.stderr


def test_deeply_nested_expression_is_a_located_error(tmp_path):
    p = tmp_path / "deep.yaml"
    p.write_text('parameters: {a: "' + "-" * 990 + '1"}\nbodies: {}\n')
    r = run("validate", p)
    assert r.exit_code == 2 and "deep.yaml:1:17: parameters.a: expression nested too deeply" in r.stderr


def test_failed_map_rows_keep_every_task_coordinate(tmp_path):
    out = tmp_path / "m.csv"
    r = run("map", ROOT / "robots" / "delta.yaml", "--grid", "x=-0.1:3:3", "--grid", "z=-1.0", "-o", out)
    assert r.exit_code == 1
    import csv

    rows = list(csv.DictReader(out.open()))
    assert [row["status"] for row in rows] == ["ok", "unreachable", "unreachable"]
    assert all(row["y"] != "" and abs(float(row["y"])) < 1e-12 for row in rows)  # held at its file value, on failed rows too
