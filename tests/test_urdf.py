"""URDF robot files (yourdfpy adapter, loop joints, structural data inline
or in a YAML sidecar), their safety, and ``pkm export --to urdf|yaml``.

References: the YAML robot files themselves (the same model through the
other reader must give the same numbers), and for the serial arm the
cantilever closed forms (w = P L³ / 3EI, u = P L / EA; Gere & Timoshenko,
App. G, case 1)."""

import json
import math

import numpy as np
import pytest

from helpers import ROBOTS, run, solve_json

RNG_SEED = 8


def _poses(count=10):
    rng = np.random.default_rng(RNG_SEED)
    return [",".join(f"{v:.6f}" for v in rng.uniform(15, 60, 3)) for _ in range(count)]  # reachable


def _same(a: dict, b: dict, tol: float = 1e-12):
    """Stiffness and compliance entries relative to their row/column scale
    (entries of different units are not compared with the largest),
    displacements relative to the largest of their kind, pose exactly."""
    for key in ("stiffness", "compliance"):
        A, B = np.array(a[key]), np.array(b[key])
        d = np.sqrt(np.abs(np.diag(A)))
        assert np.abs((A - B) / np.outer(d, d)).max() <= tol, key
    ua, ub = np.array(a["displacement"]), np.array(b["displacement"])
    for part in (slice(0, 3), slice(3, 6)):
        assert np.abs(ua[part] - ub[part]).max() <= tol * np.abs(ua[part]).max()
    np.testing.assert_allclose(a["pose"]["q"], b["pose"]["q"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(a["pose"]["tcp"], b["pose"]["tcp"], rtol=0, atol=1e-14)


@pytest.mark.parametrize("yaml_file, urdf_file", [
    ("delta.yaml", "delta.urdf"),                                           # structural data inline
    ("delta-joint-stiffness.yaml", "delta-joint-stiffness-urdf.yaml"),     # a sidecar over the URDF
])
def test_the_urdf_delta_equals_the_yaml_delta(yaml_file, urdf_file):
    for q in _poses():
        args = ("--q", q, "--wrench", "100,50,200,3,5,9")
        _same(solve_json(ROBOTS / yaml_file, *args), solve_json(ROBOTS / urdf_file, *args))


def test_the_serial_arm_is_an_l_shaped_cantilever_when_locked():
    # elbow at 90° (its frame is turned by 0.5 rad): upper arm L1 along x,
    # forearm L2 along y, joints locked. A load along z at the tip bends both
    # members and twists the upper arm by P·L2 (Roark, Formulas for Stress
    # and Strain, 7th ed., Table 10.1 / right-angle frame; St-Venant
    # torsion of the tube, J = 2I):
    # w = P (L1³ + L2³) / (3EI) + P L2² L1 / (GJ)
    square = f"0,{float(90 - np.degrees(0.5))!r},0"
    out = solve_json(ROBOTS / "serial-arm.urdf", "--q", square)
    E, G, Do = 70e9, 26e9, 0.05
    Di = Do - 2 * 0.003
    I = math.pi * (Do**4 - Di**4) / 64
    L1, L2 = 0.5, 0.4
    assert out["position"] == pytest.approx([L1, L2, 0.3], abs=1e-14)
    C = np.array(out["compliance"])
    assert C[2, 2] == pytest.approx((L1**3 + L2**3) / (3 * E * I) + L2**2 * L1 / (G * 2 * I), rel=1e-10)
    assert out["kinematic_condition"] < 100 and out["warnings"] == []
    # straight, the arm is at its workspace boundary: a singular pose (exit 1)
    r = run("solve", ROBOTS / "serial-arm.urdf", "--q", f"0,{float(-np.degrees(0.5))!r},0")
    assert r.exit_code == 1 and "singular" in r.stderr
    # nearly straight: near-singular, with a warning
    near = solve_json(ROBOTS / "serial-arm.urdf", "--q", f"0,{float(-np.degrees(0.5) + 0.05)!r},0")
    assert near["kinematic_condition"] > 1e3 and near["warnings"]


def _round_trip(tmp_path, name):
    src = ROBOTS / name
    urdf, back = tmp_path / "robot.urdf", tmp_path / "back.yaml"
    for args in (("export", src, "--to", "urdf", "-o", urdf), ("export", urdf, "--to", "yaml", "-o", back)):
        r = run(*args)
        assert r.exit_code == 0, r.stderr
    return src, urdf, back


@pytest.mark.parametrize("name, pose", [
    ("delta.yaml", ("--q", "20,35,50")),
    ("delta-joint-stiffness.yaml", ("--q", "20,35,50")),
    ("gough-stewart.yaml", ("--tcp", "0.02,-0.03,0.82,2,-1,3")),  # universal and spherical: loop joints
    ("planar-3rrr.yaml", ()),
    ("four-bar.yaml", ()),
    ("logan-5-8.yaml", ()),
    ("tripod.yaml", ()),
    ("delta-clavel.yaml", ("--q", "35.14114396036835,27.843747272619183,29.12138582516953")),
])
def test_yaml_urdf_yaml_round_trip_preserves_every_result(tmp_path, name, pose):
    src, urdf, back = _round_trip(tmp_path, name)
    base = solve_json(src, *pose, "--wrench", "10,-20,30,1,-2,3")
    for f in (urdf, back):
        other = solve_json(f, *pose, "--wrench", "10,-20,30,1,-2,3")
        if base["pose"] is None:
            base_ = dict(base, pose={"q": [], "tcp": []})
            other = dict(other, pose={"q": [], "tcp": []})
            _same(base_, other)
        else:
            _same(base, other)


def test_urdf_to_yaml_is_a_valid_robot_file(tmp_path):
    out = tmp_path / "arm.yaml"
    assert run("export", ROBOTS / "serial-arm.urdf", "--to", "yaml", "-o", out).exit_code == 0
    assert run("validate", out).exit_code == 0
    a = solve_json(ROBOTS / "serial-arm.urdf", "--q", "30,-40,10", "--wrench", "1,2,3,0,0,0")
    b = solve_json(out, "--q", "30,-40,10", "--wrench", "1,2,3,0,0,0")
    _same(a, b)


# -- hostile XML ------------------------------------------------------------------

XXE = """<?xml version="1.0"?>
<!DOCTYPE robot [<!ENTITY secret SYSTEM "file:///etc/passwd">]>
<robot name="r"><link name="a">&secret;</link></robot>
"""
LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<robot name="&lol4;"><link name="a"/></robot>
"""
EXTERNAL_DTD = """<?xml version="1.0"?>
<!DOCTYPE robot SYSTEM "http://example.com/robot.dtd">
<robot name="r"><link name="a"/></robot>
"""
MALFORMED = """<?xml version="1.0"?>
<robot name="r"><link name="a"></robot>
"""


@pytest.mark.parametrize("text, message", [
    (XXE, "DOCTYPE"), (LAUGHS, "DOCTYPE"), (EXTERNAL_DTD, "DOCTYPE"), (MALFORMED, "malformed XML"),
], ids=["xxe", "billion-laughs", "external-dtd", "malformed"])
def test_hostile_xml_is_refused(tmp_path, text, message):
    p = tmp_path / "bad.urdf"
    p.write_text(text)
    for cmd in ("validate", "solve"):
        r = run(cmd, p)
        assert r.exit_code == 2, r.output
        assert message in r.stderr and "Traceback" not in r.output
        assert "root:" not in r.output  # nothing of /etc/passwd
    assert f"{p}:" in run("validate", p).stderr  # located


TREE = """<?xml version="1.0"?>
<robot name="r" xmlns:pkm="urn:pkmcli:structure:1">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="fixed"><parent link="base"/><child link="a"/></joint>
  <joint name="j2" type="fixed"><parent link="a"/><child link="b"/></joint>
{extra}
</robot>
"""


@pytest.mark.parametrize("extra, line, message", [
    ('  <joint name="j3" type="fixed"><parent link="b"/><child link="a"/></joint>', 6, "two parents"),
    ('  <loop_joint name="l" type="revolute"><link1 link="a" xyz="0 0 0"/><link2 link="bb" xyz="0 0 0"/>'
     '<axis xyz="1 0 0"/></loop_joint>', 6, "unknown link 'bb' (did you mean 'b'?)"),
    ('  <loop_joint name="l" type="hinge"><link1 link="a"/><link2 link="b"/></loop_joint>', 6, "unknown type 'hinge'"),
    ('  <joint name="j3" type="fixed"><parent link="base"/><child link="c"/></joint>', 6, "unknown child link 'c'"),
], ids=["two-parents", "unknown-loop-link", "unknown-loop-type", "unknown-link"])
def test_tree_errors_are_located(tmp_path, extra, line, message):
    p = tmp_path / "tree.urdf"
    p.write_text(TREE.format(extra=extra))
    r = run("validate", p)
    assert r.exit_code == 2 and message in r.stderr, r.stderr
    assert f"{p}:{line}:" in r.stderr


def test_joints_forming_a_loop_are_located(tmp_path):
    p = tmp_path / "cycle.urdf"
    p.write_text("""<?xml version="1.0"?>
<robot name="r">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j0" type="fixed"><parent link="base"/><child link="base"/></joint>
</robot>
""")
    r = run("validate", p)
    assert r.exit_code == 2 and "loop" in r.stderr and f"{p}:4:" in r.stderr, r.stderr
    q = tmp_path / "cycle2.urdf"
    q.write_text("""<?xml version="1.0"?>
<robot name="r">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="fixed"><parent link="b"/><child link="a"/></joint>
  <joint name="j2" type="fixed"><parent link="a"/><child link="b"/></joint>
</robot>
""")
    r = run("validate", q)
    assert r.exit_code == 2 and "form a loop" in r.stderr and "<loop_joint>" in r.stderr, r.stderr


def test_structural_errors_point_into_the_urdf_and_the_sidecar(tmp_path):
    text = (ROBOTS / "serial-arm.urdf").read_text().replace("section: tube, material: aluminium}\n      forearm",
                                                            "section: tub, material: aluminium}\n      forearm")
    p = tmp_path / "arm.urdf"
    p.write_text(text)
    r = run("validate", p)
    line = text.splitlines().index(next(s for s in text.splitlines() if "section: tub," in s)) + 1
    assert r.exit_code == 2 and f"{p}:{line}:" in r.stderr and "'tub'" in r.stderr, r.stderr
    side = tmp_path / "side.yaml"
    side.write_text(f"urdf: {p.name}\nlinks:\n  forarm: {{type: flexible}}\n")
    p.write_text((ROBOTS / "serial-arm.urdf").read_text())
    r = run("validate", side)
    assert r.exit_code == 2 and f"{side}:3:" in r.stderr and "did you mean 'forearm'" in r.stderr, r.stderr
    side.write_text(f"urdf: {p.name}\nbodies: {{}}\n")
    r = run("validate", side)
    assert r.exit_code == 2 and "links:" in r.stderr


def test_an_actuated_joint_cannot_also_mimic(tmp_path):
    text = (ROBOTS / "serial-arm.urdf").read_text().replace(
        '<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic joint="shoulder" multiplier="1"/>', 1)
    p = tmp_path / "mimic.urdf"
    p.write_text(text)
    r = run("validate", p)
    assert r.exit_code == 2 and "cannot also mimic" in r.stderr and "Traceback" not in r.output


def test_export_refuses_pose_options_for_files(tmp_path):
    r = run("export", ROBOTS / "delta.yaml", "--to", "urdf", "--q", "1,2,3", "-o", tmp_path / "x.urdf")
    assert r.exit_code == 2 and "do not apply" in r.stderr


def test_info_and_map_read_urdf(tmp_path):
    r = run("info", ROBOTS / "delta.urdf")
    assert r.exit_code == 0 and "mobility: 3" in r.stdout
    out = tmp_path / "m.csv"
    r = run("map", ROBOTS / "delta.urdf", "--line", "0,0,-1.0", "0.1,0,-1.1", "--count", "3",
            "--wrench", "0,0,-200,0,0,0", "-o", out)
    assert r.exit_code == 0, r.stderr
    j = run("solve", ROBOTS / "delta.urdf", "--tcp", "0.1,0,-1.1", "--wrench", "0,0,-200,0,0,0", "--format", "json")
    last = out.read_text().splitlines()[-1].split(",")
    header = out.read_text().splitlines()[0].split(",")
    disp = float(last[header.index("disp_z")])
    assert disp == pytest.approx(json.loads(j.stdout)["displacement"][2], rel=1e-9)


def _arm_with(tmp_path, old, new, name="arm.urdf"):
    text = (ROBOTS / "serial-arm.urdf").read_text()
    assert old in text
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize("old, new, message", [
    ('<origin xyz="0 0 0.3"', '<origin xyz="1e-99999999 0 0.3"', "ordinary size"),        # no huge Fraction
    ('<origin xyz="0 0 0.3"', '<origin xyz="' + "1" * 5000 + ' 0 0.3"', "ordinary size"),
    ("points: {root: [0, 0, 0], end: [0.5, 0, 0]}", 'points: {root: [0, 0, 0], end: ["1e400", 0, 0]}', "expected three"),
    ("    units: {length: m", "    units: {length: m\n\tbad: tab", "tab character"),           # libyaml's words
    ("    tcp: tool.tip", "    <!-- a comment -->\n    tcp: tool.tip", "no elements or XML comments"),
    ("  <link name=\"tool\"/>", "  <link name=\"tool\"/>\n  <u:link xmlns:u=\"urn:x\" name=\"ghost\"/>", "unknown element"),
    ("  <link name=\"tool\"/>", "  <link name=\"tool\"><loop_joint name=\"x\" type=\"fixed\"/></link>",
     "must be a child of <robot>"),
    ("<link name=\"tool\"/>", "<link name=\"tool.1\"/>", "rename it"),
    ("    links:\n", "    links:\n      base_link: {type: rigid}\n", "root"),
    ("    tcp: tool.tip", "    joints: {elbow: {axis: [0, 0, 1]}}\n    tcp: tool.tip", "URDF's <axis>"),
    ('<limit lower="-2.9" upper="2.9"', '<limit lower="2.9" upper="-2.9"', "lower ≤ upper"),
], ids=["tiny-exponent", "5000-digits", "huge-string", "yaml-error", "xml-comment", "namespaced", "nested",
        "dotted-name", "root-type", "axis", "limits"])
def test_odd_urdf_content_is_a_located_usage_error(tmp_path, old, new, message):
    p = _arm_with(tmp_path, old, new)
    r = run("validate", p)
    assert r.exit_code == 2 and message in r.stderr, r.stderr
    assert f"{p}:" in r.stderr and "Traceback" not in r.output


def test_a_yaml_error_inside_the_urdf_points_at_its_line(tmp_path):
    p = _arm_with(tmp_path, "      aluminium: {E: 70e9, G: 26e9}", "      aluminium: {E: 70e9, G: 26e9\n      oops: [")
    r = run("validate", p)
    bad = p.read_text().splitlines().index("      oops: [") + 1
    assert r.exit_code == 2 and any(f"{p}:{n}:" in r.stderr for n in (bad, bad + 1, bad + 2)), r.stderr


def test_a_loop_joint_from_a_link_to_itself(tmp_path):
    p = _arm_with(tmp_path, "  <pkm:structure>", '  <loop_joint name="l" type="fixed"><link1 link="tool"/>'
                  '<link2 link="tool"/></loop_joint>\n  <pkm:structure>')
    r = run("validate", p)
    assert r.exit_code == 2 and "to itself" in r.stderr


def test_device_files_and_sidecars_of_sidecars(tmp_path):
    r = run("validate", "/dev/zero")
    assert r.exit_code == 2 and "larger than" in r.stderr
    one = tmp_path / "one.yaml"
    one.write_text("urdf: two.yaml\n")
    (tmp_path / "two.yaml").write_text(f"urdf: {ROBOTS / 'serial-arm.urdf'}\n")
    r = run("validate", one)
    assert r.exit_code == 2 and "names a .urdf file" in r.stderr


def test_a_long_chain_is_checked_in_linear_time(tmp_path):
    from pkmcli.limits import MAX_BODIES

    n = MAX_BODIES
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/></joint>'
                     for i in range(n - 1))
    p = tmp_path / "chain.urdf"
    p.write_text(f'<?xml version="1.0"?><robot name="c">{links}{joints}</robot>')
    from pkmcli.io.safe_xml import read_xml
    from pkmcli.io.urdf_tree import check_tree

    base, found, loops = check_tree(str(p), read_xml(p))
    assert base == "l0" and len(found) == n and not loops


def test_export_never_writes_over_its_input(tmp_path):
    import shutil

    f = tmp_path / "four-bar.yaml"
    shutil.copy(ROBOTS / "four-bar.yaml", f)
    before = f.read_text()
    r = run("export", f, "--to", "yaml", "-o", f)
    assert r.exit_code == 2 and "is an input of this run" in r.stderr and f.read_text() == before


def _mimic_arm(tmp_path, extra=""):
    """The serial arm with its wrist mimicking the elbow (multiplier −1):
    the tool keeps the upper arm's heading; two actuators."""
    text = (ROBOTS / "serial-arm.urdf").read_text()
    text = text.replace('    <axis xyz="0 1 0"/>\n  </joint>\n  <pkm:structure>',
                        f'    <axis xyz="0 1 0"/>\n    <mimic joint="elbow" multiplier="-1"{extra}/>\n  </joint>\n  <pkm:structure>')
    text = text.replace("    actuated: [shoulder, elbow, wrist]\n    task: [x, y, rz]", "    actuated: [shoulder, elbow]")
    p = tmp_path / "mimic.urdf"
    p.write_text(text)
    return p


def test_a_mimic_joint_follows_its_actuator_and_is_locked_like_it(tmp_path):
    p = _mimic_arm(tmp_path)
    info = run("info", p)
    assert info.exit_code == 0 and "mobility: 2" in info.stdout
    out = solve_json(p, "--q", "10,40", "--wrench", "1,2,3,0.1,0.2,0.3")
    j = out["pose"]["joints"]
    assert j["wrist"] == pytest.approx(-j["elbow"], abs=1e-12)
    # locked by its coupling: the same structure as the arm with an actuated
    # (locked) wrist at the same joint values
    same = solve_json(ROBOTS / "serial-arm.urdf", "--q", "10,40,-40", "--wrench", "1,2,3,0.1,0.2,0.3")
    np.testing.assert_allclose(out["stiffness"], same["stiffness"], rtol=1e-12, atol=1e-9 * np.abs(same["stiffness"]).max())
    # and through YAML and back
    back = tmp_path / "mimic.yaml"
    assert run("export", p, "--to", "yaml", "-o", back).exit_code == 0
    _same(out, solve_json(back, "--q", "10,40", "--wrench", "1,2,3,0.1,0.2,0.3"))
    again = tmp_path / "again.urdf"
    assert run("export", back, "--to", "urdf", "-o", again).exit_code == 0
    _same(out, solve_json(again, "--q", "10,40", "--wrench", "1,2,3,0.1,0.2,0.3"))


def test_mimic_errors_are_located(tmp_path):
    r = run("validate", _mimic_arm(tmp_path, ' offset="0.1"'))
    assert r.exit_code == 2 and "mimic offset" in r.stderr
    p = _mimic_arm(tmp_path)
    p.write_text(p.read_text().replace('<mimic joint="elbow"', '<mimic joint="elbw"'))
    r = run("validate", p)
    assert r.exit_code == 2 and "did you mean 'elbow'" in r.stderr and f"{p}:" in r.stderr
    p = _mimic_arm(tmp_path)
    p.write_text(p.read_text().replace("    actuated: [shoulder, elbow]", "    actuated: [shoulder]"))
    r = run("validate", p)
    assert r.exit_code == 2 and "not actuated" in r.stderr


def test_the_batched_path_equals_the_exact_one_with_a_mimic_joint(tmp_path):
    from pkmcli.engine.batched import PoseKind
    from pkmcli.robot import load

    robot = load(_mimic_arm(tmp_path))
    q = np.radians(np.array([[10, 40], [30, -20], [-50, 70.0]]))
    w = np.array([1, 2, 3, 0.1, 0.2, 0.3])
    res = robot.compiled().evaluate(PoseKind.JOINTS, q, w)
    assert res.batched.all()
    for i in range(len(q)):
        ex = robot.solve(q=q[i], wrench=w, exact=True)
        assert np.abs(res.stiffness[i] - ex.stiffness).max() <= 1e-10 * np.abs(ex.stiffness).max()
        assert np.abs(res.displacement[i] - ex.displacement).max() <= 1e-10 * np.abs(ex.displacement).max()
