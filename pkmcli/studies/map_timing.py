"""``pkm map`` itself, timed end to end as a user runs it: in a fresh
Python process, start-up, forking and CSV writing included (``pkm bench
--map``)."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path


def cpus() -> int:
    """The CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@dataclass(frozen=True)
class MapTiming:
    """``pkm map`` over ``poses`` poses with ``workers`` workers: ``seconds``
    of wall time, start-up, forking and CSV writing included; None with the
    ``reason`` when the map could not run."""

    seconds: float | None
    poses: int
    workers: int
    reason: str = ""

    @property
    def poses_per_second(self) -> float | None:
        return None if self.seconds is None else self.poses / self.seconds

    def ratio(self, opensees_ms: float | None) -> float | None:
        """OpenSees' ms per pose over the map's."""
        if self.seconds is None or opensees_ms is None:
            return None
        return opensees_ms * (self.poses / self.seconds) / 1e3


def time_map(file: str, poses, wrench, point: str | None, overrides, workers: int) -> MapTiming:
    """Wall time of ``pkm map FILE --poses P.csv --wrench ... --workers N -o
    OUT.csv`` in a fresh Python process, as a user runs it: ``poses`` (a
    :class:`~pkmcli.studies.maps.Poses`, written exactly) in a temporary
    directory, the same ``point`` and ``--set`` overrides."""
    if poses is None:
        return MapTiming(None, 0, workers, "a structure without actuated joints has no poses to map")
    with tempfile.TemporaryDirectory(prefix="pkm-bench-") as tmp:
        given = Path(tmp) / "poses.csv"
        given.write_text(",".join(poses.names) + "\n"
                         + "".join(",".join(map(repr, row)) + "\n" for row in poses.values.tolist()))
        args = [sys.executable, "-m", "pkmcli", "map", str(file), "--poses", str(given),
                "--wrench", ",".join(map(repr, wrench)), "--workers", str(workers), "-o", str(Path(tmp) / "map.csv")]
        if point is not None:
            args += ["--point", point]
        for o in overrides:
            args += ["--set", o.text]
        t0 = time.perf_counter()
        r = subprocess.run(args, capture_output=True, text=True)
        seconds = time.perf_counter() - t0
    if r.returncode not in (0, 1):  # 1: some poses failed, their rows are written too
        last = (r.stderr.strip().splitlines() or [f"exit {r.returncode}"])[-1]
        return MapTiming(None, len(poses), workers, f"pkm map failed: {last}")
    return MapTiming(seconds, len(poses), workers)
