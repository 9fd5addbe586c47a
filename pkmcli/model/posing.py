"""The pose solver: forward kinematics (actuated values → placements) and
inverse kinematics (task coordinates → placements), by Newton's method on
the closure equations of :mod:`pkmcli.model.mechanism` with a
rank-revealing least-squares step (QR with column pivoting), so that the redundant equations
of hyper-static loops do no harm and idle motions are not excited. Far poses
are reached by continuation from the file's configuration, which keeps its
assembly branch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from pkmcli.errors import AnalysisError, Failure
from pkmcli.fem.frames import exp_rotation, log_jacobian, log_rotation, wrap_angle
from pkmcli.model.compile import Placement
from pkmcli.model.mechanism import Mechanism, Pose, clear_gram, matrix_rank
from pkmcli.model.mechanism import lapack as scipy_lapack
from pkmcli.model.structure import JointType

#: Converged when every scaled residual is below this (≈ 1e-13 m per metre).
TOLERANCE = 1e-13
#: Scaled singular value ratio under which a Jacobian is singular.
SINGULAR_TOL = 1e-7
#: Largest rotation of a body in one continuation step (rad).
MAX_BODY_TURN = 0.3


#: The continuation gives up on a pose when its step falls below this
#: fraction of the way.
MIN_STEP = 1e-3
#: A target more continuation steps away than this is not tried.
MAX_STEPS = 10_000


#: Relative size of the pivots that the least-squares step counts (gelsy's rcond).
STEP_COND = 1e-12


def least_squares(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares solution of ``J x = r`` as LAPACK's
    gelsy computes it (QR with column pivoting, pivots below STEP_COND of
    the largest left out): redundant equations and idle motions do no harm.
    Where J clearly has full rank (:func:`~pkmcli.model.mechanism.clear_gram`),
    gelsy would leave nothing out, and the same solution comes from the
    Cholesky factor of the smaller Gram matrix with one correction step (the
    corrected semi-normal equations, as accurate at these conditions, and
    cheaper)."""
    lapack = scipy_lapack()
    m, n = J.shape
    if m == 0 or n == 0:
        return np.zeros(n)
    G = clear_gram(J, STEP_COND)
    if G is not None:
        L, info = lapack.dpotrf(G, lower=True)
        if info == 0:
            def solve(b):
                return lapack.dpotrs(L, b, lower=True)[0]

            if m >= n:  # full column rank: JᵀJ x = Jᵀ r, corrected once
                x = solve(J.T @ r)
                return x + solve(J.T @ (r - J @ x))
            y = solve(r)  # full row rank: x = Jᵀ y with JJᵀ y = r
            y = y + solve(r - J @ (J.T @ y))
            return J.T @ y
    if (m, n) not in _GELSY_WORK:
        _GELSY_WORK[(m, n)] = int(lapack.dgelsy_lwork(m, n, 1, STEP_COND)[0])
    b = np.zeros(max(m, n))
    b[:m] = r
    x, _, _, info = lapack.dgelsy(J, b, np.zeros((n, 1), dtype=np.int32), STEP_COND, _GELSY_WORK[(m, n)],
                                  False, True)[1:]
    if info < 0:
        raise ValueError(f"illegal value in argument {-info} of gelsy")
    return x[:n]


#: gelsy's workspace per shape of the system.
_GELSY_WORK: dict[tuple[int, int], int] = {}


class PoseError(AnalysisError):
    """An unreachable pose or a singular configuration (exit code 1)."""


def describe_q(q: np.ndarray, actuated) -> str:
    """``q = (15°, 0.2 m)``: actuated values (rad, m) as people read them."""
    return "q = (" + ", ".join(
        f"{np.degrees(v):.6g}°" if je.type is JointType.REVOLUTE else f"{v:.6g} m" for v, je in zip(q, actuated)
    ) + ")"


def describe_task(task: np.ndarray, coordinates) -> str:
    """``the TCP pose (0.1 m, 0 m, -1 m)``: task values (m, rad)."""
    return "the TCP pose (" + ", ".join(
        f"{np.degrees(v):.6g}°" if c >= 3 else f"{v:.6g} m" for v, c in zip(task, coordinates)
    ) + ")"


#: The equations whose residual at the continuation's last try is at least
#: this share of the largest are the ones that fail.
FAILING = 0.1


def unreachable(what: str, reached: float, rs: np.ndarray, names: list[str], length: float) -> PoseError:
    """The error of a pose that continuation stopped short of, at fraction
    ``reached`` of the way, with scaled residuals ``rs`` (one per equation,
    of joint ``names[k]`` or ``"tcp"``) at its last try. At a least-squares
    floor the residual spreads over every equation of the loops that cannot
    close, so the message names all the joints whose closure equations fail
    (:data:`FAILING`) and their chains -- every stretched chain, not one
    joint of one of them; the TCP's equations only when no joint's residual
    is more than round-off next to theirs."""
    rs = np.abs(np.asarray(rs, dtype=float))
    joint = np.array([n != "tcp" for n in names], dtype=bool)
    top_joint = float(rs[joint].max(initial=0.0))
    top_tcp = float(rs[~joint].max(initial=0.0))
    if joint.any() and (top_joint > 1e-3 * top_tcp or joint.all()):
        rows = np.flatnonzero(joint & (rs >= FAILING * top_joint) & (rs > 0.0))
        if rows.size == 0:  # no residual at all (the last try converged): the largest, as it is
            rows = np.flatnonzero(joint)[:1]
        failing = dict.fromkeys(names[k] for k in rows)
        where, top = "the closure equations " + _failing_joints(list(failing)), top_joint
    else:
        where, top = "the TCP's equations fail", top_tcp
    return PoseError(
        f"{what} is unreachable: the pose solver stops at {100 * reached:.1f}% of the way "
        f"from the file's configuration, where {where}; residual up to {top * length:.3g} m",
        Failure.UNREACHABLE,
    )


def _failing_joints(joints: list[str]) -> str:
    """``fail in chain 'c1' (at joints 'c1.a', 'c1.b')``: failing joints by
    chain (the template instance a joint's name starts with); chains that
    fail at the same joints, ``fail alike in chains 'c1', 'c2' (at joints
    a, b of each)``."""
    chains: dict[str, list[str]] = {}
    loose = []
    for name in joints:
        if "." in name:
            chain, local = name.rsplit(".", 1)
            chains.setdefault(chain, []).append(local)
        else:
            loose.append(name)

    def quoted(items) -> str:
        return ", ".join(repr(i) for i in items)

    def plural(n: int, word: str) -> str:
        return word if n == 1 else word + "s"

    parts = []
    if len(chains) > 1 and len({tuple(v) for v in chains.values()}) == 1:
        each = next(iter(chains.values()))
        parts.append(f"alike in chains {quoted(chains)} (at {plural(len(each), 'joint')} {', '.join(each)} of each)")
    else:
        parts += [f"in chain {c!r} (at {plural(len(v), 'joint')} {quoted(c + '.' + j for j in v)})" for c, v in chains.items()]
    if loose:
        parts.append(f"at {plural(len(loose), 'joint')} {quoted(loose)}")
    return "fail " + " and ".join(parts)


@dataclass(frozen=True)
class SolvedPose:
    """A solved pose.

    q : (na,) actuated joint values, rad or m. task : (6,) TCP position (m)
    and rotation vector of its body (rad) relative to the file's
    configuration, or None without a TCP. joints : value of every revolute
    and prismatic joint (rad or m). placements : per moving body.
    """

    pose: Pose
    q: np.ndarray
    task: np.ndarray | None
    joints: dict[str, float]
    placements: dict[str, Placement]
    coordinates: tuple[int, ...] = (0, 1, 2)

    @property
    def task_values(self) -> np.ndarray | None:
        """The task coordinates of the file, in its order (SI)."""
        return None if self.task is None else self.task[list(self.coordinates)]


class PoseSolver:
    """Forward and inverse kinematics of one mechanism."""

    def __init__(self, mech: Mechanism):
        self.mech = mech
        self._last: tuple[Pose, tuple] | None = None
        self.ref = mech.reference()
        self.q_ref = np.array([je.reference for je in mech.actuated])
        self.task_ref = mech.tcp_pose(self.ref)[0] if mech.tcp else None
        self._fk_null_ref = self._fk_free(self.ref)
        self._ik_null_ref = self._ik_free(self.ref) if mech.tcp else 0

    # -- equation systems -----------------------------------------------------------
    def _closure(self, pose: Pose):
        """The closure equations at ``pose``: residuals, Jacobian, which are
        lengths, their joints. The last pose's are kept (shared, never
        modified): Newton's next target and the singularity check start
        where the last solve ended (poses are never changed in place)."""
        if self._last is None or self._last[0] is not pose:
            r, J, what = self.mech.closure(pose)
            self._last = (pose, (r, J, np.array([k for _, k in what], dtype=bool), [n for n, _ in what]))
        return self._last[1]

    def _fk_system(self, q: np.ndarray, previous: np.ndarray | None):
        actuated = self.mech.actuated
        lengths_q = np.array([je.type is JointType.PRISMATIC for je in actuated], dtype=bool)
        names_q = [je.name for je in actuated]

        def system(pose: Pose):
            r, J, lengths, names = self._closure(pose)
            if not actuated:
                return r, J, lengths, names
            v, rows = self.mech.joint_values(pose, actuated, previous)
            return (np.concatenate([r, v - q]), np.vstack([J, rows]),
                    np.concatenate([lengths, lengths_q]), names + names_q)

        return system

    def _ik_system(self, target: np.ndarray, coordinates: tuple[int, ...]):
        """Closures and the TCP equations of ``coordinates`` (of the six
        task coordinates ``target`` (6,)); the others are free. With the
        whole orientation posed, its error is the rotation vector of
        ``R R_targetᵀ``; with part of it, the posed components of the
        rotation vector itself (their differences wrapped by full turns, as
        about a single axis)."""
        trans = [c for c in coordinates if c < 3]
        rots = [c - 3 for c in coordinates if c >= 3]
        R_target = exp_rotation(target[3:])
        lengths_t = [True] * len(trans) + [False] * len(rots)

        def system(pose: Pose):
            r, J, lengths, names = self._closure(pose)
            x, Jt, R = self.mech.tcp_frame(pose)
            if len(rots) == 3:
                err_r, J_r = log_rotation(R @ R_target.T), Jt[3:]
            elif rots:
                phi = log_rotation(R)
                err_r = wrap_angle(phi[rots] - target[3:][rots])
                J_r = (log_jacobian(phi) @ Jt[3:])[rots]
            else:
                err_r, J_r = np.zeros(0), Jt[3:3]
            r = np.concatenate([r, x[trans] - target[trans], err_r])
            J = np.vstack([J, Jt[trans], J_r])
            lengths = np.concatenate([lengths, lengths_t])
            return r, J, lengths, names + ["tcp"] * len(lengths_t)

        return system

    def _null_dim(self, pose: Pose, system: Callable) -> int:
        """Dimension of the null space of ``system``'s Jacobian at ``pose``:
        the motions its equations leave free."""
        _, J, lengths, _ = system(pose)
        Js = self.mech.scale(J, lengths)
        return Js.shape[1] - matrix_rank(Js, SINGULAR_TOL)

    def _fk_free(self, pose: Pose) -> int:
        return self._null_dim(pose, self._fk_system(self.q_ref, None))

    def _ik_free(self, pose: Pose) -> int:
        assert self.task_ref is not None  # (called with a TCP)
        return self._null_dim(pose, self._ik_system(self.task_ref, self.mech.structure.posed_coordinates))

    # -- Newton -----------------------------------------------------------------------
    def _newton(self, pose: Pose, system: Callable, iterations: int = 25):
        mech = self.mech
        cols = (np.arange(6 * mech.nb) % 6) < 3
        r, J, lengths, names = system(pose)
        rs = np.where(lengths, r / mech.length, r)
        norm = float(np.abs(rs).max(initial=0.0))
        def floor(pose: Pose) -> float:
            # rounding grows with the coordinates: far placements get a looser floor
            return TOLERANCE * (1.0 + float(np.abs(pose.t).max(initial=0.0)) / mech.length)

        tol = floor(pose)
        polished = False
        slow = 0
        for _ in range(iterations):
            if norm < tol:
                if polished:
                    return pose, norm, True, rs, names
                # one more step, kept if it helps: the pose then no longer
                # depends on where the solver started (to round-off)
                polished = True
            Js = mech.scale(J, lengths)
            # rank-revealing least squares (QR with column pivoting): redundant
            # equations and idle motions do no harm
            step = -least_squares(Js, rs)
            step[cols] *= mech.length
            alpha = 1.0
            while alpha > 1e-3:
                trial = mech.update(pose, alpha * step)
                r2, J2, _, _ = system(trial)
                rs2 = np.where(lengths, r2 / mech.length, r2)
                n2 = float(np.abs(rs2).max(initial=0.0))
                if polished and n2 > norm:
                    return pose, norm, True, rs, names  # round-off reached
                if n2 < norm or n2 < tol:
                    # Newton converges fast or not at all: a residual that
                    # shrinks slowly is a least-squares floor (no solution)
                    slow = slow + 1 if n2 > 0.25 * norm and n2 > 1e3 * tol else 0
                    if slow >= 4:
                        return trial, n2, False, rs2, names
                    pose, r, J, rs, norm = trial, r2, J2, rs2, n2
                    tol = floor(pose)
                    break
                alpha *= 0.5
            else:
                if polished:
                    return pose, norm, True, rs, names
                return pose, norm, False, rs, names
        return pose, norm, norm < tol, rs, names

    # -- continuation ---------------------------------------------------------------
    def _continue(
        self, v0: np.ndarray, v1: np.ndarray, make: Callable, max_step: float, what: str,
        start: Pose | None = None,
    ) -> Pose:
        pose = (start or self.ref).copy()
        span = float(np.abs(v1 - v0).max(initial=0.0))
        if not span <= MAX_STEPS * max_step:
            raise PoseError(f"{what} is unreachable: it is more than {MAX_STEPS} continuation steps "
                            f"({max_step:.3g} each) from the file's configuration", Failure.UNREACHABLE)
        h = 1.0 if span <= max_step else max_step / span
        s = 0.0
        while s < 1.0:
            s_try = min(1.0, s + h)
            trial, norm, ok, rs, names = self._newton(pose, make(v0 + (v1 - v0) * s_try))
            turn = float(np.linalg.norm(log_rotation(trial.R @ np.swapaxes(pose.R, -1, -2)), axis=-1).max(initial=0.0))
            if ok and turn <= MAX_BODY_TURN:
                pose, s = trial, s_try
                h = min(2.0 * h, 1.0 if span <= max_step else max_step / span)
                continue
            h *= 0.5
            if h < MIN_STEP:
                raise unreachable(what, s, rs, names, self.mech.length)
        return pose

    # -- public -------------------------------------------------------------------------
    def _result(self, pose: Pose, previous_q: np.ndarray | None) -> SolvedPose:
        mech = self.mech
        q = mech.joint_values(pose, mech.actuated, previous_q)[0]
        valued = [je for je in mech.joints if je.type in (JointType.REVOLUTE, JointType.PRISMATIC)]
        values = mech.joint_values(pose, valued, np.array([je.reference for je in valued]))[0]
        joints = {je.name: float(v) for je, v in zip(valued, values)}
        task = mech.tcp_pose(pose)[0] if mech.tcp else None
        coords = mech.structure.task_coordinates
        return SolvedPose(pose, q, task, joints, mech.placements(pose), coords)

    def _check_singular(self, pose: Pose, what: str) -> None:
        if self._fk_free(pose) > self._fk_null_ref:
            raise PoseError(
                f"{what} is a singular configuration: with the actuators locked the "
                "mechanism can still move (a parallel singularity)",
                Failure.SINGULAR,
            )
        if self.mech.tcp and self._ik_free(pose) > self._ik_null_ref:
            raise PoseError(
                f"{what} is a singular configuration: the actuators can move without "
                "moving the TCP (a serial singularity, on the workspace boundary)",
                Failure.SINGULAR,
            )

    def forward(self, q: np.ndarray, start: SolvedPose | None = None) -> SolvedPose:
        """Place the mechanism at actuated values ``q`` (rad or m), by
        continuation from the file's configuration or from ``start`` (a
        solved pose on the same assembly branch, e.g. a neighbour in a map)."""
        q = np.asarray(q, dtype=float)
        what = describe_q(q, self.mech.actuated)
        q0 = self.q_ref if start is None else start.q
        # angles are unwrapped next to their targets
        pose = self._continue(q0, q, lambda t: self._fk_system(t, t), np.radians(10.0), what,
                              None if start is None else start.pose)
        self._check_singular(pose, what)
        return self._result(pose, q)

    def inverse(self, task: np.ndarray, coordinates: tuple[int, ...], start: SolvedPose | None = None) -> SolvedPose:
        """Place the mechanism so that the TCP's task coordinates
        ``coordinates`` take the values ``task`` (m, rad); the others are
        free (they follow from the mechanism). Continuation starts from
        the file's configuration or from ``start``."""
        if self.mech.tcp is None:
            raise AnalysisError("inverse kinematics needs a tcp")
        t0 = self.task_ref if start is None else start.task
        assert t0 is not None  # (a TCP: the file's task and every solved pose's)
        target, posed = self.mech.structure.posed_target(t0, task, coordinates)
        what = describe_task(task, coordinates)
        pose = self._continue(t0, target, lambda t: self._ik_system(t, posed), 0.1 * self.mech.length, what,
                              None if start is None else start.pose)
        self._check_singular(pose, what)
        # the actuated values, unwrapped next to where the path started
        return self._result(pose, self.q_ref if start is None else start.q)
