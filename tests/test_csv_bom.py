"""Every CSV that pkm reads (``--poses``, ``--measurements``, a map for
``pkm plot``) goes through the one reader of :mod:`pkmcli.io.csv_input`:
a file as Excel writes it ("CSV UTF-8": a byte-order mark, CRLF line ends)
reads as the same file without them."""

from __future__ import annotations

import subprocess
import sys

from pkmcli.io.results import read_rows

from helpers import FOUR_BAR_READINGS, ROBOTS, ROOT, run

BOM = b"\xef\xbb\xbf"


def excel(text: str) -> bytes:
    """``text`` as Excel's "CSV UTF-8" writes it: a BOM, CRLF line ends."""
    return BOM + text.replace("\n", "\r\n").encode("utf-8")


def pkm(*args) -> subprocess.CompletedProcess:
    """The real CLI, in a process of its own."""
    return subprocess.run([sys.executable, "-m", "pkmcli", *map(str, args)], capture_output=True, cwd=ROOT, timeout=600)


def test_poses_with_a_bom_and_crlf_give_the_same_map_byte_for_byte(tmp_path):
    grid = tmp_path / "grid.csv"
    r = pkm("map", ROBOTS / "delta.yaml", "--grid", "x=-0.1:0.1:3", "--grid", "y=-0.05:0.05:2", "--grid", "z=-1.05",
            "--wrench", "0,0,-200,0,0,0", "--matrix", "-o", grid)
    assert r.returncode == 0, r.stderr
    lines = grid.read_text().splitlines()
    head = lines[0].split(",")
    keep = [head.index(c) for c in ("x", "y", "z")]
    poses = "".join(",".join(line.split(",")[k] for k in keep) + "\n" for line in lines)
    maps = {}
    for name, data in (("plain", poses.encode()), ("excel", excel(poses))):
        src = tmp_path / f"{name}.csv"
        src.write_bytes(data)
        out = tmp_path / f"{name}-map.csv"
        r = pkm("map", ROBOTS / "delta.yaml", "--poses", src, "--wrench", "0,0,-200,0,0,0", "--matrix", "-o", out)
        assert r.returncode == 0, r.stderr
        maps[name] = out.read_bytes()
    assert maps["excel"] == maps["plain"] == grid.read_bytes()


def test_a_map_with_a_bom_and_crlf_plots_the_same_rows(tmp_path):
    grid = tmp_path / "grid.csv"
    r = run("map", ROBOTS / "delta.yaml", "--grid", "x=-0.1:0.1:2", "--grid", "y=0", "--grid", "z=-1.05", "-o", grid)
    assert r.exit_code == 0, r.stderr
    excel_map = tmp_path / "excel.csv"
    excel_map.write_bytes(excel(grid.read_text()))
    assert read_rows(excel_map) == read_rows(grid)


def test_measurements_with_a_bom_and_crlf_fit_the_same(tmp_path):
    meas = tmp_path / "readings.csv"
    fitted = tmp_path / "fitted.yaml"
    out = {}
    for name, data in (("plain", FOUR_BAR_READINGS.encode()), ("excel", excel(FOUR_BAR_READINGS))):
        meas.write_bytes(data)
        fitted.unlink(missing_ok=True)
        r = run("fit", ROBOTS / "four-bar.yaml", "--measurements", meas, "--params",
                "sections.link.width,sections.link.height", "-o", fitted)
        assert r.exit_code == 0, r.stderr
        out[name] = (r.stdout, r.stderr, fitted.read_bytes())
    assert out["excel"] == out["plain"]
    assert "11 readings, 2 parameters" in out["excel"][0]
