"""The reference Delta (robots/delta.yaml, robots/delta-joint-stiffness.yaml)
against ../shared/delta-spec.md and the Delta's closed-form kinematics."""


import numpy as np
import pytest

import pkmcli

from helpers import ROBOTS, run, solve_json

# delta-spec.md: dimensions
R, L_ARM, W, r, L_FORE = 0.350, 0.750, 0.150, 0.100, 0.950
PHI = np.radians([0.0, 120.0, 240.0])
U = np.stack([np.cos(PHI), np.sin(PHI), np.zeros(3)], axis=1)
EZ = np.array([0.0, 0.0, 1.0])

# delta-spec.md: "Reference values (the project's Table II)"
Q_SPEC = np.radians([15.0, 45.0, 75.0])
WRENCH = [100.0, 50.0, 200.0, 3.0, 5.0, 9.0]
P_SPEC = np.array([0.407319456, 0.307066094, -0.891666968])
SPEC = {
    "delta.yaml": {
        "displacement": [242.021, 319.979, 788.550, 303.194, 1844.145, 241.395],  # µm, µrad
        "diagonal": [6.7110e5, 3.3701e5, 3.3979e5, 3.3285e4, 1.4898e4, 9.9841e4],
    },
    "delta-joint-stiffness.yaml": {
        "displacement": [378.416, 283.769, 1014.316, 58.877, 4975.461, 668.099],
        "diagonal": [6.4498e5, 3.2626e5, 3.2616e5, 7.6532e3, 6.9349e3, 2.0322e4],
    },
}


def closed_form_fk(q):
    """TCP P from arm angles q: the three spheres |P + r·u_k − B_k| = L_fore,
    platform below the elbows (delta-spec.md geometry, trilateration)."""
    B = R * U + L_ARM * (np.cos(q)[:, None] * U - np.sin(q)[:, None] * EZ)
    c = B - r * U  # sphere centres
    ex = (c[1] - c[0]) / np.linalg.norm(c[1] - c[0])
    i = ex @ (c[2] - c[0])
    ey = c[2] - c[0] - i * ex
    ey /= np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    d = np.linalg.norm(c[1] - c[0])
    j = ey @ (c[2] - c[0])
    x = d / 2
    y = (i * i + j * j) / (2 * j) - i * x / j
    z2 = L_FORE**2 - x * x - y * y
    if z2 < 0:
        return None
    sols = [c[0] + x * ex + y * ey + s * np.sqrt(z2) * ez for s in (1, -1)]
    return min(sols, key=lambda p: p[2])


def closed_form_ik(P):
    """Arm angles for TCP P, elbows out: per chain, with d = C_k − A_k,
    d_u cos q − d_z sin q = (|d|² + L_arm² − L_fore²)/(2 L_arm); of the two
    roots, the one with the larger cos q puts the elbow farther out."""
    q = []
    for k in range(3):
        d = P + r * U[k] - R * U[k]
        du, dz = d @ U[k], d[2]
        K = (d @ d + L_ARM**2 - L_FORE**2) / (2 * L_ARM)
        rho, beta = np.hypot(du, dz), np.arctan2(dz, du)
        a = np.arccos(K / rho)
        roots = [a - beta, -a - beta]
        q.append(max(roots, key=np.cos))
    return np.array(q)


@pytest.mark.parametrize("name", list(SPEC))
def test_spec_table_ii(name):
    res = pkmcli.load(ROBOTS / name).solve(q=Q_SPEC, wrench=WRENCH)
    np.testing.assert_allclose(res.position, P_SPEC, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.displacement * 1e6, SPEC[name]["displacement"], rtol=1e-4)
    np.testing.assert_allclose(np.diag(res.stiffness), SPEC[name]["diagonal"], rtol=1e-4)


@pytest.mark.parametrize("name", list(SPEC))
def test_spec_table_ii_through_the_cli(name):
    out = solve_json(ROBOTS / name, "--q", "15,45,75", "--wrench", ",".join(map(str, WRENCH)))
    assert out["position"] == pytest.approx(P_SPEC.tolist(), abs=1e-9)
    assert np.array(out["displacement"]) * 1e6 == pytest.approx(SPEC[name]["displacement"], rel=1e-4)
    assert out["pose"]["q"] == pytest.approx(Q_SPEC.tolist(), abs=1e-12)
    assert out["pose"]["tcp"] == pytest.approx(P_SPEC.tolist(), abs=1e-9)


def test_closed_forms_agree_with_the_spec_pose():
    np.testing.assert_allclose(closed_form_fk(Q_SPEC), P_SPEC, atol=1e-9)
    np.testing.assert_allclose(closed_form_ik(P_SPEC), Q_SPEC, atol=1e-8)


def random_reachable_poses(n, seed=20061):
    rng = np.random.default_rng(seed)
    poses = []
    while len(poses) < n:
        q = np.radians(rng.uniform(0.0, 80.0, 3))
        P = closed_form_fk(q)
        if P is None:
            continue
        # stay clear of the workspace boundary and of the elbow plane
        if np.abs(closed_form_ik(P) - q).max() > 1e-9:
            continue
        poses.append((q, P))
    return poses


def test_pose_solver_against_closed_form_kinematics():
    """≥ 50 random reachable poses: forward kinematics gives the closed-form
    TCP, inverse kinematics the closed-form arm angles, both to 1e-9."""
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    for q, P in random_reachable_poses(50):
        fk = robot.pose(q=q)
        np.testing.assert_allclose(fk.task[:3], P, rtol=0, atol=1e-9)
        np.testing.assert_allclose(fk.task[3:], 0.0, atol=1e-9)  # orientation held
        ik = robot.pose(tcp=P)
        np.testing.assert_allclose(ik.q, q, rtol=0, atol=1e-9)


def test_tcp_then_q_gives_the_same_pose():
    target = "0.1,-0.2,-1.0"
    a = solve_json(ROBOTS / "delta.yaml", "--tcp", target, "--wrench", "0,0,-200,0,0,0")
    q_deg = ",".join(repr(float(np.degrees(v))) for v in a["pose"]["q"])
    b = solve_json(ROBOTS / "delta.yaml", "--q", q_deg, "--wrench", "0,0,-200,0,0,0")
    assert b["position"] == pytest.approx([0.1, -0.2, -1.0], abs=1e-9)
    assert b["pose"]["tcp"] == pytest.approx(a["pose"]["tcp"], abs=1e-9)
    np.testing.assert_allclose(b["displacement"], a["displacement"], rtol=1e-8, atol=1e-15)
    np.testing.assert_allclose(b["stiffness"], a["stiffness"], rtol=1e-8, atol=1e-6)
    # the arm angles are the closed-form ones
    np.testing.assert_allclose(a["pose"]["q"], closed_form_ik(np.array([0.1, -0.2, -1.0])), atol=1e-9)


def test_offset_measurement_point_moves_with_the_platform(tmp_path):
    """A sphere centre rigidly offset from the TCP (the paper's measured
    point, Section V): its displacement is the TCP's carried by the rigid
    platform, d_s = d_P + θ × (x_s − x_P), θ_s = θ_P."""
    (tmp_path / "delta.yaml").write_text((ROBOTS / "delta.yaml").read_text())
    (tmp_path / "measured.yaml").write_text(
        "extends: delta.yaml\n"
        "bodies:\n  platform:\n    points: {sphere: [0.03, -0.02, zc - 0.08]}\n"
        "outputs: {sphere: platform.sphere}\n"
        "loads:\n  - {at: platform.P, force: [0, 0, -200]}\n"
    )
    robot = pkmcli.load(tmp_path / "measured.yaml")
    tcp = robot.solve(point="tcp", q=Q_SPEC)
    sphere = robot.solve(point="sphere", q=Q_SPEC)
    lever = sphere.position - tcp.position
    expected = np.concatenate([tcp.displacement[:3] + np.cross(tcp.displacement[3:], lever), tcp.displacement[3:]])
    np.testing.assert_allclose(sphere.displacement, expected, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(lever, [0.03, -0.02, -0.08], atol=1e-12)  # orientation held


@pytest.mark.parametrize("args", [["--tcp", "0,0,-3"], ["--tcp", "1.5,0,-0.5"], ["--q", "-80,-80,-80"]])
def test_unreachable_pose_is_exit_1_with_a_reason(args):
    r = run("solve", ROBOTS / "delta.yaml", *args)
    assert r.exit_code == 1, r.output
    assert "unreachable" in r.stderr and "residual" in r.stderr and "Traceback" not in r.output


def test_singular_configuration_is_exit_1():
    """Arms at q* = acos((L_fore − R + r)/L_arm) put all long sides
    horizontal, in the elbows' plane: the platform can move vertically with
    the actuators locked (a parallel singularity)."""
    q = np.degrees(np.arccos((L_FORE - R + r) / L_ARM))
    r_ = run("solve", ROBOTS / "delta.yaml", "--q", f"{float(q)!r},{float(q)!r},{float(q)!r}")
    assert r_.exit_code == 1, r_.output
    assert "singular" in r_.stderr, r_.stderr


def test_wrong_number_of_values_is_a_usage_error():
    assert run("solve", ROBOTS / "delta.yaml", "--q", "15,45").exit_code == 2
    assert run("solve", ROBOTS / "delta.yaml", "--tcp", "0,0").exit_code == 2
    assert run("solve", ROBOTS / "delta.yaml", "--q", "1,2,3", "--tcp", "0,0,-1").exit_code == 2


def test_info_reports_loops_mobility_and_hyperstaticity():
    r = run("info", ROBOTS / "delta.yaml")
    assert r.exit_code == 0, r.output
    out = r.stdout
    # 16 moving bodies, 21 revolute joints: loops = 21 − 16 = 5; mobility 3;
    # each parallelogram has 3 redundant equations and the three chains
    # hold the platform's 3 rotations twice over: 9 + 3 = 12
    assert "loops: 5" in out and "mobility: 3" in out
    assert "hyper-staticity (redundant equations): 12" in out
    assert "idle mobilities: 0" in out
    assert "actuated joints: c1.motor, c2.motor, c3.motor" in out
    assert "task coordinates: x, y, z" in out
