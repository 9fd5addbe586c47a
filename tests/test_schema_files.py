"""The committed JSON Schema and the example robot files."""

import json

import pytest

from pkmcli.io.json_schema import robot_schema

from helpers import ROBOTS, ROOT, run

SCHEMA_FILE = ROOT / "schemas" / "robot.schema.json"
EXAMPLES = sorted(ROBOTS.glob("*.yaml"))


def test_committed_schema_equals_the_generated_one():
    committed = json.loads(SCHEMA_FILE.read_text())
    assert committed == robot_schema(), "run: pkm schema > schemas/robot.schema.json"


def test_pkm_schema_prints_the_schema():
    result = run("schema")
    assert result.exit_code == 0
    assert json.loads(result.stdout) == robot_schema()


def test_schema_forbids_unknown_keys():
    s = robot_schema()
    assert s["additionalProperties"] is False
    assert all(d.get("additionalProperties") is False for d in s["$defs"].values() if d.get("type") == "object")


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_files_declare_the_schema_and_are_valid(path):
    text = path.read_text()
    if "\nurdf:" not in text:  # a URDF sidecar holds a URDF's structural data, not a robot file
        assert text.splitlines()[0] == "# yaml-language-server: $schema=../schemas/robot.schema.json"
    result = run("validate", path)
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_files_solve(path):
    result = run("solve", path, "--format", "json")
    assert result.exit_code == 0, result.output
