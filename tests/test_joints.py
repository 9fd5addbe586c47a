"""Joint relations and joint springs.

Two cantilevers meet at P and are joined there. For a unit load on the
first one along each joint-frame direction in turn: a free direction
transmits nothing (its reaction component is zero), a held direction
transmits everything needed (the relative motion along it is zero), and an
elastic direction transmits k times the relative motion (the paper's
eq. 42). Closed forms for springs in series with a beam at the end.
"""

import numpy as np
import pytest

from helpers import robot_from_dict

E, G, A, Iy, Iz, J = 210e9, 80e9, 3e-4, 4e-8, 9e-8, 5e-8
P = [0.3, 0.2, 0.1]
AXIS = [0.2, 0.5, 0.8]
AXIS2 = [0.5, -0.2, 0.0]  # orthogonal to AXIS

FREE = {
    "fixed": (), "revolute": (3,), "prismatic": (0,), "cylindrical": (0, 3),
    "universal": (3, 4), "spherical": (3, 4, 5),
}


def two_cantilevers(joint):
    beam = {"section": "s", "material": "m", "z_axis": [0.0, 0.0, 1.0]}
    return {
        "materials": {"m": {"E": E, "G": G}},
        "sections": {"s": {"A": A, "Iy": Iy, "Iz": Iz, "J": J}},
        "bodies": {
            "ground": {"type": "ground", "points": {"g1": [-0.7, 0.2, 0.1], "g2": [0.3, -0.6, 0.5]}},
            "one": {"type": "flexible", "points": {"g": [-0.7, 0.2, 0.1], "p": P},
                    "beams": [{"between": ["g", "p"], **beam}]},
            "two": {"type": "flexible", "points": {"g": [0.3, -0.6, 0.5], "p": P},
                    "beams": [{"between": ["g", "p"], **beam, "z_axis": [1.0, 0.0, 0.0]}]},
        },
        "joints": {
            "c1": {"type": "fixed", "between": ["ground.g1", "one.g"]},
            "c2": {"type": "fixed", "between": ["ground.g2", "two.g"]},
            "j": joint,
        },
        "tcp": "one.p",
        "outputs": {"other": "two.p"},
    }


def joint_response(joint, direction):
    robot = robot_from_dict(two_cantilevers(joint))
    frame = robot.structure.joints["j"].frame
    load = np.zeros(6)
    load[(0 if direction < 3 else 3) + np.arange(3)] = frame[direction % 3]
    res = robot.solve(wrench=load)
    names = list(res.node_names)
    d1 = res.node_displacements[names.index("one.p")]
    d2 = res.node_displacements[names.index("two.p")]
    rel = np.concatenate([frame @ (d2 - d1)[:3], frame @ (d2 - d1)[3:]])
    r = next(x for x in res.reactions if x.joint == "j")
    reaction = np.concatenate([frame @ r.force, frame @ r.moment])
    return rel, reaction, np.abs(np.concatenate([d1, d2])).max()


def joint_doc(kind, **extra):
    doc = {"type": kind, "between": ["one.p", "two.p"], **extra}
    if kind == "universal":
        doc.update(axis=AXIS, axis2=AXIS2)
    elif "axis" in extra:
        pass
    elif kind != "fixed":
        doc["axis"] = AXIS
    return doc


@pytest.mark.parametrize("kind", list(FREE))
@pytest.mark.parametrize("direction", range(6))
def test_free_directions_transmit_nothing_held_ones_everything(kind, direction):
    rel, reaction, scale = joint_response(joint_doc(kind), direction)
    for d in range(6):
        if d in FREE[kind]:
            assert abs(reaction[d]) <= 1e-10, (d, reaction)
        else:
            assert abs(rel[d]) <= 1e-10 * scale, (d, rel)
    # a held direction loaded directly carries load (not all of it: the
    # second cantilever shares it), a free one carries nothing
    if direction not in FREE[kind]:
        assert abs(reaction[direction]) > 1e-3


def test_revolute_joint_between_cantilevers_carries_no_moment_about_its_axis():
    rel, reaction, _ = joint_response(joint_doc("revolute"), 3)
    assert abs(reaction[3]) <= 1e-12
    assert abs(rel[3]) > 0.0  # the two bodies turn relative to each other


def test_elastic_direction_transmits_k_times_relative_motion():
    k = {"tx": 3e6, "ry": 2e3, "rx": 0}  # rx 0: exactly free
    rel, reaction, _ = joint_response(joint_doc("fixed", stiffness=k, axis=AXIS, y_axis=AXIS2), 1)
    for d, name in ((0, "tx"), (4, "ry")):
        # reaction on body 2 opposes its relative motion: −k·(Δ2 − Δ1)
        assert reaction[d] == pytest.approx(-k[name] * rel[d], rel=1e-9)
    assert abs(reaction[3]) <= 1e-12


def test_joint_springs_in_series_with_a_cantilever():
    """Beam along x on an elastic root joint: compliances add,
    u = F(L/EA + 1/k_tx), w = F(L³/3EIy + 1/k_tz + L²/k_ry),
    θx = M(L/GJ + 1/k_rx) (springs in series, statics of a rigid lever)."""
    L = 0.8
    k = {"tx": 2e7, "ty": 5e7, "tz": 4e7, "rx": 3e3, "ry": 2e4, "rz": 1e4}
    beam = {"section": "s", "material": "m", "z_axis": [0.0, 0.0, 1.0]}
    doc = {
        "materials": {"m": {"E": E, "G": G}},
        "sections": {"s": {"A": A, "Iy": Iy, "Iz": Iz, "J": J}},
        "bodies": {
            "ground": {"type": "ground", "points": {"o": [0.0, 0.0, 0.0]}},
            "beam": {"type": "flexible", "points": {"r": [0.0, 0.0, 0.0], "t": [L, 0.0, 0.0]},
                     "beams": [{"between": ["r", "t"], **beam}]},
        },
        "joints": {"root": {"type": "fixed", "between": ["ground.o", "beam.r"],
                            "axis": [1.0, 0.0, 0.0], "y_axis": [0.0, 1.0, 0.0], "stiffness": k}},
        "tcp": "beam.t",
    }
    C = robot_from_dict(doc).solve().compliance
    assert C[0, 0] == pytest.approx(L / (E * A) + 1 / k["tx"], rel=1e-10)
    assert C[2, 2] == pytest.approx(L**3 / (3 * E * Iy) + 1 / k["tz"] + L**2 / k["ry"], rel=1e-10)
    assert C[1, 1] == pytest.approx(L**3 / (3 * E * Iz) + 1 / k["ty"] + L**2 / k["rz"], rel=1e-10)
    assert C[3, 3] == pytest.approx(L / (G * J) + 1 / k["rx"], rel=1e-10)
    assert C[4, 4] == pytest.approx(L / (E * Iy) + 1 / k["ry"], rel=1e-10)


def test_rigid_keyword_holds_a_direction_a_joint_type_leaves_free():
    rel, reaction, scale = joint_response(joint_doc("revolute", stiffness={"rx": "rigid"}), 3)
    assert abs(rel[3]) <= 1e-10 * scale
    assert abs(reaction[3]) > 1e-3


def test_ball_jointed_truss_node_reports_its_free_spin():
    """Three rods on ball joints meeting at an apex (no task coordinates):
    the point on rod 1 cannot resist a spin about rod 1's own axis, which is
    reported as a free direction (compliance null), not refused; the spins
    of rods 2 and 3 move nothing at the point and are listed as idle."""
    apex = [0.3, 0.3, 1.0]
    feet = {"r1": [0, 0, 0], "r2": [1, 0, 0], "r3": [0, 1, 0]}
    bodies = {"ground": {"type": "ground", "points": {k: v for k, v in feet.items()}}}
    joints = {}
    for k, foot in feet.items():
        bodies[k] = {"type": "flexible", "points": {"s": foot, "e": apex},
                     "beams": [{"between": ["s", "e"], "section": "rod", "material": "m"}]}
        joints[f"g_{k}"] = {"type": "spherical", "between": [f"ground.{k}", f"{k}.s"]}
    joints["a12"] = {"type": "spherical", "between": ["r1.e", "r2.e"]}
    joints["a13"] = {"type": "spherical", "between": ["r1.e", "r3.e"]}
    doc = {"materials": {"m": {"E": 200e9, "nu": 0.3}}, "sections": {"rod": {"shape": "circle", "diameter": 0.01}},
           "bodies": bodies, "joints": joints, "tcp": "r1.e"}
    res = robot_from_dict(doc).solve(wrench=[0, 0, -1000, 0, 0, 0])
    assert res.compliance is None
    assert res.free_directions.shape == (1, 6)
    axis = np.array(apex) / np.linalg.norm(apex)
    v = res.free_directions[0]
    assert np.abs(v[:3]).max() < 1e-12
    assert abs(abs(v[3:] @ axis) - 1.0) < 1e-9
    assert len(res.idle) == 2 and "'r2'" in res.idle[0] + res.idle[1] and "'r3'" in res.idle[0] + res.idle[1]
    # statics: the three rods carry the load, reactions balance it
    total = sum(r.force for r in res.reactions if r.joint.startswith("g_"))
    np.testing.assert_allclose(total, [0, 0, 1000], atol=1e-6)


def test_a_yaml_mimic_must_hold_in_the_files_configuration(tmp_path):
    # the planar 3R arm in YAML (exported from robots/serial-arm.urdf), its
    # wrist made to mimic the elbow: the file's configuration has elbow = 0
    # and wrist = 0, so value = −1 · 0 + 0.2 does not hold there
    import yaml as _yaml

    from helpers import ROBOTS, run

    out = tmp_path / "arm.yaml"
    assert run("export", ROBOTS / "serial-arm.urdf", "--to", "yaml", "-o", out).exit_code == 0
    doc = _yaml.safe_load(out.read_text())
    doc["actuated"] = ["shoulder", "elbow"]
    doc["task"] = ["x", "y"]
    doc["joints"]["wrist"]["mimic"] = {"joint": "elbow", "multiplier": -1, "offset": 0.2}
    out.write_text(_yaml.safe_dump(doc))
    r = run("validate", out)
    assert r.exit_code == 2 and "does not satisfy it" in r.stderr and f"{out}:" in r.stderr
    doc["joints"]["wrist"]["mimic"]["offset"] = 0
    out.write_text(_yaml.safe_dump(doc))
    assert run("validate", out).exit_code == 0
    doc["joints"]["wrist"]["mimic"]["joint"] = "nowhere"
    out.write_text(_yaml.safe_dump(doc))
    r = run("validate", out)
    assert r.exit_code == 2 and "unknown joint 'nowhere'" in r.stderr
