"""``--set PATH=VALUE``: overriding values of a robot file from the command
line equals editing the file; bad paths and values are located errors."""

import shutil

import numpy as np
import pytest

from helpers import ROBOTS, ROOT, run, solve_json

CANT = ROOT / "tests" / "golden" / "base.yaml"
DELTA_JS = ROBOTS / "delta-joint-stiffness.yaml"


def _edited_copy(tmp_path, old: str, new: str):
    """delta-joint-stiffness.yaml with one text replaced, next to a copy of
    the delta.yaml it extends."""
    shutil.copy(ROBOTS / "delta.yaml", tmp_path / "delta.yaml")
    text = DELTA_JS.read_text()
    assert text.count(old) == 1
    p = tmp_path / "edited.yaml"
    p.write_text(text.replace(old, new))
    return p


def test_cantilever_tip_follows_an_overridden_section_dimension():
    # w = P L³ / (3 E I), I = b h³ / 12 (Gere & Timoshenko, App. G, case 1):
    # height 0.05 → 0.04 multiplies the deflection by (5/4)³
    base = solve_json(CANT, "--wrench", "0,0,-100,0,0,0")["displacement"][2]
    thin = solve_json(CANT, "--wrench", "0,0,-100,0,0,0", "--set", "sections.bar.height=0.04")["displacement"][2]
    assert thin / base == pytest.approx((0.05 / 0.04) ** 3, rel=1e-10)
    assert base == pytest.approx(-100 / (3 * 210e9 * 0.02 * 0.05**3 / 12), rel=1e-10)


def test_a_parameter_by_name_changes_every_use(tmp_path):
    args = ("--q", "15,45,75", "--wrench", "100,50,200,3,5,9")
    by_set = solve_json(DELTA_JS, *args, "--set", "K_rr=3.5e4")
    dotted = solve_json(DELTA_JS, *args, "--set", "parameters.K_rr=3.5e4")
    edited = solve_json(_edited_copy(tmp_path, "K_rr: 2.0e4", "K_rr: 3.5e4"), *args)
    base = solve_json(DELTA_JS, *args)
    assert by_set["stiffness"] == edited["stiffness"] == dotted["stiffness"]
    assert by_set["displacement"] == edited["displacement"]
    assert by_set["displacement"] != base["displacement"]  # it did change something


def test_an_anchored_value_changes_in_one_place_only(tmp_path):
    # the elbow's stiffness is the anchor &joint that the other five joints
    # alias: overriding it there must equal writing the elbow's out by
    # itself (the anchor moved to upper1), not changing all six
    args = ("--q", "15,45,75", "--wrench", "100,50,200,3,5,9")
    by_set = solve_json(DELTA_JS, *args, "--set", "templates.chain.joints.elbow.stiffness.tx=7e6")
    text = DELTA_JS.read_text()
    text = text.replace("elbow: {stiffness: &joint {tx: K_a,", "elbow: {stiffness: {tx: 7e6,")
    text = text.replace("upper1: {stiffness: *joint}",
                        "upper1: {stiffness: &joint {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr*deg, rz: K_rr*deg}}")
    shutil.copy(ROBOTS / "delta.yaml", tmp_path / "delta.yaml")
    (tmp_path / "edited.yaml").write_text(text)
    edited = solve_json(tmp_path / "edited.yaml", *args)
    assert by_set["stiffness"] == edited["stiffness"]
    assert by_set["displacement"] == edited["displacement"]


def test_expressions_are_accepted_as_in_the_file():
    args = ("--q", "15,45,75", "--wrench", "100,50,200,3,5,9")
    a = solve_json(DELTA_JS, *args, "--set", "K_rr=2*K_a/1000")
    b = solve_json(DELTA_JS, *args, "--set", "K_rr=4e4")
    np.testing.assert_allclose(a["stiffness"], b["stiffness"], rtol=1e-14, atol=0)


def test_a_list_item_by_index():
    # beams[0] and beams.0 address the same item: the beam's z axis turned
    # from z to y swaps its bending planes; the tip's stiffness entry along z
    # (rotation held) becomes 12EI/L³ with I = h b³/12, the weak one
    # (Przemieniecki, Theory of Matrix Structural Analysis, eq. 5.115)
    turned = ("--set", "bodies.beam.beams[0].z_axis.1=1", "--set", "bodies.beam.beams.0.z_axis.2=0")
    k = solve_json(CANT, *turned)["stiffness"][2][2]
    assert k == pytest.approx(12 * 210e9 * 0.05 * 0.02**3 / 12, rel=1e-10)
    assert solve_json(CANT)["stiffness"][2][2] == pytest.approx(12 * 210e9 * 0.02 * 0.05**3 / 12, rel=1e-10)


@pytest.mark.parametrize("setting, where, message", [
    ("materials.stel.E=1e9", "--set materials.stel.E=1e9:1:", "no such key 'stel' (did you mean 'steel'?)"),
    ("K_rx=4e4", "--set K_rx=4e4:1:", "did you mean 'K_r'?"),
    ("materials.steel=3", "--set materials.steel=3:1:", "is a group of values"),
    ("materials.steel.E.x=3", "--set materials.steel.E.x=3:1:", "is a single value"),
    ("materials.steel.E=-3", "--set materials.steel.E=-3:1:", "materials.steel.E: Input should be greater than 0"),
    ("bodies.beam.beams.4.section=bar", "--set bodies.beam.beams.4.section=bar:1:", "expected an item number 0 to 0"),
])
def test_bad_overrides_are_located_usage_errors(setting, where, message):
    file = DELTA_JS if setting.startswith("K_") else CANT
    r = run("validate", file, "--set", setting)
    assert r.exit_code == 2
    assert where in r.stderr and message in r.stderr, r.stderr
    assert "Traceback" not in r.output


@pytest.mark.parametrize("setting", ["foo", "=3", "a.b=", "a..b=1", "sections.bar.height=[1, 2]"])
def test_malformed_overrides_are_usage_errors(setting):
    r = run("solve", CANT, "--set", setting)
    assert r.exit_code == 2 and "--set" in r.stderr and "Traceback" not in r.output


def test_every_file_command_takes_set(tmp_path):
    bad = ("--set", "materials.steel.E=-1")
    commands = [
        ("validate", CANT),
        ("solve", CANT),
        ("info", CANT),
        ("fea", CANT),
        ("export", CANT, "--to", "opensees", "-o", tmp_path / "m.py"),
        ("map", ROBOTS / "delta.yaml", "--line", "0,0,-1.0", "0,0,-1.1", "--count", "2", "-o", tmp_path / "m.csv"),
        ("check", CANT, "--baseline", tmp_path / "b.json", "--update"),
        ("bench", CANT, "--poses", "2"),
        ("draw", CANT, "-o", tmp_path / "d.png"),
        ("sensitivity", CANT),
        ("fit", CANT, "--measurements", tmp_path / "none.csv", "--params", "materials.steel.E"),
        ("compensate", ROBOTS / "delta.yaml", "--tcp", "0,0,-1", "--wrench", "0,0,-200,0,0,0"),
    ]
    for cmd in commands:
        r = run(*cmd, *bad)
        assert r.exit_code == 2, (cmd, r.output)
        assert "materials.steel.E" in r.stderr, (cmd, r.stderr)


@pytest.mark.parametrize("setting", ["beams.²=1", "materials.steel.E=" + "9" * 400, "materials.steel.E=" + "9" * 5000])
def test_odd_digits_and_huge_numbers_are_usage_errors(setting):
    r = run("solve", CANT, "--set", setting)
    assert r.exit_code == 2 and "Traceback" not in r.output and "internal error" not in r.output
