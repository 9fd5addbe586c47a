"""The poses and the clock of ``pkm bench`` (:mod:`pkmcli.studies.bench`)
and of the exact path's timing (:mod:`pkmcli.studies.exact_timing`): a
deterministic grid around the file's configuration, ordered like ``pkm map
--grid`` (the first axis varies slowest), and timing with one BLAS thread
and the garbage collector off, as :mod:`timeit` does."""

from __future__ import annotations

import contextlib
import gc
import math
from typing import Iterator

import numpy as np
from threadpoolctl import threadpool_limits

from pkmcli.engine.batched import PoseKind
from pkmcli.studies.maps import Poses

#: Poses of the batch benchmark.
DEFAULT_POSES = 20000
#: Wrench at the point, N and N·m, world axes (a vertical 200 N load).
DEFAULT_WRENCH = (0.0, 0.0, -200.0, 0.0, 0.0, 0.0)
#: Half-widths of the pose box around the file's configuration: translations
#: and prismatic joints as fractions of the characteristic length; rotations
#: and revolute joints in rad.
TRANSLATION_SPAN = 0.1
PRISMATIC_SPAN = 0.05
ROTATION_SPAN = math.radians(5.0)
@contextlib.contextmanager
def quiet_clock() -> Iterator[None]:
    """One BLAS thread and no garbage collection while timing."""
    enabled = gc.isenabled()
    with threadpool_limits(1, user_api="blas"):
        gc.disable()
        try:
            yield
        finally:
            if enabled:
                gc.enable()


def _axis(centre: float, half: float, count: int) -> np.ndarray:
    return np.array([centre]) if count == 1 else np.linspace(centre - half, centre + half, count)


def _product(axes: list[np.ndarray], n: int) -> np.ndarray:
    """The first ``n`` rows (n, k) of the product of ``axes``, the first
    axis varying slowest (as :func:`pkmcli.studies.maps.grid`)."""
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)[:n]


def per_axis(n: int, k: int) -> int:
    """The smallest count c with c**k ≥ n."""
    c = max(1, math.ceil(n ** (1.0 / k)))
    while c > 1 and (c - 1) ** k >= n:
        c -= 1
    while c**k < n:
        c += 1
    return c


def bench_poses(robot, n: int) -> Poses | None:
    """``n`` poses in a box around the file's configuration: task
    coordinates (±TRANSLATION_SPAN·L, ±ROTATION_SPAN) for a robot with a
    TCP, actuated values (±ROTATION_SPAN, ±PRISMATIC_SPAN·L) otherwise;
    None for a structure without actuated joints."""
    if n < 1:
        raise ValueError("n must be ≥ 1")
    if not robot.actuated:
        return None
    solver = robot.pose_solver
    L = solver.mech.length
    if robot.structure.tcp is not None:
        coords = robot.structure.task_coordinates
        centre = robot.task_values(solver.task_ref)
        halves = [ROTATION_SPAN if c >= 3 else TRANSLATION_SPAN * L for c in coords]
        kind, names = PoseKind.TASK, robot.task_names
    else:
        centre = np.asarray(solver.q_ref, dtype=float)
        halves = [ROTATION_SPAN if robot.is_revolute(j) else PRISMATIC_SPAN * L for j in robot.actuated]
        kind, names = PoseKind.JOINTS, tuple(robot.actuated)
    c = per_axis(n, len(names))
    values = _product([_axis(v, h, c) for v, h in zip(centre, halves)], n)
    return Poses(kind, tuple(names), values)


def spread_index(n: int, m: int) -> np.ndarray:
    """Indices of ``m`` rows evenly spread over ``n`` (all if fewer)."""
    return np.unique(np.linspace(0, n - 1, min(m, n)).round().astype(int))


def spread(poses: Poses | None, m: int) -> Poses | None:
    """``m`` poses evenly spread over ``poses`` (all of them if fewer)."""
    if poses is None:
        return None
    return Poses(poses.kind, poses.names, poses.values[spread_index(len(poses), m)])
