"""Batches of solved poses, as the batched pose solver
(:mod:`pkmcli.engine.poses`) returns them and takes them back as starts."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pkmcli.model.kinematics import State


@dataclass(frozen=True)
class Evaluation:
    """Newton evaluations as warm starts (what ``BatchPoseSolver._warm``
    and the kernel read): rows of placements ``R``, ``t`` (the ground
    appended or not), scaled Jacobians and residuals (the closures first),
    actuated values ``q`` (forward kinematics only, else None); pose i
    starts from row ``index[i]`` (row i if None), so that a start is
    picked without copying it."""

    R: np.ndarray
    t: np.ndarray
    jacobian: np.ndarray
    closure: np.ndarray
    q: np.ndarray | None = None
    index: np.ndarray | None = None

    def rows(self) -> np.ndarray:
        return np.arange(len(self.jacobian)) if self.index is None else self.index

    def take(self, idx) -> "Evaluation":
        return dataclasses.replace(self, index=self.rows()[idx])

    def gathered(self, nb: int, e: int) -> tuple:
        """R, t without the ground, the Jacobians, the e closure residuals
        and q (or None) of each pose."""
        i = self.rows()
        return self.R[i, :nb], self.t[i, :nb], self.jacobian[i], self.closure[i, :e], \
            None if self.q is None else self.q[i]


@dataclass
class BatchPose:
    """Solved poses of a batch.

    state : joint coordinates. R (P, nb, 3, 3), t (P, nb, 3) : placements.
    q : (P, na) actuated values (rad, m). task : (P, 6) TCP position and
    rotation vector of its body, or None without a TCP. ok : (P,) the pose
    converged, kept its branch and is certainly regular; the other rows
    are to be solved one by one.
    """

    state: State
    R: np.ndarray
    t: np.ndarray
    q: np.ndarray
    task: np.ndarray | None
    ok: np.ndarray
    #: the scaled Jacobian (P, e, n) and closure residuals (P, e_closure) of
    #: the system the poses were solved with (``ik``), for a warm start
    jacobian: np.ndarray | None = None
    closure: np.ndarray | None = None
    ik: bool = True
    #: (P,) kinematic condition (see :func:`pkmcli.engine.certificates.condition`), NaN where
    #: Newton did not converge
    condition: np.ndarray | None = None
    #: (P,) for a pose the continuation stopped short of (unreachable), the
    #: fraction of the way it reached, else NaN; (P, m) the scaled
    #: residuals of its last try (see :meth:`BatchPoseSolver.unreachable <pkmcli.engine.poses.BatchPoseSolver.unreachable>`)
    reached: np.ndarray | None = None
    stop_residual: np.ndarray | None = None

    def evaluation(self) -> Evaluation:
        """Its poses as warm starts (see ``BatchPoseSolver._warm``); only
        for a batch with its Jacobian and closure residuals."""
        assert self.jacobian is not None and self.closure is not None
        return Evaluation(self.R, self.t, self.jacobian, self.closure, None if self.ik else self.q)

    def take(self, index) -> "BatchPose":
        pick = lambda a: None if a is None else a[index]  # noqa: E731
        return BatchPose(self.state.take(index), self.R[index], self.t[index], self.q[index],
                         pick(self.task), self.ok[index], pick(self.jacobian), pick(self.closure), self.ik,
                         pick(self.condition), pick(self.reached), pick(self.stop_residual))

    def empty(self, count: int) -> "BatchPose":
        """A batch of ``count`` unsolved poses shaped like this one."""
        zeros = lambda a: np.zeros((count,) + a.shape[1:])  # noqa: E731
        z = lambda a: None if a is None else zeros(a)  # noqa: E731
        nan = lambda a: None if a is None else np.full((count,) + a.shape[1:], np.nan)  # noqa: E731
        return BatchPose(State(zeros(self.state.theta), zeros(self.state.balls)), zeros(self.R), zeros(self.t),
                         zeros(self.q),
                         z(self.task), np.zeros(count, dtype=bool), z(self.jacobian), z(self.closure), self.ik,
                         nan(self.condition), nan(self.reached), nan(self.stop_residual))

    def put(self, index, other: "BatchPose") -> None:
        self.state.put(index, other.state)
        self.R[index], self.t[index], self.q[index], self.ok[index] = other.R, other.t, other.q, other.ok
        for name in ("task", "jacobian", "closure", "condition", "reached", "stop_residual"):
            mine = getattr(self, name)
            if mine is not None:
                mine[index] = getattr(other, name)
