"""A map larger than memory, measured: ``pkm map`` of N Delta poses (a
grid) to CSV, to Parquet and to a Parquet dataset, each in a fresh process
as a user runs it, with the wall time and the peak memory (VmHWM) of every
process: the map and each of its workers.

    python docs/map_scale.py [--poses 2000000] [--workers 2] [--formats csv,parquet,dataset]

Prints one JSON object per format (and a table at the end). Linux only
(/proc). The results of the runs on the project's 2-core machine are in
docs/performance.md.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DELTA = ROOT / "robots" / "delta.yaml"


def grid(n: int) -> list[str]:
    """A Delta workspace grid of about ``n`` poses: x, y of c values each,
    z of 2c, c³·2 ≥ n."""
    c = 1
    while 2 * c**3 < n:
        c += 1
    return ["--grid", f"x=-0.3:0.3:{c}", "--grid", f"y=-0.3:0.3:{c}", "--grid", f"z=-1.3:-0.9:{2 * c}"]


def _hwm(pid: int) -> int | None:
    """Peak resident memory of process ``pid`` so far (bytes)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(p) for p in f.read().split()]
    except OSError:
        return []


def watch(proc: subprocess.Popen, peaks: dict[int, int], stop: threading.Event) -> None:
    """Record every 50 ms the peak memory of ``proc`` and its descendants
    (VmHWM only grows: the last reading is within 50 ms of the peak)."""
    while not stop.is_set():
        todo = [proc.pid]
        while todo:
            pid = todo.pop()
            m = _hwm(pid)
            if m is not None:
                peaks[pid] = max(peaks.get(pid, 0), m)
            todo += _children(pid)
        time.sleep(0.05)


def run(fmt: str, n: int, workers: int, tmp: Path) -> dict:
    out = tmp / ("ds" if fmt == "dataset" else f"map.{fmt}")
    args = [sys.executable, "-m", "pkmcli", "map", str(DELTA), *grid(n), "--wrench", "0,0,-200,0,0,0",
            "--workers", str(workers), "-o", str(out) + ("/" if fmt == "dataset" else "")]
    peaks: dict[int, int] = {}
    stop = threading.Event()
    t0 = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    watcher = threading.Thread(target=watch, args=(proc, peaks, stop), daemon=True)
    watcher.start()
    stderr = proc.communicate()[1]
    seconds = time.perf_counter() - t0
    stop.set()
    watcher.join()
    if proc.returncode not in (0, 1):
        raise SystemExit(f"pkm map failed ({proc.returncode}): {stderr}")
    rows = int(stderr.strip().splitlines()[-1].split(": ")[1].split()[0]) if "rows" in stderr else None
    size = sum(p.stat().st_size for p in out.rglob("*")) if out.is_dir() else out.stat().st_size
    main = peaks.pop(proc.pid, None)
    return {"format": fmt, "poses": rows, "workers": workers, "seconds": seconds,
            "poses_per_second": None if rows is None else rows / seconds,
            "peak_mb_map": None if main is None else main / 2**20,
            "peak_mb_workers": sorted(round(v / 2**20, 1) for v in peaks.values()),
            "output_mb": size / 2**20}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=2_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--formats", default="csv,parquet,dataset")
    a = ap.parse_args()
    results = []
    with tempfile.TemporaryDirectory(prefix="pkm-scale-", dir=os.environ.get("TMPDIR")) as tmp:
        for fmt in a.formats.split(","):
            r = run(fmt, a.poses, a.workers, Path(tmp))
            print(json.dumps(r), flush=True)
            results.append(r)
            for p in Path(tmp).iterdir():  # the next format starts on an empty disk
                subprocess.run(["rm", "-rf", str(p)], check=True)
    print(f"{'format':8} {'poses':>9} {'s':>7} {'poses/s':>8} {'map MB':>7} {'workers MB':>14} {'file MB':>8}")
    for r in results:
        print(f"{r['format']:8} {r['poses']:>9} {r['seconds']:7.1f} {r['poses_per_second']:8.0f} "
              f"{r['peak_mb_map']:7.0f} {','.join(f'{v:.0f}' for v in r['peak_mb_workers']):>14} "
              f"{r['output_mb']:8.0f}")


if __name__ == "__main__":
    main()
