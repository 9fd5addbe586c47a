"""Golden error cases: a broken file, the exact message, the exit code.

Each file in tests/golden/ is tests/golden/base.yaml broken one way.
"""

import pytest

from helpers import ROOT, run

GOLDEN = ROOT / "tests" / "golden"

CASES = [
    ("unknown-key.yaml", "validate", 2,
     ["unknown-key.yaml:3:30: materials.steel.rho: unknown key 'rho'"]),
    ("misspelled-section.yaml", "validate", 2,
     ["misspelled-section.yaml:14:41: bodies.beam.beams[0].section: unknown section 'barr' (did you mean 'bar'?)"]),
    ("negative-E.yaml", "validate", 2,
     ["negative-E.yaml:3:14: materials.steel.E: Input should be greater than 0"]),
    ("zero-length-beam.yaml", "validate", 2,
     ["zero-length-beam.yaml:14:19: bodies.beam.beams[0].between: zero-length beam: its end points coincide"]),
    ("python-tag.yaml", "validate", 2,
     ["python-tag.yaml:18:14: description: unsupported tag !!python/object:os.system"]),
    ("mechanism.yaml", "solve", 1,
     ["mechanism.yaml:10:3: bodies.beam: the structure is not fully constrained (a mechanism): "
      "free motion of 'beam' (rotation about ("]),
]


@pytest.mark.parametrize("name, command, code, expected", CASES, ids=[c[0] for c in CASES])
def test_golden_error(name, command, code, expected, monkeypatch):
    monkeypatch.chdir(GOLDEN)
    result = run(command, name)
    assert result.exit_code == code, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == len(expected), result.stderr
    for line, want in zip(lines, expected):
        assert line.startswith(want), f"\n got: {line}\nwant: {want}"
    assert "Traceback" not in result.output


def test_the_base_file_of_the_golden_cases_is_valid(monkeypatch):
    monkeypatch.chdir(GOLDEN)
    assert run("validate", "base.yaml").exit_code == 0
    assert run("solve", "base.yaml").exit_code == 0


def test_every_problem_of_a_file_is_reported_at_once(tmp_path):
    base = (GOLDEN / "base.yaml").read_text()
    schema_level = base.replace("E: 210e9, nu: 0.3", "E: -1, nu: 0.3, rho: 1")
    refs = base.replace("section: bar, material: steel", "section: barr, material: stel")
    for name, text, want in (
        ("schema.yaml", schema_level, ["materials.steel.E", "materials.steel.rho"]),
        ("refs.yaml", refs, ["unknown section 'barr'", "unknown material 'stel'"]),
    ):
        (tmp_path / name).write_text(text)
        result = run("validate", tmp_path / name)
        assert result.exit_code == 2
        assert len(result.stderr.splitlines()) == 2, result.stderr
        for w in want:
            assert w in result.stderr


@pytest.mark.parametrize(
    "text, where, message",
    [
        ("a: 1\na: 2\n", "2:1", "duplicate key 'a'"),
        ("bodies: {g: {type: ground}}\n  bad: indent\n", "2:", ""),
        ("- 1\n- 2\n", "1:1", "a robot file must be a mapping"),
        ("", "1:1", "a robot file must be a mapping, got an empty file"),
        ("bodies: {g: {type: ground, points: {a: [1, 2, .nan]}}}\n", "1:", "finite number"),
        ("bodies: {g: {type: ground, points: {a: [1, 2, 'thre']}}}\n", "1:", "unknown parameter 'thre'"),
        ("bodies: {g: {type: ground, points: {a: [1, 2, true]}}}\n", "1:", "valid number"),
        ("bodies: {g: {type: ground, points: {a: [1, 2, '__import__(\"os\")']}}}\n", "1:", "only arithmetic"),
        ("bodies: {g: {type: grund}}\n", "1:", "did you mean 'ground'?"),
    ],
)
def test_broken_yaml_is_a_located_error(tmp_path, text, where, message):
    (tmp_path / "f.yaml").write_text(text)
    result = run("validate", tmp_path / "f.yaml")
    assert result.exit_code == 2, result.output
    assert f"f.yaml:{where}" in result.stderr and message in result.stderr, result.stderr


def test_binary_garbage_is_refused(tmp_path):
    (tmp_path / "g.yaml").write_bytes(b"\x00\xff\xfe garbage \x80")
    result = run("validate", tmp_path / "g.yaml")
    assert result.exit_code == 2 and "not UTF-8" in result.stderr


def test_missing_file_is_a_usage_error(tmp_path):
    result = run("solve", tmp_path / "nope.yaml")
    assert result.exit_code == 2 and "cannot read" in result.stderr and "nope.yaml" in result.stderr


def test_alias_bomb_is_bounded(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    (tmp_path / "bomb.yaml").write_text("\n".join(lines) + "\n")
    result = run("validate", tmp_path / "bomb.yaml")
    assert result.exit_code == 2 and "alias expansion" in result.stderr


def test_mechanism_names_the_free_motion(tmp_path):
    """A four-bar whose input is not locked moves: the message names the
    crank turning about z at A and the coupler about its instantaneous
    centre."""
    text = (ROOT / "robots" / "four-bar.yaml").read_text().replace(
        "input: {type: fixed, between: [ground.A, crank.A]}",
        "input: {type: revolute, between: [ground.A, crank.A], axis: [0, 0, 1]}",
    )
    (tmp_path / "free.yaml").write_text(text)
    result = run("solve", tmp_path / "free.yaml")
    assert result.exit_code == 1
    msg = result.stderr
    assert "not fully constrained" in msg
    assert "'crank' (rotation about (0.000, 0.000, -1.000) through (0, 0, 0) m)" in msg, msg
    # the coupler turns about the instantaneous centre: crank and rocker lines
    # y = 3x and y = -7(x - 1) meet at (0.7, 2.1) m
    assert "'coupler' (rotation about (0.000, 0.000, 1.000) through (0.7, 2.1, 0) m)" in msg, msg
    assert "'rocker'" in msg and "'coupler'" in msg


def test_point_held_rigidly_is_an_analysis_error(tmp_path):
    text = (GOLDEN / "base.yaml").read_text().replace("tcp: beam.tip", "tcp: beam.root")
    (tmp_path / "held.yaml").write_text(text)
    result = run("solve", tmp_path / "held.yaml")
    assert result.exit_code == 1 and "held rigidly" in result.stderr, result.stderr


def test_a_delta_pose_near_its_workspace_boundary_warns_with_its_condition():
    # x = y = 0: the three chains stretch together towards z ≈ −1.682 m,
    # where arm and long sides line up (|C − A| → L_arm + L_fore, spec)
    import json

    from helpers import ROBOTS

    near = run("solve", ROBOTS / "delta.yaml", "--tcp", "0,0,-1.6815", "--wrench", "0,0,-200,0,0,0", "--format", "json")
    assert near.exit_code == 0
    out = json.loads(near.stdout)
    assert out["kinematic_condition"] > 1e3 and len(out["warnings"]) == 1
    assert "near-singular" in near.stderr and f"{out['kinematic_condition']:.3g}" in near.stderr
    table = run("solve", ROBOTS / "delta.yaml", "--tcp", "0,0,-1.6815")
    assert "kinematic condition:" in table.stdout and "warning: near-singular" in table.stdout
    regular = run("solve", ROBOTS / "delta.yaml", "--q", "15,45,75", "--format", "json")
    ok = json.loads(regular.stdout)
    assert 10 < ok["kinematic_condition"] < 100 and ok["warnings"] == [] and "warning" not in regular.stderr


@pytest.mark.parametrize("tcp, chains", [("0,0,-1.69", ("c1", "c2", "c3")), ("-1.12,0,-0.9", ("c2", "c3"))])
def test_a_delta_pose_beyond_its_boundary_names_the_chain(tcp, chains):
    from helpers import ROBOTS

    r = run("solve", ROBOTS / "delta.yaml", "--tcp", tcp)
    assert r.exit_code == 1 and "unreachable" in r.stderr
    where = r.stderr.split("where the closure equations fail", 1)[-1]
    assert "chain" in where and any(f"'{c}'" in where for c in chains), r.stderr


def test_maps_carry_the_kinematic_condition(tmp_path):
    import csv

    from helpers import ROBOTS

    out = tmp_path / "m.csv"
    r = run("map", ROBOTS / "delta.yaml", "--line", "0,0,-1.3", "0,0,-1.6815", "--count", "4", "-o", out)
    assert r.exit_code == 0, r.stderr
    rows = list(csv.DictReader(open(out)))
    kc = [float(row["kinematic_condition"]) for row in rows]
    assert kc[0] < 100 and kc[-1] > 1e3 and kc == sorted(kc)
    # the same number as pkm solve's at that pose
    import json

    one = json.loads(run("solve", ROBOTS / "delta.yaml", "--tcp", "0,0,-1.6815", "--format", "json").stdout)
    assert kc[-1] == pytest.approx(one["kinematic_condition"], rel=1e-6)


@pytest.mark.parametrize("old, new, message", [
    ("E: 210e9", "E: " + "9" * 5000, "beyond floating point"),                         # PyYAML's int limit
    ("z_axis: [0, 0, 1]}", "z_axis: [0, 0, 1], elements: 1000}", None),              # fine as it is (the limit)
])
def test_numbers_beyond_floating_point_are_located_usage_errors(tmp_path, old, new, message):
    base = (ROOT / "tests" / "golden" / "base.yaml").read_text()
    assert old in base
    p = tmp_path / "r.yaml"
    p.write_text(base.replace(old, new))
    r = run("validate", p)
    if message is None:
        assert r.exit_code == 0, r.stderr
    else:
        assert r.exit_code == 2 and message in r.stderr and f"{p}:" in r.stderr, r.stderr
    assert "internal error" not in r.output + r.stderr


def test_a_huge_modulus_over_many_elements_is_refused(tmp_path):
    # 12 E I / l³ with l = L / elements: finite for one element (2.4e300),
    # beyond floating point for 1,000 (2.4e309; more are refused by the limit)
    base = (ROOT / "tests" / "golden" / "base.yaml").read_text().replace("E: 210e9", "E: 1e306")
    p = tmp_path / "r.yaml"
    p.write_text(base)
    assert run("validate", p).exit_code == 0
    p.write_text(base.replace("z_axis: [0, 0, 1]}", "z_axis: [0, 0, 1], elements: 1000}"))
    r = run("validate", p)
    assert r.exit_code == 2 and "overflows" in r.stderr
