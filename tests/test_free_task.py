"""Task coordinates mean what a kinematician means: the listed ones are
posed, the others follow from the mechanism, unless the file holds them.

Sources:
- Planar five-bar (5R) inverse kinematics, elbows out: each elbow B_i is an
  intersection of the circles |B − A_i| = l1 and |C − B| = l2, so
  q_i = atan2(C − A_i) ± acos((l1² + d_i² − l2²)/(2 l1 d_i)), d_i = |C − A_i|
  (J.-P. Merlet, *Parallel Robots*, 2nd ed., Springer, 2006, ch. 4,
  inverse kinematics of planar robots; the law of cosines).
- Its in-plane stiffness at C: each distal link, pinned at both ends, is a
  two-force member (axial force along u_i = (C − B_i)/l2 only), in series
  with its proximal link cantilevered at the locked motor, loaded at its tip
  B_i by that force: along the link l1/EA1, across it the tip deflection of
  a cantilever l1³/3EI1 (Gere & Goodno, *Mechanics of Materials*, table of
  cantilever deflections, case of a tip load). With γ_i the angle between
  u_i and the proximal link, 1/k_i = l2/EA2 + cos²γ_i l1/EA1 +
  sin²γ_i l1³/3EI1, and K = Σ k_i u_i u_iᵀ (the direct stiffness method for
  a joint held by two bars: A. Kassimali, *Matrix Analysis of Structures*,
  2nd ed., Cengage, 2012, ch. 3).
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import pkmcli
from pkmcli.cli.main import cli
from pkmcli.engine.batched import PoseKind
from pkmcli.errors import InputError

from helpers import ROBOTS, write_yaml

FIVE_BAR = ROBOTS / "five-bar.yaml"
# robots/five-bar.yaml: motors at (∓a, 0, 0), links l1, l2, rectangles of steel
A, L1, L2, E = 0.100, 0.250, 0.300, 210e9
AREA1, AREA2 = 0.025 * 0.012, 0.015 * 0.010
I1 = 0.012 * 0.025**3 / 12  # in-plane bending of the proximal link: width 0.025 in the plane
# a 3 × 3 grid over the workspace, and its corners pushed out
GRID = np.array([[x, y] for x in (-0.08, 0.0, 0.07) for y in (0.27, 0.35, 0.43)])


def closed_form_q(c: np.ndarray) -> np.ndarray:
    """Actuated angles (rad) of the elbows-out branch at C = (x, y)."""
    out = []
    for sign, ax in ((+1.0, -A), (-1.0, A)):
        v = c - np.array([ax, 0.0])
        d = np.hypot(*v)
        out.append(np.arctan2(v[1], v[0]) + sign * np.arccos((L1**2 + d**2 - L2**2) / (2 * L1 * d)))
    return np.array(out)


def closed_form_stiffness(c: np.ndarray) -> np.ndarray:
    """In-plane 2×2 translational stiffness at C (N/m), two-force model."""
    K = np.zeros((2, 2))
    for q, ax in zip(closed_form_q(c), (-A, A)):
        b = np.array([ax, 0.0]) + L1 * np.array([np.cos(q), np.sin(q)])
        u = (c - b) / np.linalg.norm(c - b)
        cos_g = u @ np.array([np.cos(q), np.sin(q)])
        flex = L2 / (E * AREA2) + cos_g**2 * L1 / (E * AREA1) + (1 - cos_g**2) * L1**3 / (3 * E * I1)
        K += np.outer(u, u) / flex
    return K


def test_five_bar_tcp_is_the_closed_form_inverse_kinematics_and_two_force_stiffness():
    robot = pkmcli.load(FIVE_BAR)
    assert robot.determinacy.exact
    for c in GRID:
        res = robot.solve(tcp=c, exact=True)
        np.testing.assert_allclose(res.pose.q, closed_form_q(c), rtol=0, atol=1e-10)
        C_xy = np.linalg.inv(res.stiffness)[:2, :2]
        expected = np.linalg.inv(closed_form_stiffness(c))
        assert np.abs(C_xy - expected).max() < 1e-9 * np.abs(expected).max()
        # the distal link turned: the free rotation follows the mechanism
        assert abs(res.pose.task[5]) > 1e-3 or np.allclose(c, [0.0, 0.35])


def test_five_bar_map_over_its_workspace_is_every_pose_ok_and_batched():
    robot = pkmcli.load(FIVE_BAR)
    xs, ys = np.linspace(-0.1, 0.1, 7), np.linspace(0.25, 0.45, 7)
    grid = np.array([[x, y] for x in xs for y in ys])
    res = robot.compiled().evaluate(PoseKind.TASK, grid)
    assert res.status == ["ok"] * len(grid)
    assert res.batched.all()
    for i in range(0, len(grid), 6):
        np.testing.assert_allclose(res.q[i], closed_form_q(grid[i]), rtol=0, atol=1e-10)


def test_five_bar_through_the_cli(tmp_path):
    out = tmp_path / "m.csv"
    r = CliRunner().invoke(cli, ["map", str(FIVE_BAR), "--grid", "x=-0.1:0.1:3", "--grid", "y=0.25:0.45:3",
                                 "-o", str(out)])
    assert r.exit_code == 0, r.output
    rows = out.read_text().splitlines()[1:]
    assert len(rows) == 9 and all(",ok," in row for row in rows)
    r = CliRunner().invoke(cli, ["solve", str(FIVE_BAR), "--tcp", "0.03,0.32", "--format", "json"])
    assert r.exit_code == 0, r.output


def _derived(tmp_path, text: str):
    return pkmcli.load(write_yaml(tmp_path, f"extends: {ROBOTS / 'planar-3rrr.yaml'}\n" + text))


def test_planar_3rrr_with_rz_free_is_refused_before_any_pose_and_with_rz_held_is_today(tmp_path):
    free = _derived(tmp_path, "task: [x, y]\n")
    with pytest.raises(InputError, match=r"leave 1 motion of the TCP free: list or hold 1 more of rz"):
        free.solve(tcp=[0.01, 0.02])
    # by actuated values the orientation follows the mechanism
    today = pkmcli.load(ROBOTS / "planar-3rrr.yaml")
    moved = today.solve(tcp=[0.01, 0.02, np.radians(4.0)])
    by_q = free.solve(q=moved.pose.q)
    np.testing.assert_allclose(by_q.pose.task, moved.pose.task, atol=1e-12)
    held = _derived(tmp_path, "task: [x, y]\nhold: {rz: 4}\n")
    for exact in (False, True):
        a = held.solve(tcp=[0.01, 0.02], exact=exact)
        b = today.solve(tcp=[0.01, 0.02, np.radians(4.0)], exact=exact)
        np.testing.assert_allclose(a.pose.q, b.pose.q, atol=1e-12)
        np.testing.assert_allclose(a.stiffness, b.stiffness, rtol=1e-10, atol=1e-10 * np.abs(b.stiffness).max())


def test_a_held_coordinate_the_mechanism_sets_is_a_located_error(tmp_path):
    path = write_yaml(tmp_path, f"extends: {ROBOTS / 'delta.yaml'}\nhold: {{rx: 0}}\n")
    r = CliRunner().invoke(cli, ["solve", str(path), "--tcp", "0,0,-0.9"])
    assert r.exit_code == 2
    assert f"{path}:2:" in r.output and "hold.rx" in r.output and "already sets rx" in r.output
    r = CliRunner().invoke(cli, ["info", str(path)])
    assert r.exit_code == 0 and "already sets rx" in r.output
