"""Workspace maps through the real CLI: rows equal single solves, serial =
local processes = a Dask LocalCluster, a killed run resumes to the same
file, failures are rows with a reason."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import ROBOTS, run, solve_json

DELTA = ROBOTS / "delta.yaml"
WRENCH = "0,0,-200,0,0,0"  # the paper's experiment load (Section V)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


#: Maps are solved in batches by the compiled robot, single solves by the
#: plain Lagrange path; issue 6 requires them equal to 1e-10.
BATCH_RTOL = 1e-10


def test_map_rows_equal_single_solves(tmp_path):
    out = tmp_path / "m.csv"
    r = run("map", DELTA, "--grid", "x=-0.2:0.2:2", "--grid", "y=-0.1:0.1:2", "--grid", "z=-1.2:-1.0:2",
            "--wrench", WRENCH, "--matrix", "-o", out)
    assert r.exit_code == 0, r.output
    rows = read_csv(out)
    assert len(rows) == 8
    for row in rows:
        tcp = ",".join(row[c] for c in ("x", "y", "z"))
        single = solve_json(DELTA, "--tcp", tcp, "--wrench", WRENCH)
        d = [float(row[c]) for c in ("disp_x", "disp_y", "disp_z", "rot_x", "rot_y", "rot_z")]
        np.testing.assert_allclose(d, single["displacement"], rtol=BATCH_RTOL, atol=BATCH_RTOL * np.abs(d).max())
        K = np.array(single["stiffness"])
        names = ["x", "y", "z", "rx", "ry", "rz"]
        for i in range(6):
            for j in range(i, 6):
                assert float(row[f"K_{names[i]}_{names[j]}"]) == pytest.approx(
                    K[i, j], rel=BATCH_RTOL, abs=BATCH_RTOL * np.sqrt(abs(K[i, i] * K[j, j])))
        q = [float(row[c]) for c in ("c1.motor", "c2.motor", "c3.motor")]
        np.testing.assert_allclose(q, single["pose"]["q"], atol=BATCH_RTOL)
        # indices from their definitions
        C = np.array(single["compliance"])
        assert float(row["kt_min"]) == pytest.approx(np.linalg.eigvalsh(K[:3, :3])[0], rel=BATCH_RTOL)
        assert float(row["ct_max"]) == pytest.approx(np.linalg.eigvalsh(C[:3, :3])[-1], rel=BATCH_RTOL)
        assert float(row["k_z"]) == pytest.approx(1 / C[2, 2], rel=BATCH_RTOL)
        assert row["status"] == "ok"


def test_line_and_pose_file_inputs_and_jsonl(tmp_path):
    out = tmp_path / "line.jsonl"
    r = run("map", DELTA, "--line", "-0.2,0.2,-1.1", "0.2,-0.2,-1.1", "--count", "5", "--wrench", WRENCH, "-o", out)
    assert r.exit_code == 0, r.output
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [row["x"] for row in rows] == pytest.approx([-0.2, -0.1, 0.0, 0.1, 0.2])
    # the actuated values of that map, fed back as poses (forward kinematics)
    poses = tmp_path / "poses.csv"
    with open(poses, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["c1.motor", "c2.motor", "c3.motor"])
        for row in rows:
            w.writerow([repr(row[c]) for c in ("c1.motor", "c2.motor", "c3.motor")])
    out2 = tmp_path / "fk.csv"
    r = run("map", DELTA, "--poses", poses, "--wrench", WRENCH, "-o", out2)
    assert r.exit_code == 0, r.output
    back = read_csv(out2)
    np.testing.assert_allclose([float(b["x"]) for b in back], [row["x"] for row in rows], atol=1e-9)
    np.testing.assert_allclose([float(b["disp_z"]) for b in back], [row["disp_z"] for row in rows], rtol=1e-8)


def test_parquet_output(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "m.parquet"
    r = run("map", DELTA, "--grid", "x=0:0.1:2", "--grid", "y=0", "--grid", "z=-1.1", "-o", out)
    assert r.exit_code == 0, r.output
    table = pq.read_table(out)
    assert table.num_rows == 2 and "kt_min" in table.column_names
    assert not (tmp_path / "m.parquet.partial.jsonl").exists()


def test_failed_poses_are_rows_with_a_reason_and_exit_1(tmp_path):
    out = tmp_path / "m.csv"
    r = run("map", DELTA, "--grid", "x=0", "--grid", "y=0", "--grid", "z=-1.0:-3.0:3", "-o", out)
    assert r.exit_code == 1
    rows = read_csv(out)
    assert [row["status"] for row in rows] == ["ok", "unreachable", "unreachable"]
    assert "unreachable" in rows[1]["message"]
    assert "2 of 3 poses failed: 2 unreachable" in r.stderr


def test_bad_grid_is_a_usage_error(tmp_path):
    for args in (["--grid", "q=0:1:3"], ["--grid", "x=0:1"], ["--line", "0,0,-1", "0,0,-1.2"]):
        r = run("map", DELTA, *args, "-o", tmp_path / "m.csv")
        assert r.exit_code == 2, (args, r.output)


def test_bad_pose_file_cell_is_located(tmp_path):
    """A pose file's bad cell is an input error with its line (blank lines
    counted, and skipped) and column; a short row's missing cell too (at
    the row's end: FILE:LINE:COL: column: message)."""
    poses = tmp_path / "p.csv"
    for text, where in (("x,y,z\n0,0,-1.1\n\n0.1,oops,-1.1\n", ":4:5: y: 'oops' is not a number"),
                        ("z,x,y\n-1.1,0,0\n-1.1,0.1\n", ":3:9: y: missing cell")):
        poses.write_text(text)
        r = run("map", DELTA, "--poses", poses, "-o", tmp_path / "m.csv")
        assert r.exit_code == 2, r.output
        assert f"{poses}{where}" in r.stderr and "Traceback" not in r.stderr


GRID = ["--grid", "x=-0.2:0.2:5", "--grid", "y=-0.2:0.2:5", "--grid", "z=-1.15:-1.05:3"]  # 75 poses
# 3362 poses: four chunks of the map (CHUNK = 1024 rows), so that workers
# share the work and a run can be killed between two chunks
BIG = ["--grid", "x=-0.25:0.25:41", "--grid", "y=-0.25:0.25:41", "--grid", "z=-1.15:-1.05:2"]


def test_serial_workers_and_dask_give_identical_files(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    serial, workers, dask_out = tmp_path / "s.csv", tmp_path / "w.csv", tmp_path / "d.csv"
    assert run("map", DELTA, *BIG, "--wrench", WRENCH, "-o", serial).exit_code == 0
    assert run("map", DELTA, *BIG, "--wrench", WRENCH, "--workers", "2", "-o", workers).exit_code == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        r = run("map", DELTA, *BIG, "--wrench", WRENCH, "--scheduler", cluster.scheduler_address, "-o", dask_out)
        assert r.exit_code == 0, r.output
    assert serial.read_bytes() == workers.read_bytes()
    assert serial.read_bytes() == dask_out.read_bytes()


def test_killed_run_resumes_to_the_same_file(tmp_path):
    full, killed = tmp_path / "full.csv", tmp_path / "killed.csv"
    args = [sys.executable, "-m", "pkmcli", "map", str(DELTA), *BIG, "--wrench", WRENCH]
    subprocess.run(args + ["-o", str(full)], check=True, capture_output=True, timeout=300)
    proc = subprocess.Popen(args + ["-o", str(killed)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rng = np.random.default_rng()
    target = int(rng.integers(1, 2500))  # kill after a random row (chunks are written whole)
    deadline = time.time() + 120
    while time.time() < deadline:
        if killed.exists() and killed.read_text().count("\n") > target:
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = killed.read_text().count("\n")
    assert n_before < full.read_text().count("\n"), "the run finished before it was killed"
    r = subprocess.run(args + ["-o", str(killed), "--resume"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert killed.read_bytes() == full.read_bytes(), f"killed after {n_before} lines"


def test_csv_rows_are_the_csv_modules_rows():
    """Map rows are formatted without the csv module: by Python when the
    columns are lists, by the compiled writer when they are float arrays (a
    map's); either way the text is the csv module's, byte for byte (floats
    by repr, empty for None and non-finite values, quoted messages)."""
    import csv
    import io

    from pkmcli.io.tables import format_rows

    floats = [0.1, -2.5e-300, 1e300, float("nan"), float("inf"), None, 3.0, -0.0, 1e-5, 1e16, 123.456]
    for message in ("", "plain words", 'a, "quoted"\nline', "-dash, comma", "a\rb", "ünïcode ≥ 1e-3"):
        table = {"x": floats, "status": ["ok"] * len(floats), "message": [message] * len(floats),
                 "y": [-v if isinstance(v, float) else v for v in floats]}
        expected = io.StringIO()
        cells = [["" if v is None or (isinstance(v, float) and v - v != 0.0) else repr(v) if isinstance(v, float) else str(v)
                  for v in table[c]] for c in table]
        csv.writer(expected, lineterminator="\n").writerows(zip(*cells))
        assert format_rows("csv", list(table), table) == expected.getvalue()
        arrays = {c: np.array([np.nan if v is None else v for v in col]) if c in "xy" else col for c, col in table.items()}
        assert format_rows("csv", list(arrays), arrays) == expected.getvalue()
        assert format_rows("jsonl", list(arrays), arrays) == format_rows("jsonl", list(table), table)
    # one column, and arrays that are not float64: as the lists of their values
    single = io.StringIO()
    csv.writer(single, lineterminator="\n").writerows([[""], ["0.1"], ["-0.0"]])
    assert format_rows("csv", ["x"], {"x": np.array([np.nan, 0.1, -0.0])}) == single.getvalue() == '""\n0.1\n-0.0\n'
    ints = {"n": np.array([1, 2]), "x": np.array([0.5, 1.0])}
    assert format_rows("csv", ["n", "x"], ints) == "1,0.5\n2,1.0\n"


def _plain_glibc_heap() -> bool:
    """glibc's malloc with small pages: no tunables, transparent huge pages
    not on for every mapping (they would hide the faults counted below)."""
    if not sys.platform.startswith("linux") or os.confstr("CS_GNU_LIBC_VERSION") is None:
        return False
    if os.environ.get("GLIBC_TUNABLES") or any(k.startswith("MALLOC_") for k in os.environ):
        return False
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as f:
            return "[always]" not in f.read()
    except OSError:
        return True


@pytest.mark.skipif(not _plain_glibc_heap(), reason="glibc's mallopt, with small pages")
def test_batch_commands_keep_freed_memory_for_the_next_batch():
    """After ``keep_heap`` (called by ``pkm map`` and ``pkm bench``) the
    memory of one batch's arrays, freed, serves the next batch instead of
    being returned to the system and faulted in again (each fault is dear
    on a virtual machine): a batch of twenty 2 MiB arrays faults its
    10,240 pages of 4 KiB in each time without it, none after the first
    with it."""
    code = (
        "import resource, sys, numpy as np\n"
        "if sys.argv[1] == 'keep':\n"
        "    from pkmcli.cli.options import keep_heap; keep_heap()\n"
        "def faults():\n"
        "    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt\n"
        "out = []\n"
        "for batch in range(4):\n"
        "    before = faults()\n"
        "    arrays = [np.ones(1 << 18) for _ in range(20)]\n"
        "    del arrays\n"
        "    out.append(faults() - before)\n"
        "print(*out)\n"
    )

    def later_faults(mode):
        out = subprocess.run([sys.executable, "-c", code, mode], capture_output=True, text=True, check=True).stdout
        return [int(x) for x in out.split()][1:]

    assert min(later_faults("plain")) > 5000
    assert max(later_faults("keep")) < 100


_BLAS_SCRIPT = """
import json, multiprocessing, os, sys
import numpy as np, scipy.linalg  # both OpenBLAS libraries loaded in the caller
from threadpoolctl import threadpool_info
import pkmcli.studies.batch as batch
from pkmcli.studies import maps
from pkmcli.robot import load

def blas():
    return sorted((lib["filepath"], lib["num_threads"]) for lib in threadpool_info() if lib["user_api"] == "blas")

run_local = batch._run_local

def counted(chunk):  # in the worker: its threads and BLAS after the chunk
    rows = run_local(chunk)
    with open(os.path.join(sys.argv[2], str(chunk * batch.CHUNK)), "w") as f:
        json.dump({"pid": os.getpid(), "threads": len(os.listdir("/proc/self/task")),
                   "blas": [n for _, n in blas()]}, f)
    return rows

batch._run_local = counted  # a worker started afresh runs this module too

if __name__ == "__main__":
    multiprocessing.set_start_method(sys.argv[3])
    before = blas()
    robot = load(sys.argv[1])
    poses = maps.grid(robot, [("x", np.linspace(-0.1, 0.1, 40)), ("y", np.linspace(-0.1, 0.1, 102)),
                              ("z", np.array([-1.1]))])
    batch.run_map(robot, poses, os.path.join(os.path.dirname(sys.argv[2]), "map.csv"), workers=2)
    print(json.dumps([before == blas(), len(before)]))
"""


@pytest.mark.parametrize("method", ["fork", "forkserver"])
def test_local_workers_run_with_one_blas_thread(tmp_path, method):
    """Local workers compute with one BLAS thread; a forked one never
    starts OpenBLAS's pool (changing the thread count in a forked child
    starts it anew, and its threads spin for about 0.1 s, which made each
    worker's first chunk twice as slow); one started by the forkserver sets
    its own, by its second chunk at the latest (SciPy's library is loaded
    in its first). Run from the Python API, where the caller's BLAS keeps
    its default pool, which is restored after the map."""
    script = tmp_path / "blas.py"
    script.write_text(_BLAS_SCRIPT)
    out = tmp_path / "chunks"
    out.mkdir()
    repo = str(Path(__file__).resolve().parent.parent)  # this checkout's pkmcli, not an installed one
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([repo, os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, str(script), str(DELTA), str(out), method],
                       capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    restored, libraries = json.loads(r.stdout)
    assert restored, "the caller's BLAS threads are restored after the map"
    chunks = {int(f.name): json.loads(f.read_text()) for f in out.iterdir()}
    assert sorted(chunks) == [0, 1024, 2048, 3072]  # 4,080 poses
    first = {}
    for start in sorted(chunks):
        first.setdefault(chunks[start]["pid"], start)
    for start, c in chunks.items():
        assert len(c["blas"]) == libraries
        if method == "fork":
            assert c["threads"] == 1 and set(c["blas"]) == {1}, (start, c)
        elif start != first[c["pid"]]:
            assert set(c["blas"]) == {1}, (start, c)


def test_compile_notice_only_while_the_kernels_are_not_cached(tmp_path):
    """``pkm map`` says it compiles the kernels exactly when numba's cache
    lacks the ones that its poses and its output need: the first
    task-coordinate map, the first CSV and the first joint-space map on an
    empty cache, not the runs after them."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    joints = tmp_path / "q.csv"
    joints.write_text("c1.motor,c2.motor,c3.motor\n0.3,0.6,0.9\n")
    notice = "compiling the numerical kernels"

    def stderr(*args, out="m.csv"):
        r = subprocess.run([sys.executable, "-m", "pkmcli", "map", str(DELTA), *args, "-o", str(tmp_path / out)],
                           env=env, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        return r.stderr

    task = ["--grid", "x=0:0:1"]  # one pose: the warm-up still loads every kernel a map uses
    assert notice in stderr(*task, out="m.jsonl")
    assert notice not in stderr(*task, out="m.jsonl")
    assert notice in stderr(*task)  # the CSV writer
    assert notice not in stderr(*task)
    assert notice in stderr("--poses", str(joints))
    assert notice not in stderr("--poses", str(joints))
    assert notice not in stderr(*task)
