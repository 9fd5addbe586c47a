"""The mechanism: bodies and joints as a kinematic graph, its closure
equations with analytic Jacobians, and their rank (mobility, redundancy,
idle motions).

Coordinates are maximal: each moving body b has a placement ``x ↦ R_b x +
t_b`` from the file's configuration, and every joint contributes the
equations of its type (the same relations as the elastic model, but
finite): coincident points or their projections, and dot products between
axes carried by the two bodies. A small change of placement is
``(δt_b, δφ_b)``: a point moves by ``δt_b + δφ_b × (x − o_b)`` with ``o_b``
the body's current centre, an axis by ``δφ_b × u``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from pkmcli.fem.frames import cross, echelon_basis, exp_rotation, extent, log_rotation, scipy_linalg, skew
from pkmcli.fem.motion import describe_twist
from pkmcli.model.compile import Placement
from pkmcli.model.structure import BodyKind, JointType, Structure

GROUND = -1


@dataclass(frozen=True)
class JointEq:
    """The closure equations of one joint (reference coordinates)."""

    name: str
    a: int  # body index of body 1, GROUND for a ground body
    b: int
    pa: np.ndarray
    pb: np.ndarray
    frame: np.ndarray  # rows: joint axes
    trans: tuple[int, ...]  # held translation directions
    rots: tuple[tuple[int, int], ...]  # (i, j): u_i(a) · w_j(b) = 0
    type: JointType
    reference: float
    free: tuple[int, ...]  # the joint-frame directions it lets move
    mimic: tuple[str, float, float] | None = None  # (actuated joint, multiplier, offset)


#: The axes (i, j), u_i carried by body 1 and w_j by body 2, whose dot
#: product holds the relative rotation about x, y, z (direction 3, 4, 5):
#: the cross of a universal joint.
ROTATION_PAIRS = {3: (1, 2), 4: (2, 0), 5: (0, 1)}


def rotation_equations(free: tuple[int, ...]) -> tuple[tuple[int, int], ...]:
    """Dot-product equations ``u_i(a)·w_j(b) = 0`` holding the rotations a
    joint does not let move. With one free axis f the pair is
    ``u_g·w_f`` for the two other axes g, so that the equations stay
    independent at any angle about f (the pairs of :data:`ROTATION_PAIRS`
    constrain the same axis at 90°)."""
    rfree = [d - 3 for d in free if d >= 3]
    if len(rfree) == 1:
        f = rfree[0]
        return tuple((g, f) for g in range(3) if g != f)
    return tuple(ROTATION_PAIRS[d] for d in (3, 4, 5) if d not in free)


@dataclass
class Pose:
    """A placement of every moving body: ``R`` (nb, 3, 3), ``t`` (nb, 3)."""

    R: np.ndarray
    t: np.ndarray

    def copy(self) -> "Pose":
        return Pose(self.R.copy(), self.t.copy())


@dataclass(frozen=True)
class _Placed:
    """All joints at one pose: ``R`` (nb + 1, 3, 3) the bodies' rotations,
    the ground's last (the identity); ``d`` (k, 3) ``x_b − x_a`` of each
    joint's points; ``ra``, ``rb`` (k, 3) their lever arms from their
    bodies' centres."""

    R: np.ndarray
    d: np.ndarray
    ra: np.ndarray
    rb: np.ndarray


def _columns(body: np.ndarray) -> np.ndarray:
    """(k, 6) the Jacobian columns of each body (the ground, index nb, has
    the 6 after the last body's: written, then dropped)."""
    return 6 * body[:, None] + np.arange(6)


def _flat(row: np.ndarray, cols: np.ndarray, nb: int) -> np.ndarray:
    """(k·c,) the positions of the entries (``row``, ``cols``) (k,), (k, c) in
    a Jacobian buffer of 6·nb + 6 columns read as one row: one assignment
    writes a whole block of rows."""
    return (row[:, None] * (6 * nb + 6) + cols).ravel()


def _rows_of(entries, i: int, width: int | None = None, dtype=float) -> np.ndarray:
    values = np.array([e[i] for e in entries], dtype=dtype)
    return values if width is None else values.reshape(-1, width)


@dataclass(frozen=True)
class _TransRows:
    """Equations ``u·(x_b − x_a)`` at rows ``row`` of a system: ``u`` a world
    axis, or an axis carried by body a (``carried``), which then turns too
    (the ``u × d`` term of its Jacobian)."""

    row: np.ndarray
    joint: np.ndarray
    carrier: np.ndarray  # the body turning u: a, or the ground (nb) for a world axis
    u: np.ndarray
    carried: np.ndarray
    flat_a: np.ndarray  # (see _flat)
    flat_b: np.ndarray

    @staticmethod
    def of(mech: "Mechanism", entries) -> "_TransRows":
        """From (row, joint index, axis (3,), carried) entries."""
        joint = _rows_of(entries, 1, dtype=int)
        carried = _rows_of(entries, 3, dtype=bool)
        ja, jb = mech.joint_a[joint], mech.joint_b[joint]
        row = _rows_of(entries, 0, dtype=int)
        return _TransRows(row, joint, np.where(carried, ja, mech.nb), _rows_of(entries, 2, 3), carried,
                          _flat(row, _columns(ja), mech.nb), _flat(row, _columns(jb), mech.nb))

    def fill(self, placed: _Placed, res: np.ndarray, J: np.ndarray) -> None:
        """Write the residuals into ``res`` and the Jacobian rows into ``J``
        (C-contiguous, 6·nb + 6 columns)."""
        u = np.einsum("eij,ej->ei", placed.R[self.carrier], self.u)
        d = placed.d[self.joint]
        turn_a = -cross(placed.ra[self.joint], u)
        turn_a = np.where(self.carried[:, None], turn_a + cross(u, d), turn_a)
        res[self.row] = np.einsum("ei,ei->e", u, d)
        flat = J.reshape(-1)
        flat[self.flat_b] = np.concatenate([u, cross(placed.rb[self.joint], u)], axis=1).ravel()
        flat[self.flat_a] = np.concatenate([-u, turn_a], axis=1).ravel()


@dataclass(frozen=True)
class _RotRows:
    """Equations ``u·w = 0`` at rows ``row``: ``u`` carried by body a, ``w``
    by body b (see :func:`rotation_equations`)."""

    row: np.ndarray
    ca: np.ndarray
    cb: np.ndarray
    u: np.ndarray
    w: np.ndarray
    flat_a: np.ndarray  # the rotation columns (see _flat)
    flat_b: np.ndarray

    @staticmethod
    def of(mech: "Mechanism", entries) -> "_RotRows":
        """From (row, joint index, u (3,), w (3,)) entries."""
        joint = _rows_of(entries, 1, dtype=int)
        ja, jb = mech.joint_a[joint], mech.joint_b[joint]
        row = _rows_of(entries, 0, dtype=int)
        return _RotRows(row, ja, jb, _rows_of(entries, 2, 3), _rows_of(entries, 3, 3),
                        _flat(row, _columns(ja)[:, 3:], mech.nb), _flat(row, _columns(jb)[:, 3:], mech.nb))

    def fill(self, placed: _Placed, res: np.ndarray, J: np.ndarray) -> None:
        u = np.einsum("eij,ej->ei", placed.R[self.ca], self.u)
        w = np.einsum("eij,ej->ei", placed.R[self.cb], self.w)
        c = cross(u, w)
        res[self.row] = np.einsum("ei,ei->e", u, w)
        flat = J.reshape(-1)
        flat[self.flat_a] = c.ravel()
        flat[self.flat_b] = -c.ravel()


@dataclass(frozen=True)
class _ValueRows:
    """The values of revolute and prismatic joints: a prismatic joint's is
    the projection of ``x_b − x_a`` on its axis (carried by body a), a
    revolute joint's the angle ``atan2(u_z·w_y, u_y·w_y)`` of its frame
    carried by body b against the one carried by body a, about ``u_x``."""

    size: int
    prismatic: _TransRows
    row: np.ndarray  # the revolute joints'
    ca: np.ndarray
    cb: np.ndarray
    frames: np.ndarray
    flat_a: np.ndarray  # the revolute joints' rotation columns (see _flat)
    flat_b: np.ndarray
    reference: np.ndarray
    revolute: np.ndarray  # (size,) bool

    @staticmethod
    def of(mech: "Mechanism", joints: list[JointEq]) -> "_ValueRows":
        revolute = np.array([je.type is JointType.REVOLUTE for je in joints], dtype=bool)
        index = np.array([mech.joint_index[je.name] for je in joints], dtype=int)
        prismatic = [(i, mech.joint_index[je.name], je.frame[0], True) for i, je in enumerate(joints) if not revolute[i]]
        rev = np.flatnonzero(revolute)
        ja, jb = mech.joint_a[index[rev]], mech.joint_b[index[rev]]
        frames = np.array([joints[i].frame for i in rev], dtype=float).reshape(-1, 3, 3)
        return _ValueRows(len(joints), _TransRows.of(mech, prismatic), rev, ja, jb, frames,
                          _flat(rev, _columns(ja)[:, 3:], mech.nb), _flat(rev, _columns(jb)[:, 3:], mech.nb),
                          np.array([je.reference for je in joints], dtype=float), revolute)

    def evaluate(self, placed: _Placed, previous: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Values (k,) and Jacobian rows (k, 6·nb)."""
        n = placed.R.shape[0] * 6
        v = np.empty(self.size)
        J = np.zeros((self.size, n))
        self.prismatic.fill(placed, v, J)
        U = self.frames @ np.swapaxes(placed.R[self.ca], -1, -2)  # rows: the frame's axes, world
        W = self.frames @ np.swapaxes(placed.R[self.cb], -1, -2)
        v[self.row] = np.arctan2(np.einsum("ki,ki->k", U[:, 2], W[:, 1]), np.einsum("ki,ki->k", U[:, 1], W[:, 1]))
        v += self.reference
        if previous is not None:
            turns = np.round((np.asarray(previous, dtype=float) - v) / (2 * np.pi))
            v = np.where(self.revolute, v + 2 * np.pi * turns, v)
        flat = J.reshape(-1)
        flat[self.flat_b] = U[:, 0].ravel()
        flat[self.flat_a] = -U[:, 0].ravel()
        return v, J[:, : n - 6]


class Mechanism:
    """The kinematic model of a :class:`Structure`.

    Attributes
    ----------
    bodies : names of the moving bodies (ground bodies are one fixed frame).
    joints : the closure equations, one :class:`JointEq` per joint.
    tree, closures : joint names of a spanning tree of the body graph and
        of the loop-closing joints.
    """

    def __init__(self, structure: Structure):
        self.structure = structure
        self.bodies = [n for n, b in structure.bodies.items() if b.kind is not BodyKind.GROUND]
        index = {n: i for i, n in enumerate(self.bodies)}
        self.index = index
        self.nb = len(self.bodies)
        centres = []
        for n in self.bodies:
            pts = np.array(list(structure.bodies[n].points.values()) or [np.zeros(3)])
            centres.append(pts.mean(axis=0))
        self.centres = np.array(centres).reshape(-1, 3)
        self.length = extent(np.asarray([p for b in structure.bodies.values() for p in b.points.values()]))

        self.joints: list[JointEq] = []
        for j in structure.joints.values():
            (ba, pa), (bb, pb) = j.ends
            a, b = index.get(ba, GROUND), index.get(bb, GROUND)
            if a == GROUND and b == GROUND:
                continue
            free = j.kinematic_free
            trans = tuple(d for d in range(3) if d not in free)
            self.joints.append(JointEq(
                j.name, a, b, structure.point(j.ends[0]), structure.point(j.ends[1]),
                j.frame, trans, rotation_equations(free), j.type, j.reference, free, j.mimic,
            ))
        self._by_name = {je.name: je for je in self.joints}
        self.tree, self.closures = self._spanning_tree()
        self._tables()
        self.actuated = [self._by_name[n] for n in structure.actuated if n in self._by_name]
        self.tcp = None
        if structure.tcp is not None:
            body, point = structure.tcp
            self.tcp = (index.get(body, GROUND), structure.point(structure.tcp))

    # -- topology ---------------------------------------------------------------
    def _spanning_tree(self) -> tuple[list[str], list[str]]:
        adj: dict[int, list[tuple[int, str]]] = {i: [] for i in range(GROUND, self.nb)}
        for je in self.joints:
            adj[je.a].append((je.b, je.name))
            adj[je.b].append((je.a, je.name))
        seen = {GROUND}
        tree: list[str] = []
        roots = [GROUND] + list(range(self.nb))
        for root in roots:
            if root in seen and root != GROUND:
                continue
            seen.add(root)
            queue = deque([root])
            while queue:
                v = queue.popleft()
                for w, name in adj[v]:
                    if w not in seen:
                        seen.add(w)
                        tree.append(name)
                        queue.append(w)
        closures = [je.name for je in self.joints if je.name not in tree]
        return tree, closures

    # -- equation tables -----------------------------------------------------------
    def _tables(self) -> None:
        """The joints' equations as arrays, so that :meth:`closure` evaluates
        them all at once: the joints' points and bodies (the ground as body
        ``nb``, an identity placement about the origin), and the table of
        their closure equations in the order of the joints."""
        nb = self.nb
        #: each joint's index in ``joints``, by name
        self.joint_index = {je.name: k for k, je in enumerate(self.joints)}
        #: (joints,) each joint's bodies a and b (the ground as ``nb``)
        self.joint_a = np.array([nb if je.a == GROUND else je.a for je in self.joints], dtype=int)
        self.joint_b = np.array([nb if je.b == GROUND else je.b for je in self.joints], dtype=int)
        self._pa = np.array([je.pa for je in self.joints], dtype=float).reshape(-1, 3)
        self._pb = np.array([je.pb for je in self.joints], dtype=float).reshape(-1, 3)
        self._cg = np.vstack([self.centres, np.zeros((1, 3))])
        # (row, joint, axis, carried by body a) / (row, joint, u on body a, w on body b)
        trans: list[tuple] = []
        rots: list[tuple] = []
        names: list[tuple[str, bool]] = []
        for k, je in enumerate(self.joints):
            if len(je.trans) == 3:  # coincident points: world components (axis None)
                axes = [np.eye(3)[m] for m in range(3)]
                trans += [(len(names) + m, k, axis, False) for m, axis in enumerate(axes)]
            else:  # projections on axes carried by body a
                axes = [je.frame[m] for m in je.trans]
                trans += [(len(names) + m, k, axis, True) for m, axis in enumerate(axes)]
            rots += [(len(names) + len(axes) + m, k, je.frame[i], je.frame[j]) for m, (i, j) in enumerate(je.rots)]
            names += [(je.name, True)] * len(axes) + [(je.name, False)] * len(je.rots)
        self._closure_trans = _TransRows.of(self, trans)
        self._closure_rots = _RotRows.of(self, rots)
        self._closure_size = len(names)
        self._closure_names = names
        self._mimics = [je for je in self.joints if je.mimic is not None]
        self._values: dict[tuple[str, ...], _ValueRows] = {}

    def _placed(self, pose: Pose) -> "_Placed":
        """Every joint's two points (world) and their lever arms from their
        bodies' centres at ``pose``."""
        Rg = np.concatenate([pose.R, np.eye(3)[None]], axis=0)
        tg = np.concatenate([pose.t, np.zeros((1, 3))], axis=0)
        o = np.einsum("bij,bj->bi", Rg, self._cg) + tg
        xa = np.einsum("kij,kj->ki", Rg[self.joint_a], self._pa) + tg[self.joint_a]
        xb = np.einsum("kij,kj->ki", Rg[self.joint_b], self._pb) + tg[self.joint_b]
        return _Placed(Rg, xb - xa, xa - o[self.joint_a], xb - o[self.joint_b])

    # -- placements --------------------------------------------------------------
    def reference(self) -> Pose:
        return Pose(np.tile(np.eye(3), (self.nb, 1, 1)), np.zeros((self.nb, 3)))

    def placements(self, pose: Pose) -> dict[str, Placement]:
        return {n: Placement(pose.R[i], pose.t[i]) for i, n in enumerate(self.bodies)}

    def update(self, pose: Pose, delta: np.ndarray) -> Pose:
        """Pose after the increments ``delta`` (6·nb,) = [δt, δφ] per body:
        each body turns by δφ about its current centre, which then moves by δt."""
        d = delta.reshape(self.nb, 6)
        E = exp_rotation(d[:, 3:])
        o = np.einsum("bij,bj->bi", pose.R, self.centres) + pose.t
        R = E @ pose.R
        t = np.einsum("bij,bj->bi", E, pose.t - o) + o + d[:, :3]
        return Pose(R, t)

    def _place(self, pose: Pose, body: int, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World point and its lever arm from the body's centre."""
        if body == GROUND:
            return p.copy(), np.zeros(3)
        x = pose.R[body] @ p + pose.t[body]
        o = pose.R[body] @ self.centres[body] + pose.t[body]
        return x, x - o

    # -- equations ----------------------------------------------------------------
    def closure(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, list[tuple[str, bool]]]:
        """Residuals (e,) and Jacobian (e, 6·nb) of all joint equations, and
        for each equation (joint name, is a length)."""
        n = 6 * self.nb
        placed = self._placed(pose)
        res = np.empty(self._closure_size)
        J = np.zeros((self._closure_size, n + 6))  # the last 6 columns: the ground's, dropped
        self._closure_trans.fill(placed, res, J)
        self._closure_rots.fill(placed, res, J)
        res, J, what = res, J[:, :n], list(self._closure_names)
        if self._mimics:  # mimic couplings: value = k · value(master) + c
            couplings = [je.mimic for je in self._mimics if je.mimic is not None]  # (all of them)
            masters = [self._by_name[master] for master, _, _ in couplings]
            v, rows = self.joint_values(pose, self._mimics + masters, placed=placed)
            m = len(self._mimics)
            k = np.array([gain for _, gain, _ in couplings])
            c = np.array([offset for _, _, offset in couplings])
            res = np.concatenate([res, v[:m] - k * v[m:] - c])
            J = np.vstack([J, rows[:m] - k[:, None] * rows[m:]])
            what += [(je.name, je.type is JointType.PRISMATIC) for je in self._mimics]
        return res, J, what

    def joint_values(self, pose: Pose, joints: list[JointEq], previous: np.ndarray | None = None,
                     placed: "_Placed | None" = None) -> tuple[np.ndarray, np.ndarray]:
        """Values (k,) (rad or m, reference included) of revolute or
        prismatic ``joints`` and their Jacobian rows (k, 6·nb). Angles are
        unwrapped to be nearest ``previous`` (k,)."""
        key = tuple(je.name for je in joints)
        if key not in self._values:
            self._values[key] = _ValueRows.of(self, joints)
        return self._values[key].evaluate(placed or self._placed(pose), previous)

    def joint_value(self, pose: Pose, je: JointEq, previous: float | None = None) -> tuple[float, np.ndarray]:
        """Value (rad or m, reference included) of a revolute or prismatic
        joint and its Jacobian row (6·nb,). Angles are unwrapped to be
        nearest ``previous``."""
        v, rows = self.joint_values(pose, [je], None if previous is None else np.array([previous]))
        return float(v[0]), rows[0]

    def tcp_pose(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """TCP task coordinates (6,) = position and rotation vector of its
        body, and the Jacobian (6, 6·nb) of [position; small rotation]."""
        x, J, R = self.tcp_frame(pose)
        return np.concatenate([x, log_rotation(R)]), J, R

    def tcp_frame(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`tcp_pose` with the TCP position (3,) and the rotation of
        its body (3, 3) instead of its rotation vector."""
        assert self.tcp is not None
        body, p = self.tcp
        x, r = self._place(pose, body, p)
        J = np.zeros((6, 6 * self.nb))
        if body == GROUND:
            return x, J, np.eye(3)
        J[0:3, 6 * body : 6 * body + 3] = np.eye(3)
        J[0:3, 6 * body + 3 : 6 * body + 6] = -skew(r)
        J[3:6, 6 * body + 3 : 6 * body + 6] = np.eye(3)
        return x, J, pose.R[body]

    # -- rank ------------------------------------------------------------------
    def scale(self, J: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Dimensionless Jacobian: length rows / L, δt columns · L."""
        rows = np.where(lengths, self.length, 1.0)
        cols = np.where((np.arange(J.shape[1]) % 6) < 3, self.length, 1.0)
        return J / rows[:, None] * cols  # (÷ 1 and × 1 change nothing)


def _rank_of(s: np.ndarray, tol: float) -> int:
    """The count of singular values ``s`` (descending) above ``tol`` times the largest."""
    return int(np.sum(s > tol * max(s[0], 1e-300))) if s.size else 0


def rank(J: np.ndarray, tol: float = 1e-9) -> tuple[int, np.ndarray]:
    """Numerical rank of ``J`` and an orthonormal basis (n, k) of its null
    space (SVD, relative tolerance ``tol``)."""
    n = J.shape[1]
    if J.shape[0] == 0:
        return 0, np.eye(n)
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    r = _rank_of(s, tol)
    return r, Vt[r:].T


def matrix_rank(J: np.ndarray, tol: float = 1e-9) -> int:
    """The rank of :func:`rank`, from the singular values alone (or without
    them, where it is clearly full)."""
    if J.shape[0] == 0 or J.shape[1] == 0:
        return 0
    if clear_gram(J, tol) is not None:
        return min(J.shape)
    return _rank_of(np.linalg.svd(J, compute_uv=False), tol)


def lapack() -> ModuleType:
    """SciPy's LAPACK wrappers, through SciPy's one gateway
    (:func:`~pkmcli.fem.frames.scipy_linalg`): maps of the compiled robot
    start without SciPy."""
    return scipy_linalg().lapack


def clear_gram(J: np.ndarray, tol: float) -> np.ndarray | None:
    """The smaller Gram matrix of ``J`` (``JᵀJ``, or ``JJᵀ`` with fewer rows
    than columns) if ``J`` has full rank by a margin that no rounding can
    question, else None. The margin: a Cholesky factor of the Gram matrix
    less ``c·‖J‖_F²`` times the identity, ``c = max((100·tol)², 1e-10)``,
    bounds the smallest singular value below by ``√c·‖J‖_F ≥ 100·tol·σ_max``
    (the rounding errors of the Gram matrix and its factor are ~n·ε·‖J‖_F²,
    far below), so every singular value counts in :func:`rank`. Cheaper
    than an SVD (docs/kinematics_speed.md)."""
    G = J @ J.T if J.shape[0] < J.shape[1] else J.T @ J
    shifted = G.copy()
    shifted[np.diag_indices_from(G)] -= max((100.0 * tol) ** 2, 1e-10) * np.trace(G)
    return G if lapack().dpotrf(shifted, lower=True, clean=False, overwrite_a=True)[1] == 0 else None


@dataclass(frozen=True)
class Mobility:
    """Counts from the rank of the closure equations at the file's
    configuration.

    mobility : 6·(moving bodies) − rank of the joint equations.
    redundant : equations − rank: the degree of hyper-staticity.
    idle : (6·nb, k) basis of the motions that move neither an actuated
        joint nor the TCP (a rod spinning between two ball joints).
    controlled : mobility − idle, the motions the actuators govern.
    """

    bodies: int
    joints: int
    loops: int
    equations: int
    rank: int
    mobility: int
    redundant: int
    idle: np.ndarray

    @property
    def controlled(self) -> int:
        return self.mobility - self.idle.shape[1]


def mobility(mech: Mechanism, pose: Pose | None = None) -> Mobility:
    """Mobility, redundancy and idle motions of ``mech`` at ``pose``."""
    pose = pose or mech.reference()
    _, J, what = mech.closure(pose)
    lengths = np.array([k for _, k in what], dtype=bool)
    Js = mech.scale(J, lengths)
    r, _ = rank(Js)
    rows = [Js]
    extra = [mech.joint_value(pose, je)[1] for je in mech.actuated]
    kinds = [je.type is JointType.PRISMATIC for je in mech.actuated]
    if mech.tcp is not None:
        Jt = mech.tcp_pose(pose)[1]
        extra += list(Jt)
        kinds += [True, True, True, False, False, False]
    if extra:
        rows.append(mech.scale(np.array(extra), np.array(kinds, dtype=bool)))
    _, null = rank(np.vstack(rows))
    loops = len(mech.closures)
    null = echelon_basis(null)  # one body's motion per mode where possible
    return Mobility(
        bodies=mech.nb, joints=len(mech.joints), loops=loops, equations=J.shape[0],
        rank=r, mobility=6 * mech.nb - r, redundant=J.shape[0] - r, idle=null,
    )


def describe_body_motion(mech: Mechanism, pose: Pose, mode: np.ndarray) -> list[str]:
    """Per moving body of ``mode`` (6·nb,): how it moves, largest first."""
    d = mode.reshape(mech.nb, 6)
    amp = np.maximum(np.abs(d[:, :3]).max(axis=1), mech.length * np.abs(d[:, 3:]).max(axis=1))
    out = []
    for i in np.argsort(-amp):
        if amp[i] < 1e-3 * amp.max():
            break
        o = pose.R[i] @ mech.centres[i] + pose.t[i]
        out.append(f"{mech.bodies[i]}: " + describe_twist(d[i, :3], d[i, 3:], o, mech.length))
    return out
