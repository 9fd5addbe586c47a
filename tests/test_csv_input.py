"""Every CSV pkm reads is read one way, strictly (pkmcli.io.csv_input),
through the real command line on real files: ``pkm map --poses``, ``pkm
compensate --poses``, ``pkm fit --measurements`` and ``pkm plot`` of a CSV
map. A BOM, spaces around names and cells are read; a case-mismatched,
repeated or unknown column, a ragged row, a non-UTF-8 byte, a NUL, an empty
or header-only file, a non-finite cell are ``FILE:LINE:COL: column:
message`` errors, exit 2, never a traceback or a silently ignored column."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from helpers import ROBOTS, run

DELTA = ROBOTS / "delta.yaml"
STIFF = ROBOTS / "delta-joint-stiffness.yaml"
WRENCH = "0,0,-200,0,0,0"

#: Per command: its arguments before the file, the option, after it; a
#: valid header and row of its CSV.
COMMANDS = {
    "map": (("map", DELTA), "--poses", ("-o", "{tmp}/out.csv"), "x,y,z", "0.05,-0.03,-1.1"),
    "compensate": (("compensate", DELTA), "--poses", ("--wrench", WRENCH, "-o", "{tmp}/out.csv"),
                   "x,y,z", "0.05,-0.03,-1.1"),
    "fit": (("fit", STIFF), "--measurements", ("--params", "K_r"), "x,y,z,fz,disp_z", "0.05,-0.03,-1.1,-200,-1e-4"),
    "plot": (("plot",), "", ("-o", "{tmp}/out.png"), "x,y,z,c1.motor,status,disp_x,disp_y,disp_z",
             "0.05,-0.03,-1.1,0.7,ok,1e-6,2e-6,-1e-4"),
}


def pkm(command: str, tmp_path, data: bytes | str):
    """``pkm COMMAND`` on a CSV of ``data``; the file and the result."""
    before, option, after, _, _ = COMMANDS[command]
    path = tmp_path / "in.csv"
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    args = [*before, *([option] if option else []), path, *(a.format(tmp=tmp_path) for a in after)]
    return path, run(*args)


def assert_located(path, r, where: str, message: str) -> None:
    """Exit 2 with the message ``FILE:WHERE: ...message...`` on one line;
    no traceback, no internal error."""
    assert r.exit_code == 2, (r.exit_code, r.stderr)
    assert "Traceback" not in r.output and "internal error" not in r.stderr, r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith(f"{path}:{where}: ")]
    assert any(message in line for line in lines), r.stderr


def cases(header: str, row: str) -> list[tuple[str, bytes | str, str, str]]:
    """(id, file contents, where, message) of the bad files built from a
    command's valid ``header`` and ``row``."""
    names, cells = header.split(","), row.split(",")
    short = ",".join(cells[:-1])
    return [
        ("case", "X" + header[1:] + "\n" + row + "\n", "1:1", "X: unknown column (did you mean 'x'? "),
        ("repeated", f"{header},x\n{row},0.1\n", f"1:{len(header) + 2}", "x: repeated column"),
        ("near miss", f"{header},disp_zz\n{row},0.1\n", f"1:{len(header) + 2}",
         "disp_zz: unknown column (did you mean 'disp_z'?)"),
        ("unknown", f"{header}, foo\n{row},0.1\n", f"1:{len(header) + 3}", "foo: unknown column"),
        ("fewer cells", f"{header}\n{short}\n", f"2:{len(short) + 1}", f"{names[-1]}: missing cell"),
        ("more cells", f"{header}\n{row},7\n", f"2:{len(row) + 2}", "a cell beyond the header's last column"),
        ("latin-1", f"{header}\n".encode() + b"\xe9" + row.encode()[1:], "2:1", "byte 0xe9 is not UTF-8"),
        ("NUL", f"{header}\n\0{row[1:]}\n", "2:1", "a NUL character"),
        ("empty", "", "1:1", "empty file"),
        ("blank", "\n  \n", "1:1", "empty file"),
        ("header only", f"\n{header}\n\n", "2:1", "no rows below the header"),
        ("nan", f"{header}\n\nnan{row[4:]}\n", "3:1", "x: 'nan': must be finite"),
        ("inf", f"{header}\n-inf{row[4:]}\n", "2:1", "x: '-inf': must be finite"),
        ("1e400", f"{header}\n1e400{row[4:]}\n", "2:1", "x: '1e400' is beyond the floating-point range"),
        ("unit", f"{header}\n50mm{row[4:]}\n", "2:1", "x: '50mm' is not a number: give the value in SI"),
        ("text", f"{header}\n{row}\n0.1,abc{row[len(cells[0]) + len(cells[1]) + 1:]}\n", "3:5", "y: 'abc' is not a number"),
        ("open quote", f'{header}\n"{row}\n', "2:1", "a quote opened here is never closed"),
        ("bare quote", f'{header}\n0"1{row[4:]}\n', "2:2", "a quote inside an unquoted cell"),
    ]


ALL = [(c, *case) for c in COMMANDS for case in cases(*COMMANDS[c][3:])]


@pytest.mark.parametrize("command, name, data, where, message", ALL, ids=[f"{c}-{n}" for c, n, *_ in ALL])
def test_bad_files_are_located_errors(tmp_path, command, name, data, where, message):
    path, r = pkm(command, tmp_path, data)
    assert_located(path, r, where, message)


def map_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("text", [
    "\ufeffx,y,z\n0.05,-0.03,-1.1\n",  # Excel's CSV UTF-8: a BOM before x
    "x, y, z\n0.05, -0.03, -1.1\n",  # spaces after the commas
    ' "x" ,y,z\r\n\r\n 0.05 ,"-0.03",-1.1\r\n',  # quotes, spaces, CRLF, a blank line
])
def test_a_bom_and_spaces_are_read(tmp_path, text):
    """The file's x, y and z are the map's row, not the robot's own values
    (a BOM used to hide x, spaces y and z)."""
    path, r = pkm("map", tmp_path, text.encode("utf-8"))
    assert r.exit_code == 0, r.stderr
    (row,) = map_rows(tmp_path / "out.csv")
    assert [float(row[c]) for c in "xyz"] == [0.05, -0.03, -1.1] and row["status"] == "ok"


def test_a_bom_and_spaces_in_measurements_and_results(tmp_path):
    """fit and plot read the BOM's first column and spaced names too."""
    path, r = pkm("fit", tmp_path, "\ufeffx , y , z , fz , disp_z\n0.05,-0.03,-1.1,-200,-1e-4\n")
    assert "1 readings, 1 parameters" in r.stdout, r.stderr
    header, row = COMMANDS["plot"][3:]
    path, r = pkm("plot", tmp_path, "\ufeff" + header.replace(",", ", ") + "\n" + "\n".join(
        row.replace("0.05", str(0.05 * i)) for i in range(3)) + "\n")
    assert r.exit_code == 0, r.stderr
    assert (tmp_path / "out.png").stat().st_size > 10_000


def test_a_maps_own_csv_fed_back_gives_the_same_rows(tmp_path):
    """A map's CSV (with its status, displacement, index and matrix
    columns, known and ignored) as --poses: the same rows, solved at its
    actuated values."""
    first = tmp_path / "first.csv"
    r = run("map", DELTA, "--line", "-0.1,0.1,-1.1", "0.1,-0.05,-1.2", "--count", "3", "--wrench", WRENCH,
            "--matrix", "-o", first)
    assert r.exit_code == 0, r.stderr
    again = tmp_path / "again.csv"
    r = run("map", DELTA, "--poses", first, "--wrench", WRENCH, "--matrix", "-o", again)
    assert r.exit_code == 0, r.stderr
    a, b = map_rows(first), map_rows(again)
    assert len(a) == len(b) == 3 and list(a[0]) == list(b[0])
    for ra, rb in zip(a, b):
        assert ra["status"] == rb["status"] == "ok"
        big = max(abs(float(ra[c])) for c in ra if c.startswith("K_"))
        for c in ra:
            if c not in ("status", "message"):  # the matrix to 1e-9 of its largest entry
                atol = 1e-9 * big if c.startswith("K_") else 1e-12
                np.testing.assert_allclose(float(rb[c]), float(ra[c]), rtol=1e-8, atol=atol, err_msg=c)


def test_a_joint_column_of_a_result_stands_before_its_status(tmp_path):
    """A map's actuated joints, which only the robot names, are columns of
    any name before ``status``; after it, an unknown name is an error."""
    header, row = COMMANDS["plot"][3:]
    path, r = pkm("plot", tmp_path, header + ",c2.motor\n" + row + ",0.5\n")
    assert_located(path, r, f"1:{len(header) + 2}", "c2.motor: unknown column")
    path, r = pkm("plot", tmp_path, header.replace("disp_z", "dips_z") + "\n" + row + "\n")
    assert_located(path, r, f"1:{header.index('disp_z') + 1}", "dips_z: unknown column (did you mean 'disp_z'?)")


def test_many_bad_rows_are_reported_in_a_screenful(tmp_path):
    """Every bad cell at once, in the order of the file, at most 20 lines
    and one saying how many more."""
    path, r = pkm("map", tmp_path, "x,y,z\n" + "a,b,c\n" * 30)
    assert r.exit_code == 2
    lines = r.stderr.splitlines()
    assert lines[:3] == [f"{path}:2:1: x: 'a' is not a number", f"{path}:2:3: y: 'b' is not a number",
                         f"{path}:2:5: z: 'c' is not a number"]
    assert len(lines) == 21 and lines[-1] == f"{path}:8:5: and 70 more problems"
