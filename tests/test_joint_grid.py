"""Issue 18: ``pkm map --grid`` in joint space. Grid names that are the
actuated joints make a grid of actuated values (deg for revolute, m for
prismatic joints, as ``--q``); its rows equal ``pkm solve --q`` at the same
values, and its file equals, byte for byte, the map of a ``--poses`` file
of those values."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from helpers import ROBOTS, ROOT, run, solve_json

DELTA = ROBOTS / "delta.yaml"
RPR = ROOT / "tests" / "cases" / "serial-rpr.yaml"  # revolute, prismatic, revolute: all actuated
WRENCH = "0,0,-200,0,0,0"
DELTA_GRID = ["--grid", "c1.motor=10:30:2", "--grid", "c2.motor=40:50:2", "--grid", "c3.motor=70:80:2"]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_joint_grid_maps_the_poses_of_pkm_solve_q(tmp_path):
    out = tmp_path / "j.csv"
    r = run("map", DELTA, *DELTA_GRID, "--wrench", WRENCH, "-o", out)
    assert r.exit_code == 0, r.output
    rows = read_csv(out)
    header = out.read_text().splitlines()[0].split(",")
    assert header[:8] == ["x", "y", "z", "c1.motor", "c2.motor", "c3.motor", "status", "message"]
    # the first grid varies slowest, values in degrees
    typed = [(a, b, c) for a in (10, 30) for b in (40, 50) for c in (70, 80)]
    assert len(rows) == 8
    for row, q in zip(rows, typed):
        assert [float(row[f"c{k}.motor"]) for k in (1, 2, 3)] == list(np.radians(q))
        single = solve_json(DELTA, "--q", ",".join(map(str, q)), "--wrench", WRENCH)
        assert row["status"] == "ok"
        np.testing.assert_allclose([float(row[c]) for c in "xyz"], single["pose"]["tcp"], atol=1e-12)
        d = np.array([float(row[c]) for c in ("disp_x", "disp_y", "disp_z", "rot_x", "rot_y", "rot_z")])
        np.testing.assert_allclose(d, single["displacement"], rtol=1e-10, atol=1e-10 * np.abs(d).max())
    # the same values as a --poses file of actuated joints: the same file
    poses = tmp_path / "p.csv"
    poses.write_text("c1.motor,c2.motor,c3.motor\n" + "".join(
        ",".join(repr(float(v)) for v in np.radians(q)) + "\n" for q in typed))
    out2 = tmp_path / "p-map.csv"
    r = run("map", DELTA, "--poses", poses, "--wrench", WRENCH, "-o", out2)
    assert r.exit_code == 0, r.output
    assert out2.read_bytes() == out.read_bytes()


def test_prismatic_joints_are_gridded_in_metres(tmp_path):
    out = tmp_path / "m.csv"
    r = run("map", RPR, "--grid", "j1=30", "--grid", "j2=0:0.1:2", "--grid", "j3=-20", "-o", out)
    assert r.exit_code == 0, r.output
    rows = read_csv(out)
    assert [float(row["j1"]) for row in rows] == [np.radians(30.0)] * 2
    assert [float(row["j2"]) for row in rows] == [0.0, 0.1]
    for row, j2 in zip(rows, ("0", "0.1")):
        single = solve_json(RPR, "--q", f"30,{j2},-20")
        np.testing.assert_allclose([float(row[c]) for c in ("x", "y", "rz")], single["pose"]["tcp"], atol=1e-12)
        assert float(row["k_x"]) == pytest.approx(1.0 / single["compliance"][0][0], rel=1e-10)


@pytest.mark.parametrize("grids, message", [
    (["c1.motor=0", "c2.motor=0", "c3.motor=0", "x=0"],
     "--grid: task coordinates (x) and actuated joints (c1.motor, c2.motor, c3.motor) mixed"),
    (["c1.motor=0", "c2.motor=0"], "a grid in joint space needs every actuated joint, as --q does "
                                   "(a single value fixes one, e.g. c3.motor=0); none for c3.motor"),
    (["c1.motr=0"], "'c1.motr' is neither a task coordinate (x, y, z) nor an actuated joint "
                    "(c1.motor, c2.motor, c3.motor) of this robot (did you mean 'c1.motor'?)"),
    (["c1.motor=0", "c1.motor=1", "c2.motor=0", "c3.motor=0"], "a coordinate is given twice"),
])
def test_a_bad_joint_grid_is_a_usage_error_naming_the_names(tmp_path, grids, message):
    args = [a for g in grids for a in ("--grid", g)]
    r = run("map", DELTA, *args, "-o", tmp_path / "m.csv")
    assert r.exit_code == 2, r.output
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "m.csv").exists()
