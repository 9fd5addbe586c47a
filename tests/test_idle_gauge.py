"""Idle spins (a rod between two ball joints, a hexapod leg with a ball at
each end) are gauged out of the solved structure (pkmcli/model/gauge.py),
so that such robots take the batched kinematics and the compiled
condensation, and the gauge does not change the stiffness.

Sources:
- Exactness of the gauge: with idle motions N (zero strain energy, no load
  working on them) and gauge rows G with G N invertible, projecting the
  Lagrange equilibrium K u + Bᵀλ + Gᵀμ = f onto N gives (G N)ᵀ μ = 0, so
  the gauge's multipliers vanish and the displacements are those of the
  structure without it (the minimum of total potential energy over the same
  admissible set modulo N: e.g. K.-J. Bathe, *Finite Element Procedures*,
  2nd ed., 2014, sec. 3.4, constraints by Lagrange multipliers). The
  reference is the exact Lagrange solve of the file's structure, whose
  idle motions pkmcli/fem/solve.py removes by its own gauge rows.
- A leg with a ball joint at each end is a two-force member: its spin about
  its axis changes nothing when the leg carries no torque about that axis
  (statics of a rigid body loaded through two points), so a spherical-
  spherical Gough–Stewart platform has the stiffness of the same platform
  with universal-spherical legs (V. E. Gough, 1956; D. Stewart, "A platform
  with six degrees of freedom", Proc. IMechE 180, 1965).
"""

from __future__ import annotations

import numpy as np
import yaml

import pkmcli
from pkmcli.engine.batched import PoseKind
from pkmcli.engine.exact import analyse
from pkmcli.model.compile import compile_graph

from helpers import ROBOTS, robot_from_dict, run

CLAVEL = ROBOTS / "delta-clavel.yaml"


def _relative(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def _file_structure_stiffness(robot, pose, point=None) -> np.ndarray:
    """The stiffness of the file's structure (idle motions and all) at a solved pose."""
    key = robot.point(point)
    graph = compile_graph(robot.structure, pose.placements, robot.topology)
    task = np.zeros(6, dtype=bool)
    task[list(robot.structure.task_coordinates)] = True
    return analyse(robot.structure, graph, robot.topology.point_node[key], "p", None, task).stiffness


def _grid(robot, half: float, counts) -> np.ndarray:
    ref = robot.task_values(robot.batch_pose_solver.task_ref)
    axes = [np.linspace(c - half, c + half, n) for c, n in zip(ref, counts)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(ref))


def test_clavel_gauges_its_twelve_spins_and_keeps_the_stiffness_of_the_file():
    robot = pkmcli.load(CLAVEL)
    assert len(robot.gauged.spins) == 12
    for tcp in ([0.0, 0.0, -0.9], [0.12, -0.05, -0.85], [-0.1, 0.1, -1.0]):
        res = robot.solve(tcp=tcp, exact=True)
        assert _relative(res.stiffness, _file_structure_stiffness(robot, res.pose)) < 1e-10


def test_clavel_map_is_batched_and_equals_the_exact_path():
    robot = pkmcli.load(CLAVEL)
    grid = _grid(robot, 0.1, (10, 10, 20))  # 2,000 poses
    res = robot.compiled().evaluate(PoseKind.TASK, grid)
    assert np.mean(res.batched) >= 0.95
    for i in range(0, len(grid), 211):
        exact = robot.solve(tcp=grid[i], exact=True)
        assert res.status[i] == "ok"
        assert _relative(res.stiffness[i], exact.stiffness) < 1e-10


def _gough(base_type: str) -> dict:
    doc = yaml.safe_load((ROBOTS / "gough-stewart.yaml").read_text())
    for name in ("baseA", "baseB"):
        joint = doc["templates"]["pair"]["joints"][name]
        if base_type == "spherical":
            joint.pop("axis"), joint.pop("axis2")
        joint["type"] = base_type
    return doc


def test_spherical_spherical_gough_stewart_equals_universal_spherical():
    ss, us = robot_from_dict(_gough("spherical")), robot_from_dict(_gough("universal"))
    assert len(ss.gauged.spins) == 6 and not us.gauged.spins
    ref = ss.task_values(ss.batch_pose_solver.task_ref)
    poses = ref + np.array([[0, 0, 0, 0, 0, 0], [0.05, -0.03, 0.02, 0.05, -0.04, 0.1], [-0.04, 0.06, -0.05, -0.1, 0.05, -0.05]])
    a = ss.compiled().evaluate(PoseKind.TASK, poses)
    b = us.compiled().evaluate(PoseKind.TASK, poses)
    assert a.batched.all() and b.batched.all()
    for i, tcp in enumerate(poses):
        assert _relative(a.stiffness[i], b.stiffness[i]) < 1e-10
        exact = ss.solve(tcp=tcp, exact=True)
        assert _relative(exact.stiffness, _file_structure_stiffness(ss, exact.pose)) < 1e-10
        assert _relative(exact.stiffness, b.stiffness[i]) < 1e-10


def test_a_point_on_a_spinning_rod_is_analysed_without_the_gauge():
    """A moment at a point of a rod would work on its spin: there the
    file's structure answers (its spin is a free direction, reported)."""
    robot = pkmcli.load(CLAVEL)
    res = robot.solve(point="c1.long1.top", tcp=[0.05, 0.0, -0.9])
    assert robot.solved_structure(robot.point("c1.long1.top")) is robot.structure
    assert _relative(res.stiffness, _file_structure_stiffness(robot, res.pose, "c1.long1.top")) < 1e-10


def test_info_still_lists_the_files_idle_motions():
    r = run("info", CLAVEL)
    assert r.exit_code == 0 and "idle mobilities: 12" in r.stdout
