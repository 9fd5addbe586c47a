"""``pkm bench``: the keys and the shape of its report, the pose grid, the
scaling variants. No timing is asserted (a benchmark reports ratios; it
neither passes nor fails on speed)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from pkmcli.robot import Robot, load
from pkmcli.studies import bench, bench_poses
from pkmcli.studies.maps import PoseKind

from helpers import ROBOTS, run

KEYS = ("poses_per_second", "single_pose_ms", "opensees_ms_per_pose", "ratio_vs_opensees")


def _has_opensees() -> bool:
    try:
        import openseespy.opensees  # noqa: F401
    except Exception:
        return False
    return True


def bench_json(*args) -> dict:
    r = run("bench", *args, "--format", "json")
    assert r.exit_code == 0, r.output + r.stderr
    return json.loads(r.stdout)


def _positive(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v) and v > 0


def test_delta_json_has_the_fixed_keys():
    out = bench_json(ROBOTS / "delta.yaml", "--poses", "64")
    assert all(k in out for k in KEYS)
    assert _positive(out["poses_per_second"]) and _positive(out["single_pose_ms"])
    assert out["poses"] == 64 and out["pose_kind"] == "task" and out["coordinates"] == ["x", "y", "z"]
    assert out["failed"] == 0 and 0 <= out["batched"] <= 64
    assert "scaling" not in out
    # a box 6x as wide lies partly outside the Delta's workspace: those poses are timed
    assert out["failing_poses"] > 0 and _positive(out["failing_pose_ms"])
    if _has_opensees():
        assert _positive(out["opensees_ms_per_pose"]) and _positive(out["ratio_vs_opensees"])
        assert out["opensees_poses"] == 50
        # the model timed in OpenSees is the same one (one penalty: ~1/1e4)
        assert out["opensees_difference"] < 1e-2
    else:
        assert out["opensees_ms_per_pose"] is None and out["ratio_vs_opensees"] is None


def test_scaling_reports_four_refinements():
    # more poses than pkmcli.fem.reduced.DENSE_BATCH: a few poses of the
    # 64-element variant are condensed densely, seconds each
    out = bench_json(ROBOTS / "delta.yaml", "--poses", "16", "--scaling")
    rows = out["scaling"]
    assert [r["elements"] for r in rows] == [1, 4, 16, 64]
    dof = [r["dof"] for r in rows]
    assert dof == sorted(dof) and len(set(dof)) == 4
    assert all(_positive(r["ms_per_pose"]) for r in rows)
    assert math.isfinite(out["scaling_exponent"])


def test_structure_without_actuated_joints_is_one_pose():
    out = bench_json(ROBOTS / "logan-5-8.yaml")
    assert out["poses"] == 1 and out["pose_kind"] is None
    assert _positive(out["poses_per_second"]) and _positive(out["single_pose_ms"])
    if _has_opensees():
        assert _positive(out["opensees_ms_per_pose"]) and out["opensees_poses"] == 1


def test_map_is_timed_end_to_end_over_the_same_poses():
    """``--map`` runs ``pkm map`` in a fresh process over the benchmark's
    poses; its ratio uses the OpenSees time of the same run."""
    out = bench_json(ROBOTS / "delta.yaml", "--poses", "300", "--map", "--workers", "2")
    assert out["map_poses"] == 300 and out["map_workers"] == 2 and out["map_note"] is None
    assert _positive(out["map_seconds"])
    assert out["map_poses_per_second"] == pytest.approx(300 / out["map_seconds"])
    if _has_opensees():
        per_pose_ms = 1e3 * out["map_seconds"] / 300
        assert out["map_ratio_vs_opensees"] == pytest.approx(out["opensees_ms_per_pose"] / per_pose_ms)
    else:
        assert out["map_ratio_vs_opensees"] is None
    r = run("bench", ROBOTS / "delta.yaml", "--poses", "8", "--map", "--workers", "1")
    assert r.exit_code == 0, r.output + r.stderr
    assert [line.split("  ")[0] for line in r.stdout.splitlines()][-1] == "pkm map"
    assert "8 poses, --workers 1" in r.stdout


def test_map_of_a_structure_without_poses_says_why():
    out = bench_json(ROBOTS / "logan-5-8.yaml", "--map")
    assert out["map_seconds"] is None and out["map_poses_per_second"] is None
    assert "no poses to map" in out["map_note"]


def test_table_lists_the_same_numbers():
    r = run("bench", ROBOTS / "logan-5-8.yaml")
    assert r.exit_code == 0, r.output + r.stderr
    heads = [line.split("  ")[0] for line in r.stdout.splitlines()]
    assert heads == ["robot", "poses", "batch path", "single pose", "exact path", "OpenSees", "ratio vs OpenSees",
                     "failing pose"]


def test_structure_with_idle_motions_is_not_timed_in_opensees():
    """At a point of a spinning rod the file's structure is analysed, with
    its 12 idle spins, which OpenSees cannot remove."""
    out = bench_json(ROBOTS / "delta-clavel.yaml", "--poses", "2", "--point", "c1.long1.top")
    assert out["opensees_ms_per_pose"] is None and out["ratio_vs_opensees"] is None
    assert _positive(out["poses_per_second"])
    if _has_opensees():
        assert "12 idle" in out["opensees_note"]


def test_gauged_idle_spins_are_timed_in_opensees_and_exact_path_timed():
    """At the TCP, Clavel's Delta is solved with its spins gauged: OpenSees
    times the same gauged graph, and its displacements agree."""
    out = bench_json(ROBOTS / "delta-clavel.yaml", "--poses", "8")
    assert out["batched"] == 8 and _positive(out["exact_pose_ms"]) and out["exact_poses"] == 8
    if _has_opensees():
        assert _positive(out["opensees_ms_per_pose"]) and _positive(out["ratio_vs_opensees"])
        assert out["opensees_difference"] < 1e-3


def test_missing_file_exits_2(tmp_path):
    r = run("bench", tmp_path / "nope.yaml")
    assert r.exit_code == 2
    assert "nope.yaml" in r.stderr and "Traceback" not in r.output + r.stderr


@pytest.mark.parametrize("args", [("--poses", "0"), ("--wrench", "1,2,3"), ("--map", "--workers", "0")])
def test_bad_options_exit_2(args):
    assert run("bench", ROBOTS / "delta.yaml", *args).exit_code == 2


def test_per_axis_is_the_smallest_count():
    for n, k in [(1, 3), (8, 3), (9, 3), (20000, 3), (20000, 6), (64, 6), (5, 1)]:
        c = bench_poses.per_axis(n, k)
        assert c**k >= n and (c == 1 or (c - 1) ** k < n)


def test_task_grid_around_the_file_configuration():
    robot = load(ROBOTS / "delta.yaml")
    poses = bench.bench_poses(robot, 30)
    assert poses.kind is PoseKind.TASK and poses.values.shape == (30, 3)
    ref = robot.task_values(robot.pose_solver.task_ref)
    half = bench_poses.TRANSLATION_SPAN * robot.pose_solver.mech.length
    assert np.all(np.abs(poses.values - ref) <= half * (1 + 1e-12))
    # a 4×4×4 grid truncated to 30 rows, the last axis fastest (as pkm map)
    assert np.allclose(poses.values[:4, :2], poses.values[0, :2]) and len(set(poses.values[:4, 2])) == 4
    assert np.array_equal(poses.values, bench.bench_poses(robot, 30).values)


def test_joint_grid_without_tcp_and_no_poses_for_a_structure():
    robot = load(ROBOTS / "delta.yaml")
    no_tcp = Robot(dataclasses.replace(robot.structure, tcp=None))
    poses = bench.bench_poses(no_tcp, 27)
    assert poses.kind is PoseKind.JOINTS and poses.names == robot.actuated
    assert np.allclose(poses.values.mean(axis=0), robot.pose_solver.q_ref)
    assert np.allclose(np.ptp(poses.values, axis=0), 2 * bench_poses.ROTATION_SPAN)
    assert bench.bench_poses(load(ROBOTS / "logan-5-8.yaml"), 10) is None


def test_refined_variant_splits_every_beam():
    robot = load(ROBOTS / "logan-5-8.yaml")
    fine = bench.refined(robot, 4)
    assert all(b.elements == 4 for body in fine.structure.bodies.values() for b in body.beams)
    # the four nodes of the frame (its ends are clamped, not ground), and
    # three interior nodes per member
    assert bench.dof_count(robot) == 6 * 4 and bench.dof_count(fine) == 6 * (4 + 3 * 3)


def test_scaling_exponent_of_a_power_law():
    pts = [bench.ScalingPoint(n, d, 1, 1, 0.01 * d**1.5) for n, d in [(1, 60), (4, 240), (16, 960)]]
    assert bench.scaling_exponent(pts) == pytest.approx(1.5)


def test_all_poses_failing_exits_1():
    """A point of the ground is held rigidly at every pose: no pose is
    solved, so the benchmark measures nothing and exits 1 (DESIGN.md: the
    analysis could not be done)."""
    r = run("bench", ROBOTS.parent / "tests" / "cases" / "serial-rpr.yaml", "--poses", "4", "--point", "ground.O",
            "--format", "json")
    assert r.exit_code == 1, r.output
    assert "all 4 poses failed" in r.stderr
