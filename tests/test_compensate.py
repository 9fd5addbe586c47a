"""``pkm compensate``: the compensated command, loaded, lands on the target.
The landing is checked here by an independent solve at the command (the
loaded TCP = commanded pose + the deflection under the wrench)."""

import csv
import json

import numpy as np
import pytest

from pkmcli.robot import load
from pkmcli.studies.compensation import compensate, loaded_task

from helpers import ROBOTS, run


@pytest.mark.parametrize("name", ["delta.yaml", "delta-joint-stiffness.yaml"])
def test_compensated_commands_land_within_a_nanometre(name):
    robot = load(ROBOTS / name)
    rng = np.random.default_rng(7)
    targets = np.column_stack([rng.uniform(-0.25, 0.25, 20), rng.uniform(-0.25, 0.25, 20), rng.uniform(-1.25, -0.95, 20)])
    for target in targets:
        wrench = np.concatenate([rng.uniform(-100, 100, 2), [-200.0], rng.uniform(-5, 5, 3)])
        c = compensate(robot, target, wrench)
        res = robot.solve(tcp=c.command_task, wrench=wrench)
        landed = res.pose.task[:3] + res.displacement[:3]
        assert np.abs(landed - target).max() <= 1e-9
        # the correction is the deflection, not nothing
        assert np.abs(c.command_task - target).max() > 1e-6
        np.testing.assert_allclose(res.pose.q, c.command_q, rtol=0, atol=1e-9)


def test_rotational_task_coordinates_are_compensated_too():
    robot = load(ROBOTS / "gough-stewart.yaml")
    target = np.array([0.05, -0.02, 0.85, *np.radians([3, -2, 5])])
    wrench = np.array([100.0, 50, 200, 3, 5, 9])
    c = compensate(robot, target, wrench)
    res = robot.solve(tcp=c.command_task, wrench=wrench)
    landed = loaded_task(res.pose.task, res.displacement)
    L = robot.mechanism.length
    assert np.abs(landed[:3] - target[:3]).max() <= 1e-9
    assert np.abs(landed[3:] - target[3:]).max() * L <= 1e-9


def test_cli_one_target_and_a_list(tmp_path):
    r = run("compensate", ROBOTS / "delta-joint-stiffness.yaml", "--tcp", "0.1,-0.2,-1.1",
            "--wrench", "0,0,-200,0,0,0", "--format", "json")
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["error"] <= 1e-9 and len(out["command"]["q"]) == 3 and len(out["command"]["tcp"]) == 3
    assert out["target"] == [0.1, -0.2, -1.1]
    t = run("compensate", ROBOTS / "delta-joint-stiffness.yaml", "--tcp", "0.1,-0.2,-1.1", "--wrench", "0,0,-200,0,0,0")
    assert t.exit_code == 0 and "remaining error" in t.stdout and "c1.motor" in t.stdout
    poses = tmp_path / "targets.csv"
    poses.write_text("x,y,z\n0.1,0.1,-1.0\n0.0,0.0,-1.2\n2,2,-1\n")
    out_csv = tmp_path / "comp.csv"
    r = run("compensate", ROBOTS / "delta.yaml", "--poses", poses, "--wrench", "0,0,-200,0,0,0", "-o", out_csv)
    assert r.exit_code == 1 and "1 of 3 targets" in r.stderr
    rows = list(csv.DictReader(open(out_csv)))
    assert [row["status"] for row in rows] == ["ok", "ok", "unreachable"]
    assert float(rows[0]["error"]) <= 1e-9 and rows[2]["cmd_x"] == ""
    assert set(rows[0]) >= {"x", "y", "z", "cmd_x", "cmd_y", "cmd_z", "c1.motor", "c2.motor", "c3.motor", "error"}


@pytest.mark.parametrize("args, message", [
    (("--wrench", "0,0,-200,0,0,0"), "exactly one of --tcp or --poses"),
    (("--tcp", "0,0,-1", "--wrench", "0,0,-200,0,0,0", "-o", "x.csv"), "-o goes with --poses"),
    (("--tcp", "0,0", "--wrench", "0,0,-200,0,0,0"), "expected 3 task coordinates"),
])
def test_bad_compensations_are_usage_errors(args, message):
    r = run("compensate", ROBOTS / "delta.yaml", *args)
    assert r.exit_code == 2 and message in r.stderr and "Traceback" not in r.output


def test_no_load_needs_no_correction():
    robot = load(ROBOTS / "delta.yaml")
    c = compensate(robot, np.array([0.0, 0.0, -0.9]), np.zeros(6))
    assert c.iterations == 1 and np.array_equal(c.command_task, c.target)


@pytest.mark.parametrize("rz", [-180.0, 179.99])
def test_a_half_turn_is_compensated(rz):
    # a rotation vector jumps by 2π r/|r| at a half turn: the loaded TCP's
    # rotation is taken in the representation nearest to the target's
    robot = load(ROBOTS / "gough-stewart.yaml")
    target = np.array([0.0, 0.0, 0.9, 0.0, 0.0, np.radians(rz)])
    wrench = np.array([0.0, 0, -1000, 0, 0, 50])
    c = compensate(robot, target, wrench)
    res = robot.solve(tcp=c.command_task, wrench=wrench)
    from pkmcli.fem.frames import exp_rotation, log_rotation

    landed = loaded_task(res.pose.task, res.displacement)
    assert np.abs(landed[:3] - target[:3]).max() <= 1e-9
    turn = log_rotation(exp_rotation(landed[3:]) @ exp_rotation(target[3:]).T)
    assert np.linalg.norm(turn) * robot.mechanism.length <= 1e-9


def test_a_divergent_correction_is_an_analysis_failure():
    r = run("compensate", ROBOTS / "delta.yaml", "--tcp", "0,0,-1.0", "--wrench", "0,0,-1e7,0,0,0")
    assert r.exit_code == 1 and "diverge" in r.stderr and "Traceback" not in r.output


def test_a_maps_own_csv_gives_the_targets(tmp_path):
    # `pkm map` writes the task columns next to the actuated values and the
    # results (status, disp_*, indices); compensate reads the file as
    # `map --poses` does and takes its targets from the task columns
    map_csv = tmp_path / "map.csv"
    r = run("map", ROBOTS / "delta.yaml", "--grid", "x=-0.1:0.1:2", "--grid", "y=0:0.05:2", "--grid", "z=-1.05",
            "--wrench", "0,0,-200,0,0,0", "-o", map_csv)
    assert r.exit_code == 0, r.stderr
    out_csv = tmp_path / "out.csv"
    r = run("compensate", ROBOTS / "delta.yaml", "--poses", map_csv, "--wrench", "0,0,-200,0,0,0", "-o", out_csv)
    assert r.exit_code == 0, r.stderr
    mapped = list(csv.DictReader(open(map_csv)))
    rows = list(csv.DictReader(open(out_csv)))
    assert {"c1.motor", "status", "disp_z", "kt_min"} <= set(mapped[0])
    assert len(rows) == len(mapped) == 4
    for m, row in zip(mapped, rows):
        assert [float(row[c]) for c in "xyz"] == [float(m[c]) for c in "xyz"]
        assert row["status"] == "ok" and float(row["error"]) <= 1e-9
        # the command is the map's pose corrected, not the map's actuated values
        assert float(row["c1.motor"]) != float(m["c1.motor"])


def test_targets_are_task_columns_only(tmp_path):
    # a file of actuated values poses a map, but holds no target
    joints = tmp_path / "joints.csv"
    joints.write_text("c1.motor,c2.motor,c3.motor\n0.7,0.7,0.7\n")
    partial = tmp_path / "partial.csv"
    partial.write_text("x,y,c1.motor,c2.motor,c3.motor\n0,0,0.7,0.7,0.7\n")
    for poses, message in ((joints, "no columns named after the task coordinates (x, y, z)"),
                           (partial, "a target needs every task coordinate (x, y, z); no column z")):
        r = run("compensate", ROBOTS / "delta.yaml", "--poses", poses, "--wrench", "0,0,-200,0,0,0",
                "-o", tmp_path / "out.csv")
        assert r.exit_code == 2 and message in r.stderr and "Traceback" not in r.output
