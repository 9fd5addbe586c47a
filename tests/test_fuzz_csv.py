"""CSV files from a grammar, fed to the commands that read them: ``pkm map
--poses``, ``pkm compensate --poses`` and ``pkm fit --measurements``.

Headers are made of the columns the command knows, near-misses of them
(another case, a letter more or less, a map column misspelled), spaces and
quotes around names, a byte-order mark; cells of numbers (some of them
poses the Delta reaches), numbers with spaces or units (``1mm``), garbage,
empty cells, quotes, line breaks inside quotes, non-finite numbers; rows of
the header's length or one cell more or less, blank lines, CRLF, now and
then a byte that is not UTF-8 or a NUL. The promises, for every file:

* the exit code is 0, 1 (the analysis could not be done) or 2 (invalid
  input), never anything else;
* stderr never holds ``internal error``, ``Traceback`` or a Python
  ``Warning``;
* with exit 2, every line on stderr is located: ``FILE:LINE:COL: ...``.

One process (CliRunner): the numerical kernels compile once. The examples
are derandomized, so that a run in CI is the run on a laptop.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from helpers import ROBOTS, run

DELTA = ROBOTS / "delta.yaml"
STIFF = ROBOTS / "delta-joint-stiffness.yaml"
WRENCH = "0,0,-200,0,0,0"
POSE = ["x", "y", "z", "c1.motor", "c2.motor", "c3.motor"]
#: Per command: the arguments around the CSV, its usual header, and more
#: names it knows.
COMMANDS = {
    "map": (["map", DELTA, "--poses"], ["-o", "out.csv"], ["x", "y", "z"], POSE + ["status", "disp_z", "kt_min"]),
    "compensate": (["compensate", DELTA, "--poses"], ["--wrench", WRENCH, "-o", "out.csv"], ["x", "y", "z"],
                   POSE + ["status", "message", "K_x_x"]),
    "fit": (["fit", STIFF, "--measurements"], ["--params", "K_r"], ["x", "y", "z", "fz", "disp_z"],
            POSE + ["fx", "disp_x", "std_disp_z", "offset_x", "point"]),
}
NUMBERS = ["0", "0.05", "-0.03", "-1.1", "-1.05", "-200", "-1e-4", "1e-6", "0.7", "1e-300", "-0.0"]
GARBAGE = ["", " ", "nan", "inf", "-Infinity", "1e400", "abc", "ok", "tcp", "1_0", "0x10", "١", '""', '"1,2"',
           '"a\nb"', '"0.1"', '"-1.1"', 'x"y', '"open', '"a""b"', "1;2", "\t0.1"]


def near_misses(name: str) -> list[str]:
    """Names a hand-written header gets wrong, and right with spaces or quotes."""
    return [name.upper(), name.capitalize(), f" {name} ", f'"{name}"', f' "{name}" ', name + "_", name[:-1] or "_",
            name[1:] or "_", name.replace("_", ""), f"{name},{name}"]


def header_names(usual: list[str], known: list[str]):
    """The usual header, perhaps with a name changed, added or dropped."""
    any_name = st.sampled_from(known + usual).flatmap(
        lambda n: st.one_of(st.just(n), st.sampled_from(near_misses(n))))

    @st.composite
    def build(draw):
        names = list(usual)
        for _ in range(draw(st.integers(0, 2))):
            op = draw(st.sampled_from(["change", "add", "drop"]))
            k = draw(st.integers(0, len(names)))
            if op == "add":
                names.insert(k, draw(any_name))
            elif names and op == "change":
                names[min(k, len(names) - 1)] = draw(any_name)
            elif len(names) > 1:
                del names[min(k, len(names) - 1)]
        return names

    return build()


# mostly numbers, so that many files are valid and reach the analysis
CELL = st.integers(0, 9).flatmap(lambda i: (
    st.sampled_from(NUMBERS) if i < 5
    else st.floats(-0.2, 0.2).map(repr) if i < 6
    else st.sampled_from(NUMBERS).map(lambda s: f" {s} ") if i < 7
    else st.sampled_from(NUMBERS).map(lambda s: s + st_unit(s)) if i < 8
    else st.sampled_from(GARBAGE) if i < 9
    else st.text(",\"\n\r ;0123456789.eE-+abc\t", max_size=6)))


def st_unit(s: str) -> str:
    """A unit after a number, as a spreadsheet user might write it."""
    return ["mm", " m", "deg", "N"][len(s) % 4]


#: Values of the usual columns that the Delta reaches and fits.
GOOD = {"x": st.floats(-0.1, 0.1), "y": st.floats(-0.1, 0.1), "z": st.floats(-1.2, -1.0),
        "fz": st.sampled_from([-200.0, -100.0]), "disp_z": st.floats(-2e-4, -5e-5)}


def good_cell(name: str):
    """A valid cell of a usual column, as repr or a spreadsheet writes it."""
    return GOOD[name].flatmap(lambda v: st.sampled_from([repr(v), f"{v:.6g}", f" {v:.4f} "]))


@st.composite
def csv_bytes(draw, usual: list[str], known: list[str]) -> bytes:
    """A CSV file of 0-3 rows for a command: one in three clean (the usual
    header, good cells: it reaches the analysis), the others perturbed."""
    clean = draw(st.integers(0, 2)) == 0
    names = list(usual) if clean else draw(header_names(usual, known))
    end = draw(st.sampled_from(["\n", "\r\n"]))
    lines = [", ".join(names) if clean and draw(st.booleans()) else ",".join(names)]
    for _ in range(draw(st.integers(1 if clean else 0, 3))):
        if clean:
            cells = [draw(good_cell(n)) for n in names]
        else:
            width = max(len(names) + draw(st.sampled_from([0] * 8 + [-1, 1])), 1)
            cells = draw(st.lists(CELL, min_size=width, max_size=width))
        lines.append(",".join(cells))
        if draw(st.integers(0, 9)) == 0:
            lines.append(draw(st.sampled_from(["", "  "])))  # a blank line
    text = end.join(lines) + (end if draw(st.booleans()) else "")
    data = (b"\xef\xbb\xbf" if draw(st.booleans()) else b"") + text.encode("utf-8")
    if data and not clean and draw(st.integers(0, 14)) == 0:  # a byte that is not UTF-8, or a NUL
        k = draw(st.integers(0, len(data) - 1))
        data = data[:k] + draw(st.sampled_from([b"\xff", b"\xe9", b"\0"])) + data[k + 1:]
    return data


def check(command: str, data: bytes) -> None:
    """The promises of the module's docstring for ``pkm COMMAND`` on a CSV
    of ``data``."""
    before, after, _, _ = COMMANDS[command]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "in.csv"
        path.write_bytes(data)
        r = run(*before, path, *[str(Path(tmp) / a) if a == "out.csv" else a for a in after])
    event(f"exit {r.exit_code}")
    assert r.exit_code in (0, 1, 2), (r.exit_code, r.stderr)
    for bad in ("internal error", "Traceback", "Warning"):
        assert bad not in r.stderr, r.stderr
    if r.exit_code == 2:
        located = re.compile(re.escape(str(path)) + r":\d+:\d+: ")
        assert r.stderr.strip() and all(located.match(line) for line in r.stderr.splitlines()), r.stderr


def fuzz(examples: int):
    """Settings of a fuzz test of ``examples`` files: reproducible, no
    deadline (a fit of valid readings takes seconds), no example database."""
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# as many files as fit in some 8 s each (the suite's 10-minute budget): a
# map's row costs milliseconds, a target's compensation and a fit a second or more
@fuzz(40)
@given(data=csv_bytes(*COMMANDS["map"][2:]))
def test_fuzz_map_poses(data):
    check("map", data)


@fuzz(12)
@given(data=csv_bytes(*COMMANDS["compensate"][2:]))
def test_fuzz_compensate_poses(data):
    check("compensate", data)


@fuzz(8)
@given(data=csv_bytes(*COMMANDS["fit"][2:]))
def test_fuzz_fit_measurements(data):
    check("fit", data)
