"""Idle motions (ball-jointed rods that spin without moving the TCP) are
reported and removed, not refused; a real mechanism is still an error; and
the planar 3-RRR robot's kinematics agree with a closed form.

Sources:
- Pin-jointed truss: the direct stiffness method for space trusses. A bar
  of axial stiffness EA/L and unit vector e between a supported joint and a
  free joint contributes (EA/L)·e·eᵀ to the free joint's 3×3 stiffness, so
  a joint held by bars only has K = Σ (EA/L)·e·eᵀ. A. Kassimali, *Matrix
  Analysis of Structures*, 2nd ed., Cengage, 2012: ch. 3 (member stiffness
  of plane trusses in global coordinates, assembly) and ch. 8 (its 3D form
  for space trusses, with direction cosines).
- Clavel's Delta: R. Clavel, "DELTA, a fast robot with parallel geometry",
  Proc. 18th Int. Symp. on Industrial Robots, 1988 (ball-jointed
  parallelograms); the reference Delta's dimensions and its TCP position at
  q = (15°, 45°, 75°): /work/shared/delta-spec.md.
- Planar 3-RRR inverse kinematics: per chain, the elbow is an intersection
  of two circles (e.g. J.-P. Merlet, *Parallel Robots*, 2nd ed., Springer,
  2006, ch. 4, inverse kinematics of planar robots; C. Gosselin & J. Angeles,
  "The optimum kinematic design of a planar three-degree-of-freedom
  parallel manipulator", ASME J. Mech. Trans. Autom. Des. 110, 1988).
- Releasing joint constraints cannot stiffen a structure (minimum total
  potential energy over a larger admissible set), so the ball-jointed Delta's
  compliance dominates the revolute one's in the Loewner order.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import pkmcli

from helpers import ROBOTS, robot_from_dict, run, write_yaml

# --------------------------------------------------------------------------
# A pin-jointed tripod (space truss with a single free joint)
# --------------------------------------------------------------------------

E_AL = 70e9
FEET = np.array([[0.41, -0.07, 0.0], [-0.23, 0.37, 0.02], [-0.12, -0.33, -0.05]])
APEX = np.array([0.031, 0.047, 0.62])
DIAMETERS = [0.012, 0.008, 0.015]
ELEMENTS = [1, 3, 2]  # interior nodes of a pinned bar change nothing axially


def truss_doc() -> dict:
    """Three straight bars, ball-jointed to the ground and to a small rigid
    apex body, all three balls at the same apex point; TCP on the apex."""
    bodies = {
        "ground": {"type": "ground", "points": {}},
        "apex": {"type": "rigid", "points": {"P": APEX.tolist()}},
    }
    joints, sections = {}, {}
    for i, (foot, dia, n) in enumerate(zip(FEET, DIAMETERS, ELEMENTS), start=1):
        sections[f"s{i}"] = {"shape": "circle", "diameter": dia}
        bodies[f"bar{i}"] = {
            "type": "flexible",
            "points": {"foot": foot.tolist(), "top": APEX.tolist()},
            "beams": [{"between": ["foot", "top"], "section": f"s{i}", "material": "al", "elements": n}],
        }
        joints[f"foot{i}"] = {"type": "spherical", "between": [{"body": "ground", "at": foot.tolist()}, f"bar{i}.foot"]}
        joints[f"top{i}"] = {"type": "spherical", "between": [f"bar{i}.top", "apex.P"]}
    return {
        "name": "pin-jointed tripod",
        "materials": {"al": {"E": E_AL, "nu": 0.33}},
        "sections": sections, "bodies": bodies, "joints": joints,
        "tcp": "apex.P", "task": ["x", "y", "z"],
    }


def truss_stiffness() -> np.ndarray:
    """Σ (EA/L)·e·eᵀ over the bars (Kassimali, ch. 3 and 8)."""
    K = np.zeros((3, 3))
    for foot, dia in zip(FEET, DIAMETERS):
        d = APEX - foot
        L = np.linalg.norm(d)
        e = d / L
        K += E_AL * (np.pi * dia**2 / 4) / L * np.outer(e, e)
    return K


def test_pin_jointed_tripod_is_the_direct_stiffness_truss():
    force = np.array([40.0, -25.0, 310.0])
    res = robot_from_dict(truss_doc()).solve(wrench=[*force, 0, 0, 0])
    Kt = truss_stiffness()
    np.testing.assert_allclose(res.stiffness[:3, :3], Kt, rtol=0, atol=1e-9 * np.abs(Kt).max())
    np.testing.assert_allclose(res.displacement[:3], np.linalg.solve(Kt, force), rtol=1e-9)
    # three balls at one point: the apex turns freely; rotations are not
    # task coordinates, so they are free directions, not an error
    assert res.compliance is None
    free = np.asarray(res.free_directions)
    assert free.shape == (3, 6)
    np.testing.assert_allclose(free[:, :3], 0, atol=1e-12)
    np.testing.assert_allclose(free[:, 3:] @ free[:, 3:].T, np.eye(3), atol=1e-12)


def test_pin_jointed_tripod_bar_spins_are_idle_not_refused():
    res = robot_from_dict(truss_doc()).solve()
    # one idle spin per bar (each bar turns about its own axis between its balls)
    assert len(res.idle) == 3
    text = " ".join(res.idle)
    assert all(f"bar{i}" in text for i in (1, 2, 3))


# --------------------------------------------------------------------------
# Clavel's Delta (ball-jointed parallelograms)
# --------------------------------------------------------------------------

Q_SPEC = np.radians([15.0, 45.0, 75.0])
WRENCH_SPEC = [100.0, 50.0, 200.0, 3.0, 5.0, 9.0]
P_SPEC = np.array([0.407319456, 0.307066094, -0.891666968])  # delta-spec.md

# Idle mobilities of Clavel's Delta, derived: per chain, each of the two long
# sides spins about its own axis between its two balls (2), the upper small
# side spins about v_k (its two balls and the elbow axis lie on that line),
# and so does the lower small side (balls and wrist axis on v_k) (2):
# 4 per chain, 3 chains -> 12. Check: 16 moving bodies (96 DOF), closure
# rank 81 (9 revolute × 5 + 12 spherical × 3, no redundancy) -> mobility 15
# = 12 idle + 3 translations of the platform.
CLAVEL_IDLE = 12


def test_clavel_delta_info_lists_its_idle_mobilities():
    r = run("info", ROBOTS / "delta-clavel.yaml")
    assert r.exit_code == 0, r.output + r.stderr
    out = r.stdout
    assert re.search(r"^joints: 21 \(9 revolute, 12 spherical\)$", out, re.M)
    assert re.search(r"^mobility: 15$", out, re.M)
    assert re.search(r"^hyper-staticity \(redundant equations\): 0$", out, re.M)
    assert re.search(rf"^idle mobilities: {CLAVEL_IDLE}$", out, re.M)
    items = [line for line in out.splitlines() if line.startswith("  - ")]
    assert len(items) == CLAVEL_IDLE
    # each idle mobility is one body spinning; every long and small side once
    spinning = sorted(line.split()[1].rstrip(":") for line in items)
    expected = sorted(f"c{k}.{b}" for k in (1, 2, 3) for b in ("upper", "lower", "long1", "long2"))
    assert spinning == expected


def test_clavel_delta_solves_with_idle_motions():
    res = pkmcli.load(ROBOTS / "delta-clavel.yaml").solve(q=Q_SPEC, wrench=WRENCH_SPEC)
    np.testing.assert_allclose(res.position, P_SPEC, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.pose.task_values, P_SPEC, rtol=0, atol=1e-9)
    assert len(res.idle) == CLAVEL_IDLE
    assert len(res.free_directions) == 0
    K = res.stiffness
    assert np.abs(K - K.T).max() <= 1e-9 * np.abs(K).max()
    assert np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0
    np.testing.assert_allclose(res.compliance @ K, np.eye(6), atol=1e-8)
    np.testing.assert_allclose(res.displacement, res.compliance @ WRENCH_SPEC, rtol=1e-9)
    # balls release two rotations at each corner: never stiffer than the
    # revolute-jointed reference Delta (C_clavel − C_delta ⪰ 0)
    ref = pkmcli.load(ROBOTS / "delta.yaml").solve(q=Q_SPEC)
    np.testing.assert_allclose(ref.position, res.position, rtol=0, atol=1e-12)
    D = res.compliance - ref.compliance
    D = 0.5 * (D + D.T)
    assert np.linalg.eigvalsh(D).min() >= -1e-9 * np.abs(res.compliance).max()


# --------------------------------------------------------------------------
# The planar 3-RRR
# --------------------------------------------------------------------------

# dimensions of robots/planar-3rrr.yaml
RB, RP, L1, L2 = 0.500, 0.120, 0.300, 0.280
PHI = np.radians([0.0, 120.0, 240.0])


def rot(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s], [s, c]])


def ik_3rrr(x: float, y: float, theta: float) -> np.ndarray:
    """Closed-form inverse kinematics: per chain, in its own frame (base
    point A = (Rb, 0)), the platform vertex C = R(−φ)(p + R(θ)R(φ)(rp, 0));
    the elbow B is on both circles |B − A| = l1 and |B − C| = l2, on the
    branch of the file's configuration: there B = (Rb − a, h) and
    C − A = (−d, 0), so (C − A) × (B − A) = −d·h < 0. q = angle of B − A
    from the chain's radial axis."""
    q = []
    A = np.array([RB, 0.0])
    for phi in PHI:
        C = rot(-phi) @ (np.array([x, y]) + rot(theta + phi) @ np.array([RP, 0.0]))
        AC = C - A
        d = np.linalg.norm(AC)
        e = AC / d
        n = np.array([-e[1], e[0]])  # e rotated by +90°: (C − A) × n > 0
        a = (L1**2 - L2**2 + d**2) / (2 * d)
        h = np.sqrt(L1**2 - a**2)
        B = A + a * e - h * n  # the branch with (C − A) × (B − A) < 0
        q.append(np.arctan2(B[1] - A[1], B[0] - A[0]))
    return np.array(q)


POSES = [(0.02, -0.03, np.radians(10.0)), (-0.05, 0.01, np.radians(-15.0)), (0.03, 0.04, np.radians(25.0))]


def test_planar_3rrr_info():
    r = run("info", ROBOTS / "planar-3rrr.yaml")
    assert r.exit_code == 0, r.output + r.stderr
    assert re.search(r"^mobility: 3$", r.stdout, re.M)
    assert re.search(r"^hyper-staticity \(redundant equations\): 6$", r.stdout, re.M)  # 2 planar loops × 3
    assert re.search(r"^idle mobilities: 0$", r.stdout, re.M)


def test_planar_3rrr_file_configuration_is_the_closed_form_branch():
    robot = pkmcli.load(ROBOTS / "planar-3rrr.yaml")
    pose = robot.pose()
    np.testing.assert_allclose(pose.task_values, [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(pose.q, ik_3rrr(0, 0, 0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("target", POSES)
def test_planar_3rrr_inverse_then_forward_and_closed_form(target):
    robot = pkmcli.load(ROBOTS / "planar-3rrr.yaml")
    res = robot.solve(tcp=target, wrench=[10, -20, 0, 0, 0, 1])
    np.testing.assert_allclose(res.pose.task_values, target, rtol=0, atol=1e-9)
    # forward kinematics from the returned q gives the same task coordinates
    fk = robot.solve(q=res.pose.q)
    np.testing.assert_allclose(fk.pose.task_values, target, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fk.position, [target[0], target[1], 0.0], rtol=0, atol=1e-9)
    # the actuated values are the closed-form inverse kinematics
    np.testing.assert_allclose(res.pose.q, ik_3rrr(*target), rtol=0, atol=1e-9)
    K = res.stiffness
    assert np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0


def test_planar_3rrr_missing_actuator_is_a_mechanism(tmp_path):
    variant = write_yaml(tmp_path, {
        "extends": str(ROBOTS / "planar-3rrr.yaml"),
        "name": "planar 3-RRR, c3.motor not actuated",
        "actuated": ["c1.motor", "c2.motor"],
    }, "planar-3rrr-2-actuators.yaml")
    r = run("solve", variant, "--wrench", "10,20,0,0,0,1")
    assert r.exit_code == 1, r.output
    assert "not fully constrained" in r.stderr
    assert "platform" in r.stderr  # the message names the moving bodies
    assert "Traceback" not in r.output + r.stderr
