"""A structure written once as a template and instantiated under rigid
motions equals the same structure written out by hand."""

import numpy as np

import pkmcli

from helpers import ROBOTS, robot_from_dict


def tripod_written_out():
    """robots/tripod.yaml without templates: each leg placed by hand."""
    bodies = {
        "ground": {"type": "ground", "points": {"base": [0, 0, 0]}},
        "platform": {"type": "rigid", "points": {"centre": [0, 0, 0.8], "tool": [0, 0, 0.7]}},
    }
    joints = {}
    for k, phi in enumerate(np.radians([0, 120, 240]), start=1):
        c, s = np.cos(phi), np.sin(phi)
        foot, knee = [0.4 * c, 0.4 * s, 0.0], [0.1 * c, 0.1 * s, 0.8]
        bodies["ground"]["points"][f"f{k}"] = foot
        bodies["platform"]["points"][f"k{k}"] = knee
        bodies[f"leg{k}"] = {
            "type": "flexible", "points": {"foot": foot, "knee": knee},
            "beams": [{"between": ["foot", "knee"], "section": "leg", "material": "steel", "elements": 4}],
        }
        joints[f"clamp{k}"] = {"type": "fixed", "between": [f"ground.f{k}", f"leg{k}.foot"]}
        joints[f"ball{k}"] = {"type": "spherical", "between": [f"leg{k}.knee", f"platform.k{k}"]}
    return {
        "materials": {"steel": {"E": 210e9, "nu": 0.3}},
        "sections": {"leg": {"shape": "circular_tube", "outer_diameter": 0.03, "wall": 0.003}},
        "bodies": bodies, "joints": joints, "tcp": "platform.tool",
    }


def test_template_instances_equal_the_structure_written_out():
    w = [30.0, -20.0, -1000.0, 5.0, -3.0, 2.0]
    a = pkmcli.load(ROBOTS / "tripod.yaml").solve(wrench=w)
    b = robot_from_dict(tripod_written_out()).solve(wrench=w)
    np.testing.assert_allclose(a.stiffness, b.stiffness, rtol=1e-10, atol=1e-10 * np.abs(b.stiffness).max())
    np.testing.assert_allclose(a.displacement, b.displacement, rtol=1e-10, atol=1e-16)


def test_instances_are_named_instance_dot_name():
    s = pkmcli.load(ROBOTS / "tripod.yaml").structure
    assert {"leg1.leg", "leg2.leg", "leg3.leg"} <= set(s.bodies)
    assert {"leg1.ball", "leg3.clamp"} <= set(s.joints)
    np.testing.assert_allclose(s.point(("leg2.leg", "knee")), [0.1 * np.cos(2 * np.pi / 3), 0.1 * np.sin(2 * np.pi / 3), 0.8], atol=1e-15)


def test_threefold_symmetry_of_the_tripod():
    """Rotating the load by 120° about z rotates the response (the three
    legs are identical copies)."""
    robot = pkmcli.load(ROBOTS / "tripod.yaml")
    K = robot.solve().stiffness
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    B = np.kron(np.eye(2), R)
    np.testing.assert_allclose(B @ K @ B.T, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
