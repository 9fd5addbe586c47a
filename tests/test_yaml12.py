"""Robot files read as YAML 1.2, through the CLI.

YAML 1.2.2, §10.3.2 "Tag Resolution" of the core schema
(https://yaml.org/spec/1.2.2/#1032-tag-resolution): integers are
``[-+]?[0-9]+`` (decimal, so ``030`` is 30), ``0o[0-7]+`` (octal) and
``0x[0-9a-fA-F]+`` (hex); floats ``[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)
([eE][-+]?[0-9]+)?`` and ``.inf``, ``.nan``; booleans ``true``/``false``
(three capitalisations); null ``null``, ``~`` or nothing; any other plain
scalar is a string. PyYAML resolves YAML 1.1 (yaml.org/type/int.html,
bool.html): ``030`` octal 24, ``1:30`` base 60 (90), ``1_000`` 1000,
``yes``/``on`` true, ``210e9`` a string. A robot file's number fields take
numbers, or strings as expressions (so ``1:30`` is no expression, and
``1_000``, a Python literal, is refused as a number YAML 1.2 does not
write); its names take strings.
"""

import json

import pytest

from helpers import ROBOTS, run

ROBOT = """\
name: NAME
parameters: {p: VALUE}
materials: {m: {E: 2.1e11, nu: 0.3}}
sections: {s: {shape: circle, diameter: 0.05}}
bodies:
  g: {type: ground, points: {o: [0, 0, 0]}}
  BODY: {type: flexible, points: {o: [0, 0, 0], tip: [1, 0, 0]}, beams: [{between: [o, tip], section: s, material: m}]}
joints: {c: {type: fixed, between: [g.o, BODY.o]}}
tcp: BODY.tip
"""
WRENCH = ("--wrench", "0,0,-1,0,0,0")

#: number field: plain scalar → its value as YAML 1.2 reads it
READINGS = {"030": 30.0, "0o30": 24.0, "0x1F": 31.0, ".5": 0.5, "1e3": 1000.0, "1.": 1.0}
#: number field: plain scalar → the located error (YAML 1.1 read a number)
REFUSED = {
    "1:30": "'1:30' is neither a number nor a valid expression",          # YAML 1.1: 90
    "1_000": "'1_000' is not a number as YAML 1.2 writes one",            # YAML 1.1: 1000
    "yes": "unknown parameter 'yes'",                                     # YAML 1.1: true
    "on": "unknown parameter 'on'",                                       # YAML 1.1: true
    "~": "a parameter must be a number or an expression",                 # null
    "0b11": "'0b11' is not a number as YAML 1.2 writes one",              # YAML 1.1: 3
    "!!int 1_000": "'1_000' is not an integer of YAML 1.2's core schema",
}


def _robot(tmp_path, value="1", name="x", body="arm", text=ROBOT):
    p = tmp_path / "robot.yaml"
    p.write_text(text.replace("VALUE", value).replace("NAME", name).replace("BODY", body))
    return p


def _read(path, *args) -> float:
    r = run("sensitivity", path, "--params", "p", *WRENCH, "--format", "json", *args)
    assert r.exit_code == 0, r.stderr
    (param,) = json.loads(r.stdout)["parameters"]
    return param["value"]


@pytest.mark.parametrize("value, expected", READINGS.items())
def test_numbers_read_as_yaml_12(tmp_path, value, expected):
    assert _read(_robot(tmp_path, value)) == expected


def test_a_signed_hex_is_an_expression(tmp_path):
    # the core schema's hex has no sign: "-0x1" is a string, and as an
    # expression minus 0x1 (sensitivity calls it an expression, not a number)
    r = run("sensitivity", _robot(tmp_path, "-0x1"), "--params", "p", *WRENCH)
    assert r.exit_code == 2 and "is '-0x1', not a number" in r.stderr, r.stderr


@pytest.mark.parametrize("value, message", REFUSED.items())
def test_yaml_11_numbers_are_located_errors(tmp_path, value, message):
    p = _robot(tmp_path, value)
    r = run("validate", p)
    assert r.exit_code == 2
    assert r.stderr.startswith(f"{p}:2:") and message in r.stderr, r.stderr
    assert "Traceback" not in r.output


@pytest.mark.parametrize("value", ["yes", "on", "no", "off", "1:30", "1_000", "2024-01-01", "="])
def test_yaml_11_scalars_are_names(tmp_path, value):
    # YAML 1.1 read booleans, a base-60 number, 1000, a date, a value key
    p = _robot(tmp_path, name=value)
    r = run("info", p)
    assert r.exit_code == 0, r.stderr
    assert r.stdout.splitlines()[0] == f"{p}: {value}"


@pytest.mark.parametrize("body", ["on", "yes", "off", "n", "y"])
def test_yaml_11_booleans_name_bodies(tmp_path, body):
    # YAML 1.1: a key `on:` is true, not a body name
    r = run("info", _robot(tmp_path, body=body))
    assert r.exit_code == 0, r.stderr


@pytest.mark.parametrize("value, message", [("030", "Input should be a valid string"),
                                            ("1e3", "Input should be a valid string"),
                                            ("true", "Input should be a valid string")])
def test_numbers_are_no_names(tmp_path, value, message):
    p = _robot(tmp_path, name=value)
    r = run("validate", p)
    assert r.exit_code == 2 and r.stderr.startswith(f"{p}:1:7: name: {message}"), r.stderr


@pytest.mark.parametrize("value", [".inf", "-.inf", ".nan"])
def test_non_finite_numbers_are_refused(tmp_path, value):
    p = _robot(tmp_path, value)
    r = run("validate", p)
    assert r.exit_code == 2 and r.stderr.startswith(f"{p}:2:") and "finite" in r.stderr, r.stderr


# --- the YAML of a URDF's <pkm:structure> -------------------------------------

def _arm(tmp_path, value):
    text = (ROBOTS / "serial-arm.urdf").read_text()
    head = "    units: {length: m, force: N, angle: deg}\n"
    assert head in text
    p = tmp_path / "arm.urdf"
    p.write_text(text.replace(head, head + f"    parameters: {{p: {value}}}\n", 1))
    line = text[: text.index(head)].count("\n") + 2
    return p, line


@pytest.mark.parametrize("value, expected", [("030", 30.0), ("0o30", 24.0), ("0x1F", 31.0), (".5", 0.5),
                                             ("1e3", 1000.0)])
def test_urdf_structure_reads_yaml_12(tmp_path, value, expected):
    p, _ = _arm(tmp_path, value)
    assert _read(p) == expected


@pytest.mark.parametrize("value, message", [(k, REFUSED[k]) for k in ("1:30", "1_000", "yes", "on", "~")])
def test_urdf_structure_refuses_yaml_11_numbers_at_the_files_line(tmp_path, value, message):
    p, line = _arm(tmp_path, value)
    r = run("validate", p)
    assert r.exit_code == 2 and r.stderr.startswith(f"{p}:{line}:") and message in r.stderr, r.stderr


# --- --set ----------------------------------------------------------------------

@pytest.mark.parametrize("value, expected", [("030", 30.0), ("0o30", 24.0), ("0x1F", 31.0), (".5", 0.5),
                                             ("1e3", 1000.0)])
def test_set_reads_yaml_12(tmp_path, value, expected):
    assert _read(_robot(tmp_path), "--set", f"p={value}") == expected


@pytest.mark.parametrize("value, message", [("1:30", REFUSED["1:30"]), ("1_000", REFUSED["1_000"]),
                                            ("yes", REFUSED["yes"]), ("on", REFUSED["on"]),
                                            ("~", "is not a number, an expression or a name")])
def test_set_refuses_yaml_11_numbers_located(tmp_path, value, message):
    r = run("validate", _robot(tmp_path), "--set", f"p={value}")
    # a null is no value at all: the option itself is refused (click's usage error)
    where = "Invalid value for '--set'" if value == "~" else f"--set p={value}:1:3:"
    assert r.exit_code == 2 and where in r.stderr and message in r.stderr, r.stderr
