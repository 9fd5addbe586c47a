"""Parquet maps and datasets through the real CLI (real processes, real
files): a finished file knows its run, memory does not grow with the
number of poses, a killed Parquet map and a killed dataset map resume to
the rows of an uninterrupted run, and a dataset written by a Dask
LocalCluster reads back (pyarrow.dataset, dask.dataframe) as the serial
CSV map. Every reference is an uninterrupted run of the same map."""

from __future__ import annotations

import csv
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import ROBOTS, error_line, snapshot

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
ds = pytest.importorskip("pyarrow.dataset")

DELTA = ROBOTS / "delta.yaml"
WRENCH = "0,0,-200,0,0,0"  # the paper's experiment load (Section V)
PKM = [sys.executable, "-m", "pkmcli"]
# 3362 poses: four chunks of 1024 rows, four parts
BIG = ["--grid", "x=-0.25:0.25:41", "--grid", "y=-0.25:0.25:41", "--grid", "z=-1.15:-1.05:2"]
BIG_ROWS = 3362
BIG_MAP = PKM + ["map", str(DELTA), *BIG, "--wrench", WRENCH]
TEXT = ("status", "message")


def run(cmd, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=300, **kw)


def bits(columns: dict) -> dict:
    """Columns as comparable cells: a float by its 64 bits (None for a null
    or NaN: a CSV's empty cell), text as text (None as empty)."""
    out = {}
    for name, values in columns.items():
        if name in TEXT:
            out[name] = ["" if _missing(v) else str(v) for v in values]
        else:
            a = np.asarray([np.nan if v is None else v for v in values], dtype=np.float64)
            out[name] = [None if v != v else int(b) for v, b in zip(a, a.view(np.uint64))]
    return out


def _missing(v) -> bool:
    try:
        return v is None or bool(v != v)
    except TypeError:  # pandas' NA
        return True


def table_bits(table) -> dict:
    return bits({name: table.column(name).to_pylist() for name in table.column_names})


def csv_bits(path: Path) -> dict:
    """A CSV map's cells: floats as written (repr, which round-trips)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return bits({name: [(cell if name in TEXT else (float(cell) if cell else None)) for cell in col]
                 for name, col in zip(header, zip(*body))})


def assert_same_rows(got: dict, want: dict) -> None:
    assert list(got) == list(want), "columns"
    for name in want:
        assert len(got[name]) == len(want[name]), name
        bad = [i for i, (g, w) in enumerate(zip(got[name], want[name])) if g != w]
        assert not bad, f"{name}: {len(bad)} cells differ, first at row {bad[0] + 1}"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The BIG map uninterrupted, as a Parquet file and as a CSV (serial),
    and the time from its first part to its end (s)."""
    folder = tmp_path_factory.mktemp("reference")
    out = folder / "full.parquet"
    proc = subprocess.Popen(BIG_MAP + ["-o", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    parts = folder / ".full.parquet.parts"
    while not (parts.is_dir() and any(p.name.startswith("part-") for p in parts.iterdir())):
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.005)
    first = time.monotonic()
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    span = time.monotonic() - first
    text = folder / "full.csv"
    r = run(BIG_MAP + ["-o", text])
    assert r.returncode == 0, r.stderr
    table = pq.read_table(out)
    assert table.num_rows == BIG_ROWS
    assert_same_rows(table_bits(table), csv_bits(text))  # one map, two layouts
    return {"parquet": out, "csv": text, "table": table, "span": span}


def test_a_finished_parquet_map_is_not_resumed_under_other_poses(tmp_path):
    """A completed 1,500-pose Parquet map resumed under a 3,000-pose --poses
    file (its first 1,500 poses the same): refused, exit 2, the file as it
    was (the code before today wrote 3,476 rows: the 1,500, then the poses
    from 1,025 on). The same run's --resume has nothing to do."""
    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.uniform(-0.2, 0.2, 3000), rng.uniform(-0.2, 0.2, 3000),
                             rng.uniform(-1.15, -1.05, 3000)])
    files = {}
    for n in (1500, 3000):
        files[n] = tmp_path / f"p{n}.csv"
        files[n].write_text("x,y,z\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in poses[:n]))
    work = tmp_path / "out"
    work.mkdir()
    out = work / "m.parquet"
    r = run(PKM + ["map", DELTA, "--poses", files[1500], "--wrench", WRENCH, "-o", out])
    assert r.returncode == 0, r.stderr
    before = snapshot(work)
    r = run(PKM + ["map", DELTA, "--poses", files[3000], "--wrench", WRENCH, "-o", out, "--resume"])
    assert r.returncode == 2, r.stderr
    line = error_line(r.stderr)
    assert "was written by another run" in line and "other poses (1500 there, 3000 now" in line, line
    assert snapshot(work) == before and pq.read_metadata(out).num_rows == 1500
    r = run(PKM + ["map", DELTA, "--poses", files[1500], "--wrench", WRENCH, "-o", out, "--resume"])
    assert r.returncode == 0, r.stderr
    assert "1500 rows (1500 from an earlier run)" in r.stderr
    assert snapshot(work) == before


# -- memory -----------------------------------------------------------------------------------

def _peak_rss(cmd) -> tuple[float, float, float]:
    """Run ``cmd``: (peak RSS of its main process, by polling its VmHWM;
    peak RSS of any process of it, by wait4's rusage; wall time), MB."""
    start = time.monotonic()
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    hwm = 0
    while True:
        try:
            with open(f"/proc/{proc.pid}/status") as f:
                for line in f:
                    if line.startswith("VmHWM:"):
                        hwm = max(hwm, int(line.split()[1]))
        except (FileNotFoundError, ProcessLookupError):
            pass
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        time.sleep(0.01)
    proc.returncode = os.waitstatus_to_exitcode(status)
    assert proc.returncode == 0, f"exit {proc.returncode}"
    return hwm / 1024, usage.ru_maxrss / 1024, time.monotonic() - start


#: Bound on the growth of a Parquet map's peak memory from N to 10·N poses
#: (issue 24). The poses of 200,000 are 4.8 MB (three doubles each), held
#: twice at most (grid, run record); the rest is one chunk's rows (1,024)
#: at a time. The code before today held every row, 4.6 kB each: 830 MB
#: more for the 180,000 more poses.
GROWTH_BOUND_MB = 60.0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads VmHWM from /proc, wait4's rusage")
def test_peak_memory_of_a_parquet_map_does_not_grow_with_its_poses(tmp_path):
    """20,000 and 200,000 Delta poses (--workers 2; 300,000 take some 40 s
    here, too long for this suite): the peak RSS of the map's own process,
    and of its largest process, grow by less than GROWTH_BOUND_MB."""
    peaks = {}
    for n, z in ((20_000, 2), (200_000, 20)):
        out = tmp_path / f"m{n}.parquet"
        cmd = PKM + ["map", DELTA, "--grid", "x=-0.25:0.25:100", "--grid", "y=-0.25:0.25:100",
                     "--grid", f"z=-1.15:-1.05:{z}", "--workers", "2", "-o", out]
        peaks[n] = _peak_rss(cmd)
        assert pq.read_metadata(out).num_rows == n
        out.unlink()
    (main_small, any_small, t_small), (main_big, any_big, t_big) = peaks[20_000], peaks[200_000]
    report = (f"main {main_small:.0f} -> {main_big:.0f} MB, largest {any_small:.0f} -> {any_big:.0f} MB, "
              f"{t_small:.1f} s and {t_big:.1f} s")
    print(report)
    assert main_big - main_small < GROWTH_BOUND_MB, report
    assert any_big - any_small < GROWTH_BOUND_MB, report


# -- killed maps ------------------------------------------------------------------------------

def _kill_after_first_part(cmd, parts: Path, span: float, done) -> tuple[bool, float]:
    """Start ``cmd``, SIGKILL it at a random moment (within ``span`` s) after
    its first part appears in ``parts``; whether it was killed before
    ``done()``."""
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (parts.is_dir() and any(p.name.startswith("part-") for p in parts.iterdir())):
        assert proc.poll() is None, proc.stderr.read()
        assert time.time() < deadline, "no part in time"
        time.sleep(0.002)
    delay = random.uniform(0, span)
    time.sleep(delay)
    proc.kill()
    proc.wait()
    return not done(), delay


def test_a_killed_parquet_map_resumes_to_the_rows_of_an_uninterrupted_run(tmp_path, reference):
    """SIGKILL of a serial Parquet map at a random moment after its first
    part (while parts are written or merged); another run's --resume is
    refused and changes nothing; this run's --resume gives the
    uninterrupted run's table: same columns, rows, order and bits, one row
    group per chunk, the run's record in its metadata."""
    out = tmp_path / "m.parquet"
    for attempt in range(3):
        killed, delay = _kill_after_first_part(BIG_MAP + ["-o", out], tmp_path / ".m.parquet.parts",
                                               reference["span"], out.exists)
        if killed:
            break
        out.unlink()
    assert killed, "the map finished before each kill"
    before = snapshot(tmp_path)
    r = run(PKM + ["map", DELTA, *BIG, "-o", out, "--resume"])  # no wrench: another run
    assert r.returncode == 2 and "was written by another run" in error_line(r.stderr), r.stderr
    assert snapshot(tmp_path) == before
    r = run(BIG_MAP + ["-o", out, "--resume"])
    assert r.returncode == 0, (delay, r.stderr)
    table = pq.read_table(out)
    assert table.schema == reference["table"].schema
    assert_same_rows(table_bits(table), table_bits(reference["table"]))
    meta = pq.read_metadata(out)
    from pkmcli.io.map_output import ROW_GROUP_CHUNKS

    assert meta.num_row_groups == -(-4 // ROW_GROUP_CHUNKS)  # 4 chunks, ROW_GROUP_CHUNKS to a row group
    assert meta.metadata[b"pkmcli.run"] == pq.read_metadata(reference["parquet"]).metadata[b"pkmcli.run"]
    assert not (tmp_path / ".m.parquet.parts").exists()


def test_a_map_killed_while_merging_its_parts_leaves_no_temporary_file(tmp_path, reference):
    """SIGKILL while the parts become OUT.parquet (its temporary file has
    appeared): --resume merges again and leaves the folder as an
    uninterrupted run does, OUT.parquet and its lock, not the killed
    merge's temporary file (as large as the map)."""
    out = tmp_path / "m.parquet"
    for attempt in range(3):
        proc = subprocess.Popen([str(c) for c in BIG_MAP + ["-o", out]], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        while proc.poll() is None and not any(p.name.endswith(".tmp") and p.name.startswith(".m.parquet.")
                                              for p in tmp_path.iterdir()):
            time.sleep(0.001)
        proc.kill()
        proc.wait()
        if not out.exists():
            break
        out.unlink()
    assert not out.exists(), "the merge was never caught"
    r = run(BIG_MAP + ["-o", out, "--resume"])
    assert r.returncode == 0, r.stderr
    assert_same_rows(table_bits(pq.read_table(out)), table_bits(reference["table"]))
    assert sorted(p.name for p in tmp_path.iterdir()) == [".m.parquet.lock", "m.parquet"]


def test_a_killed_dataset_map_resumes_to_the_rows_of_an_uninterrupted_run(tmp_path, reference):
    """SIGKILL of a `--workers 2` dataset map (the workers write the parts)
    at a random moment after its first part; another run's --resume is
    refused; this run's --resume gives a dataset whose table (read by
    pyarrow.dataset) is the uninterrupted run's, and a folder of its parts
    and its manifest only."""
    out = tmp_path / "d"
    cmd = BIG_MAP + ["--workers", "2", "-o", f"{out}/"]
    # two workers write the first two parts together: half the chunks are
    # done when the first part appears, and the rest take a fraction of the
    # serial span (a window of span/2 missed three times in a row, now and then)
    for attempt in range(5):
        killed, delay = _kill_after_first_part(cmd, out, reference["span"] / 8,
                                               lambda: b'"complete"' in (out / "_pkm_run.json").read_bytes())
        if killed:
            break
    assert killed, "the map finished before each kill"
    before = snapshot(tmp_path)
    r = run(PKM + ["map", DELTA, *BIG, "--workers", "2", "-o", f"{out}/", "--resume"])  # no wrench
    assert r.returncode == 2 and "was written by another run" in error_line(r.stderr), r.stderr
    assert snapshot(tmp_path) == before
    r = run(cmd + ["--resume"])
    assert r.returncode == 0, (delay, r.stderr)
    table = ds.dataset(out, format="parquet").to_table()
    assert_same_rows(table_bits(table), table_bits(reference["table"]))
    names = sorted(p.name for p in out.iterdir())
    assert names == [".pkm.lock", "_pkm_run.json"] + [f"part-{c:06d}.parquet" for c in range(4)], \
        f"killed {delay:.2f} s after the first part: {names}"


def test_a_dataset_from_a_dask_local_cluster_reads_back_as_the_serial_csv_map(tmp_path, reference):
    """A dataset written by the two workers of a real Dask LocalCluster
    reads back, with pyarrow.dataset and with dask.dataframe, as the serial
    CSV map of the same poses: the same columns, rows in order, floats bit
    for bit (the CSV's repr round-trips), its empty cells nulls (NaN)."""
    distributed = pytest.importorskip("dask.distributed")
    dd = pytest.importorskip("dask.dataframe")
    out = tmp_path / "d"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        r = run(BIG_MAP + ["--scheduler", cluster.scheduler_address, "-o", f"{out}/"])
    assert r.returncode == 0, r.stderr
    want = csv_bits(reference["csv"])
    assert_same_rows(table_bits(ds.dataset(out, format="parquet").to_table()), want)
    frame = dd.read_parquet(str(out)).compute()
    assert len(frame) == BIG_ROWS
    assert_same_rows(bits({name: frame[name].tolist() for name in frame.columns}), want)
