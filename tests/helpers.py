"""Shared test helpers: build robots from dicts or YAML text, run the CLI."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import yaml
from click.testing import CliRunner

from pkmcli.cli.main import cli
from pkmcli.io.robot_file import validate_document
from pkmcli.io.yaml_source import SourceMap, parse_yaml
from pkmcli.model.build import build_structure
from pkmcli.robot import Robot

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "robots"


def robot_from_dict(doc: dict) -> Robot:
    """A robot from a plain document, validated like a file."""
    return Robot(build_structure(validate_document(doc, SourceMap("<dict>")), None))


def robot_from_yaml(text: str, name: str = "<text>") -> Robot:
    data, source = parse_yaml(text, name)
    return Robot(build_structure(validate_document(data, source), source))


def write_yaml(tmp_path: Path, doc: dict | str, name: str = "robot.yaml") -> Path:
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False))
    return p


def run(*args: str):
    """Run ``pkm ARGS`` through click's runner; stdout and stderr apart."""
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    return result


def solve_json(*args: str) -> dict:
    r = run("solve", *args, "--format", "json")
    assert r.exit_code == 0, r.output + r.stderr
    return json.loads(r.stdout)


def cantilever_doc(direction, L, z_axis, E=210e9, G=80e9, A=3e-4, Iy=4e-8, Iz=9e-8, J=5e-8, elements=1):
    """One beam clamped at the origin, free end at ``L·unit(direction)``."""
    d = np.asarray(direction, float)
    tip = (L * d / np.linalg.norm(d)).tolist()
    return {
        "materials": {"m": {"E": E, "G": G}},
        "sections": {"s": {"A": A, "Iy": Iy, "Iz": Iz, "J": J}},
        "bodies": {
            "ground": {"type": "ground", "points": {"o": [0.0, 0.0, 0.0]}},
            "beam": {
                "type": "flexible",
                "points": {"root": [0.0, 0.0, 0.0], "tip": tip},
                "beams": [{"between": ["root", "tip"], "section": "s", "material": "m",
                           "z_axis": list(map(float, z_axis)), "elements": elements}],
            },
        },
        "joints": {"clamp": {"type": "fixed", "between": ["ground.o", "beam.root"]}},
        "tcp": "beam.tip",
    }


# -- real pkm processes (maps killed, interrupted, resumed) ---------------------------------

def wait_for_rows(path: Path, rows: int, proc, timeout: float = 120.0, poll: float = 0.005) -> None:
    """Wait until the map ``proc`` writes to ``path`` has more than ``rows``
    lines; fail if it ends first or takes longer than ``timeout`` s."""
    import pytest

    deadline = time.time() + timeout
    while time.time() < deadline:
        if path.exists() and path.read_bytes().count(b"\n") > rows:
            return
        if proc.poll() is not None:
            pytest.fail(f"the map ended (exit {proc.returncode}) before it had {rows} rows")
        time.sleep(poll)
    pytest.fail("no rows in time")


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux)."""
    with open(f"/proc/{pid}/task/{pid}/children") as f:
        return [int(p) for p in f.read().split()]


def error_line(stderr: str) -> str:
    """The one line of a refused or failed run (and nothing else)."""
    assert "internal error" not in stderr and "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr
    return lines[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (a map and its record, parts), but the
    empty lock files that a run leaves (harmless: the system drops a lock
    with its holder)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not p.name.endswith(".lock")}


#: the fit example of docs/analyses.md (docs/examples/four-bar-readings.csv):
#: readings of robots/four-bar.yaml's point M whose links are 31 mm wide and
#: 14.5 mm high (pkm solve --set sections.link.width=31 --set
#: sections.link.height=14.5, 6 digits), the file saying 30 and 15
FOUR_BAR_READINGS = """\
fx,fy,fz,mz,disp_x,disp_y,disp_z,rot_x,rot_z
100,0,0,0,0.00282171,-0.00033161,,,0.00193982
0,-100,0,0,0.00033161,-0.000317671,,,0.000200507
0,0,20,0,,,0.00206683,0.00392395,
0,0,0,5,9.69908e-05,-1.00254e-05,,,0.000184241
"""
