"""Exported files treat the robot file's text as data (issue: exports are
data, not code): a name holding quotes, triple quotes, backslashes, line
breaks, ``\\N{...}``, XML and YAML metacharacters or non-Latin letters is
written through the target language's own quoting, so that the exported
OpenSeesPy script runs without executing any of it, the URDF and the YAML
parse, and every export reads back as the same model with the same name.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml
from lxml import etree

from helpers import ROBOTS, run, solve_json

HOSTILE_NAMES = [
    '"""; import os; os.system("touch PWNED"); """',
    "'''; __import__('os').system('touch PWNED'); '''",
    'x" + __import__("os").system("touch PWNED") + "',
    "back\\slash \\N{BULLET} \\x41 \\u0041 \\",
    "line one\nline two\r\n\ttabbed",
    '<robot name="x"/> & ]]> <![CDATA[ &amp; <!-- -->',
    "key: value # hash - [a, {b: c}] *alias &anchor !tag %YAML --- ...",
    "Дельта 三角 δέλτα ロボット",
    "breaks \x85 \u2028 \u2029 and a BOM \ufeff",
    "bell \x07 and escape \x1b[31m",
]

WRENCH = "100,-40,30,2,-3,5"


def _robot(tmp_path, name: str):
    """robots/four-bar.yaml under ``name`` (a YAML double-quoted string,
    exactly as a user may write it)."""
    text = (ROBOTS / "four-bar.yaml").read_text()
    text = text.replace("name: planar four-bar, locked input", "name: " + json.dumps(name, ensure_ascii=True))
    path = tmp_path / "robot.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def _name_of(path) -> str:
    from pkmcli.robot import load

    return load(path).name


def _script_strings(tree: ast.AST) -> list[str]:
    """Every string constant of the script, docstrings included."""
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_yaml_and_urdf_exports_read_back_the_same_model_and_name(tmp_path, name):
    src = _robot(tmp_path, name)
    assert _name_of(src) == name
    base = solve_json(src, "--wrench", WRENCH)
    urdf, back, again = tmp_path / "r.urdf", tmp_path / "back.yaml", tmp_path / "again.yaml"
    for args in ((src, "--to", "urdf", "-o", urdf), (urdf, "--to", "yaml", "-o", back),
                 (back, "--to", "yaml", "-o", again)):
        r = run("export", *args)
        assert r.exit_code == 0, r.stderr
    # each parses as its own language, and the URDF has one robot element
    root = etree.fromstring(urdf.read_bytes())
    assert root.tag == "robot" and len(root.findall("link")) == 4
    for f in (back, again):
        assert yaml.safe_load(f.read_text(encoding="utf-8"))["name"] == name
    for f in (urdf, back, again):
        assert _name_of(f) == name
        other = solve_json(f, "--wrench", WRENCH)
        np.testing.assert_allclose(other["displacement"], base["displacement"], rtol=1e-12, atol=0)
        np.testing.assert_allclose(other["stiffness"], base["stiffness"], rtol=1e-12,
                                   atol=1e-12 * np.abs(base["stiffness"]).max())
    assert not list(tmp_path.glob("PWNED*"))


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_an_exported_script_holds_the_name_only_in_a_string_literal(tmp_path, name):
    src = _robot(tmp_path, name)
    script = tmp_path / "model.py"
    r = run("export", src, "--to", "opensees", "--wrench", WRENCH, "-o", script)
    assert r.exit_code == 0, r.stderr
    tree = ast.parse(script.read_text(encoding="utf-8"))  # it parses, whatever the name
    # the name is in exactly one literal (the title), not in the docstring
    holding = [s for s in _script_strings(tree) if name in s]
    assert len(holding) == 1 and holding[0].startswith(name)
    assert name not in (ast.get_docstring(tree) or "")


def test_an_exported_script_runs_without_executing_the_name(tmp_path):
    pytest.importorskip("openseespy.opensees", exc_type=ImportError)
    # the exploit: a name that closes the docstring and calls os.system
    name = HOSTILE_NAMES[0]
    src = _robot(tmp_path, name)
    script = tmp_path / "model.py"
    assert run("export", src, "--to", "opensees", "--wrench", WRENCH, "-o", script).exit_code == 0
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert not list(tmp_path.glob("PWNED*"))
    assert p.stdout.splitlines()[0] == f"{name} in OpenSees"
    # and it is the same model: its displacement is pkm's (penalty springs
    # extrapolated, as pkm fea compares them: to 1e-6 of the largest)
    values = ast.literal_eval(p.stdout.split("(m, rad):", 1)[1].strip())
    exact = solve_json(src, "--wrench", WRENCH)["displacement"]
    scale = np.abs(exact).max()
    np.testing.assert_allclose(values, exact, rtol=0, atol=1e-6 * scale)
