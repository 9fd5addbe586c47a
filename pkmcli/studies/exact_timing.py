"""Timing of the exact per-pose path: one pose solved from the file's
configuration by the exact pose solver (:class:`~pkmcli.model.posing.PoseSolver`),
then the node graph, the condensation and the deflection by the exact
Lagrange solve, all in this process -- what ``Robot.solve(..., exact=True)``
does, and what the paper times per pose.

Every pose starts from the file's configuration (no continuation from a
neighbour), so that each one costs what a lone pose costs. Nothing is
printed and no timing is asserted: the caller reports.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from pkmcli.engine.batched import PoseKind
from pkmcli.studies.bench_poses import DEFAULT_POSES, DEFAULT_WRENCH, bench_poses, quiet_clock, spread

#: Poses of :func:`median_exact_ms`, spread over the benchmark's grid.
EXACT_POSES = 50
#: Solves before the clock starts (imports, caches of the first pose).
WARMUP = 2


def time_exact(robot, values: np.ndarray | None, kind, wrench: Sequence[float] | np.ndarray | None = None,
               point: str | None = None) -> np.ndarray:
    """ms of the exact path at each pose of ``values`` (P, k) SI, of
    ``kind`` (:class:`~pkmcli.engine.batched.PoseKind`: task
    coordinates or actuated values); ``values`` None for a structure
    without actuated joints (its one pose, timed 5 times). The deflection
    is under ``wrench`` (6,) at ``point`` (the file's loads when None)."""
    if values is None:
        calls: list[dict[str, np.ndarray]] = [{}] * 5
    else:
        key = "tcp" if kind is PoseKind.TASK else "q"
        calls = [{key: v} for v in np.asarray(values, dtype=float)]

    def one(call):
        return robot.solve(point=point, wrench=wrench, exact=True, **call)

    for call in calls[:WARMUP]:
        one(call)
    ms = np.empty(len(calls))
    with quiet_clock():
        for i, call in enumerate(calls):
            t0 = time.perf_counter()
            one(call)
            ms[i] = 1e3 * (time.perf_counter() - t0)
    return ms


def median_exact_ms(robot, count: int = EXACT_POSES, wrench: Sequence[float] | None = None,
                    point: str | None = None) -> float:
    """Median ms per pose of the exact path over ``count`` poses spread over
    the grid of ``pkm bench`` (:func:`~pkmcli.studies.bench_poses.bench_poses`)."""
    poses = spread(bench_poses(robot, DEFAULT_POSES), count)
    w = DEFAULT_WRENCH if wrench is None else wrench
    if poses is None:
        return float(np.median(time_exact(robot, None, None, w, point)))
    return float(np.median(time_exact(robot, poses.values, poses.kind, w, point)))
