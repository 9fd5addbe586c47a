"""The 6-UPS Gough–Stewart platform of ``robots/gough-stewart.yaml``.

Legs and platform are rigid and the only compliance is the stiffness
``K_act`` of the six actuated prismatic joints, so the TCP stiffness is
exactly the classical stiffness mapping of a parallel manipulator,

    K = Jᵀ · diag(k) · J,    J_i = [e_iᵀ, (r_i × e_i)ᵀ],

with e_i the unit vector of leg i (base to platform) and r_i the platform
attachment point relative to the TCP (Gosselin, "Stiffness mapping for
parallel manipulators", IEEE Trans. Robotics and Automation 6(3):377–382,
1990: K = Jᵀ diag(k) J for actuator stiffnesses k_i; Merlet, *Parallel
Robots*, 2nd ed., Springer 2006, ch. 3 "Inverse kinematics" and ch. 8
"Static analysis", stiffness). The inverse kinematics are the closed form
ρ_i = |p + R b_i − a_i| (Merlet 2006, ch. 3, Gough platform). Everything
below is computed in this file from the design dimensions, independently of
pkmcli.
"""

from __future__ import annotations

import numpy as np
import pytest

import pkmcli

from helpers import ROBOTS, run, solve_json

FILE = ROBOTS / "gough-stewart.yaml"

# The design dimensions, restated from the `parameters:` of the robot file
# (inputs of the model, not reference values).
RB, RP = 0.5, 0.3  # base and platform radii (m)
AB, AP = 15.0, 50.0  # half-angles of the base and platform pairs (deg)
H, H_TOOL = 0.8, 0.1  # platform height at home, TCP above the platform centre (m)
K_ACT = 2.0e7  # actuator stiffness (N/m)


def _attachments():
    """Base points a_i and platform points b_i at home, in the order of the
    file's `actuated:` (p1.A, p1.B, p2.A, ...): pair k at 120k degrees,
    leg A at −AB → −AP, leg B at +AB → +AP."""
    a, b = [], []
    for k in range(3):
        for s in (-1.0, 1.0):
            ta, tb = np.radians(120.0 * k + s * AB), np.radians(120.0 * k + s * AP)
            a.append([RB * np.cos(ta), RB * np.sin(ta), 0.0])
            b.append([RP * np.cos(tb), RP * np.sin(tb), H])
    return np.array(a), np.array(b)


A_PTS, B_PTS = _attachments()
TCP_HOME = np.array([0.0, 0.0, H + H_TOOL])


def rodrigues(rv) -> np.ndarray:
    """Rotation matrix of rotation vector ``rv`` (Rodrigues' formula,
    R = I + sin θ [k]× + (1 − cos θ) [k]×²)."""
    rv = np.asarray(rv, dtype=float)
    theta = np.linalg.norm(rv)
    if theta == 0.0:
        return np.eye(3)
    k = rv / theta
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(theta) * kx + (1.0 - np.cos(theta)) * kx @ kx


def inverse_kinematics(tcp):
    """Leg lengths ρ_i = |p + R(b_i − t0) − a_i| (Merlet 2006, ch. 3),
    the unit leg vectors e_i and the arms r_i = R(b_i − t0) about the TCP."""
    tcp = np.asarray(tcp, dtype=float)
    r = (rodrigues(tcp[3:]) @ (B_PTS - TCP_HOME).T).T
    legs = tcp[:3] + r - A_PTS
    rho = np.linalg.norm(legs, axis=1)
    return rho, legs / rho[:, None], r


def stiffness_mapping(tcp) -> np.ndarray:
    """K = Jᵀ diag(k) J with rows J_i = [e_iᵀ, (r_i × e_i)ᵀ] (Gosselin 1990)."""
    _, e, r = inverse_kinematics(tcp)
    J = np.hstack([e, np.cross(r, e)])
    return J.T @ (K_ACT * J)


def assert_stiffness_close(K, K_ref, rtol=1e-9):
    """Entry-wise relative agreement; an entry that is zero up to rounding
    (below 1e-12 of sqrt(K_ii K_jj)) is compared on that scale instead."""
    d = np.sqrt(np.outer(np.diag(K_ref), np.diag(K_ref)))
    scale = np.where(np.abs(K_ref) > 1e-12 * d, np.abs(K_ref), d)
    err = np.abs(np.asarray(K) - K_ref) / scale
    assert err.max() <= rtol, f"max relative error {err.max():.3g} at {np.unravel_index(err.argmax(), err.shape)}"


# Three poses (SI: m, rad) with different translations and rotations.
POSES = [
    (0.05, -0.03, 0.85, np.radians(5.0), np.radians(-3.0), np.radians(10.0)),
    (-0.10, 0.08, 0.75, np.radians(-8.0), np.radians(6.0), np.radians(-15.0)),
    (0.02, 0.12, 0.95, np.radians(10.0), np.radians(12.0), np.radians(25.0)),
]


@pytest.fixture(scope="module")
def robot():
    return pkmcli.load(FILE)


def test_file_structure(robot):
    assert robot.actuated == ("p1.A", "p1.B", "p2.A", "p2.B", "p3.A", "p3.B")
    assert robot.task == ("x", "y", "z", "rx", "ry", "rz")
    r = run("info", FILE)
    assert r.exit_code == 0, r.output
    assert "mobility: 6" in r.stdout
    assert "idle mobilities: 0" in r.stdout


@pytest.mark.parametrize("tcp", POSES)
def test_stiffness_is_jacobian_mapping(robot, tcp):
    res = robot.solve(tcp=tcp)
    np.testing.assert_allclose(res.position, tcp[:3], rtol=0, atol=1e-12)
    assert_stiffness_close(res.stiffness, stiffness_mapping(tcp))
    assert len(res.idle) == 0


@pytest.mark.parametrize("tcp", POSES)
def test_inverse_and_forward_kinematics(robot, tcp):
    rho, _, _ = inverse_kinematics(tcp)
    res = robot.solve(tcp=tcp)
    np.testing.assert_allclose(res.pose.q, rho, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.pose.task, tcp, rtol=0, atol=1e-9)
    for name, value in zip(robot.actuated, rho):
        assert res.pose.joints[name] == pytest.approx(value, abs=1e-9)
    fk = robot.pose(q=res.pose.q)
    np.testing.assert_allclose(fk.task, tcp, rtol=0, atol=1e-9)


def test_home_is_the_file_configuration(robot):
    rho, _, _ = inverse_kinematics(np.r_[TCP_HOME, 0.0, 0.0, 0.0])
    pose = robot.pose()
    np.testing.assert_allclose(pose.q, rho, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pose.task, np.r_[TCP_HOME, 0.0, 0.0, 0.0], rtol=0, atol=1e-12)


def test_cli_solve_json():
    tcp_cli = (0.05, -0.03, 0.85, 5.0, -3.0, 10.0)  # rotations in degrees on the CLI
    tcp = np.r_[tcp_cli[:3], np.radians(tcp_cli[3:])]
    out = solve_json(FILE, "--tcp", ",".join(map(str, tcp_cli)))
    rho, _, _ = inverse_kinematics(tcp)
    np.testing.assert_allclose(out["pose"]["q"], rho, rtol=0, atol=1e-9)  # SI: m
    np.testing.assert_allclose(out["pose"]["tcp"], tcp, rtol=0, atol=1e-9)  # SI: m, rad
    np.testing.assert_allclose(out["position"], tcp[:3], rtol=0, atol=1e-12)
    assert_stiffness_close(np.array(out["stiffness"]), stiffness_mapping(tcp))


def test_singular_pose_is_refused():
    """A platform turned by 90° about the vertical axis is singular at any
    height for this symmetric layout (Fichter, "A Stewart platform-based
    manipulator: general theory and practical construction", IJRR 5(2),
    1986; checked here: J above has a zero singular value there)."""
    tcp = np.r_[0.0, 0.0, 0.9, 0.0, 0.0, np.radians(90.0)]
    _, e, r = inverse_kinematics(tcp)
    s = np.linalg.svd(np.hstack([e, np.cross(r, e)]), compute_uv=False)
    assert s[-1] / s[0] < 1e-12
    out = run("solve", FILE, "--tcp", "0,0,0.9,0,0,90")
    assert out.exit_code == 1
    assert "singular" in out.stderr
    assert "Traceback" not in out.output


def test_large_solution_is_not_ill_conditioned(robot):
    """At this pose the Lagrange system's solution (scaled multipliers ~6e6)
    is far larger than its load (~1.5e3): the residual relative to the load
    alone was 1.2e-9 and refused the pose, while the solve is backward
    stable (normwise backward error ~2e-17, Higham, Accuracy and Stability
    of Numerical Algorithms, eq. 7.23). The pose must solve, and its
    stiffness still maps the legs' axial stiffness (K = Jᵀ k J)."""
    solver = robot.batch_pose_solver
    span = np.where(np.arange(6) >= 3, np.radians(3.0), 0.05 * solver.mech.length)
    tcp = robot.task_values(solver.task_ref) + np.random.default_rng(6).uniform(-1, 1, (12, 6))[0] * span
    np.testing.assert_allclose(tcp, [0.00368639, -0.01513887, 0.88735287, -0.01314267, 0.05104512, 0.0139022], atol=1e-8)
    res = robot.solve(tcp=tcp, wrench=[100, 50, 200, 3, 5, 9])
    assert np.all(np.isfinite(res.displacement))
    assert_stiffness_close(res.stiffness, stiffness_mapping(tcp))
