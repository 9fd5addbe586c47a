"""Batched kinematics in joint coordinates: many poses at once.

The spanning tree of the mechanism (:class:`~pkmcli.model.mechanism.Mechanism`)
is parameterised by the relative motions of its tree joints, so the tree
joints hold exactly and only the loop-closing joints, the actuators and the
TCP give equations. Every array carries the batch of poses first (P).

Tree joint ``j`` between body 1 and body 2 places body 2 relative to body 1
(reference coordinates of body 1) by ``x ↦ R_rel (x − o) + o + s``: ``o``
the joint point, ``s = Σ s_k e_k`` along its free translation axes, and
``R_rel`` a rotation about its free rotation axes -- one axis (revolute), two
(universal: ``Rot(e_i, θ1) Rot(e_j, θ2)``, the first axis carried by body 1,
the second by body 2) or any (spherical: a rotation matrix updated by
``exp(δ) R_rel``). A body that no joint ties to the ground gets a free root
joint (three translations and a ball).

A joint coordinate moves the bodies beyond it in the tree by a twist: world
angular velocity ``ω`` and linear velocity ``v0`` at the world origin, so a
point x moves by ``v0 + ω × x``.
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass

import numpy as np

from pkmcli.fem.frames import cross, exp_rotation, log_rotation, skew
from pkmcli.model.kinematics_table import KinematicsTable, actuated_columns, closure_columns, i64, joint_columns, v3
from pkmcli.model.mechanism import GROUND, ROTATION_PAIRS, JointEq, Mechanism
from pkmcli.model.structure import JointType


class Kind(enum.Enum):
    ROTATION = "rotation"
    TRANSLATION = "translation"


@dataclass(frozen=True)
class Coordinate:
    """One joint coordinate: about or along ``axis`` (reference coordinates
    of its ``carrier`` body, GROUND for world axes); ``sign`` −1 where the
    tree runs from the joint's body 2 to its body 1."""

    tree_joint: int
    kind: Kind
    axis: np.ndarray
    carrier: int
    sign: float


@dataclass(frozen=True)
class TreeJoint:
    """A joint of the spanning tree: ``parent`` placed before ``child``.

    ``body1``/``body2`` are the joint's own ends; ``rot_axes`` the joint-frame
    rotation axes of R_rel (0, 1 or 2 of them, or ``ball``); ``trans`` the
    translation axes; ``first``: index of its first scalar coordinate;
    ``ball``: index of its rotation matrix in the state, or −1.
    """

    name: str
    body1: int
    body2: int
    parent: int
    child: int
    o: np.ndarray
    frame: np.ndarray
    rot_axes: tuple[int, ...]
    ball: int
    trans: tuple[int, ...]
    first: int

    @property
    def n_scalar(self) -> int:
        return len(self.trans) + (0 if self.ball >= 0 else len(self.rot_axes))


@dataclass(frozen=True)
class _Level:
    """Tree joints placed together: one depth, one kind, one direction.
    ``parent``/``child`` (k,) bodies (the ground as index nb), ``columns``
    (k, m) their scalar coordinates, ``balls`` (k,) their ball rotations,
    ``o`` (k, 3) joint points, ``trans_axes`` (k, n_trans, 3), Rodrigues
    matrices ``K1``, ``K2`` (k, 3, 3) of the first rotation axis (``K1b``,
    ``K2b`` of the second)."""

    parent: np.ndarray
    child: np.ndarray
    columns: np.ndarray
    balls: np.ndarray
    o: np.ndarray
    trans_axes: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    K1b: np.ndarray
    K2b: np.ndarray
    n_trans: int
    n_rot: int
    ball: bool
    forward: bool


@dataclass(frozen=True)
class _ClosureGroup:
    """Loop-closing joints with the same equations: bodies ``a``, ``b``
    (k,), points (k, 3), frames (k, 3, 3); ``full``: all three translations
    held, else the held translation axes ``trans``; held rotations
    ``rots``; ``ma``, ``mb`` (n, k): which coordinates move each body."""

    a: np.ndarray
    b: np.ndarray
    pa: np.ndarray
    pb: np.ndarray
    frame: np.ndarray
    full: bool
    trans: tuple[int, ...]
    rots: tuple[tuple[int, int], ...]
    ma: np.ndarray
    mb: np.ndarray


@dataclass
class State:
    """Joint coordinates of a batch: ``theta`` (P, n) scalar coordinates
    (rad, m), ``balls`` (P, k, 3, 3) the relative rotations of ball joints."""

    theta: np.ndarray
    balls: np.ndarray

    def copy(self) -> "State":
        return State(self.theta.copy(), self.balls.copy())

    def take(self, index) -> "State":
        return State(self.theta[index], self.balls[index])

    def put(self, index, other: "State") -> None:
        self.theta[index] = other.theta
        self.balls[index] = other.balls


def rotation_error(R: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation vectors (P, 3) of ``R · exp(target)ᵀ``: how far rotations
    (P, 3, 3) are from target rotation vectors (P, 3)."""
    if not target.any():  # the usual target: the file's orientation
        return log_rotation(R)
    return log_rotation(R @ np.swapaxes(exp_rotation(target), 1, 2))


def _spanning_tree(mech: Mechanism, by_name: dict[str, JointEq]) -> tuple[list[TreeJoint], list[Coordinate], int]:
    """The tree joints and their coordinates, breadth first from the
    ground, then from each free root (the lowest body left), and the
    number of ball joints; a body without joints gets a free root joint."""
    placed = {GROUND}
    joints: list[TreeJoint] = []
    coords: list[Coordinate] = []
    n_ball = 0

    def add(name, b1, b2, o, frame, free):
        nonlocal n_ball
        parent, child = (b1, b2) if b1 in placed else (b2, b1)
        sign = 1.0 if parent == b1 else -1.0
        rot_free = [d - 3 for d in free if d >= 3]
        trans = tuple(d for d in free if d < 3)
        ball = -1
        if len(rot_free) == 3:
            rot_axes = (0, 1, 2)
            ball = n_ball
            n_ball += 1
        elif len(rot_free) == 2:
            held = ({3, 4, 5} - {d + 3 for d in rot_free}).pop()
            rot_axes = ROTATION_PAIRS[held]
        else:
            rot_axes = tuple(rot_free)
        tj = TreeJoint(name, b1, b2, parent, child, np.asarray(o, float), np.asarray(frame, float),
                       rot_axes, ball, trans, sum(j.n_scalar for j in joints))
        k = len(joints)
        for d in trans:
            coords.append(Coordinate(k, Kind.TRANSLATION, frame[d], b1, sign))
        for i, d in enumerate(rot_axes):
            carrier = b2 if (len(rot_axes) == 2 and i == 1) else b1
            coords.append(Coordinate(k, Kind.ROTATION, frame[d], carrier, sign))
        joints.append(tj)
        placed.add(child)

    for name in mech.tree:
        je = by_name[name]
        if je.a not in placed and je.b not in placed:
            root = min(je.a, je.b)
            add(f"<free {mech.bodies[root]}>", GROUND, root, mech.centres[root], np.eye(3), tuple(range(6)))
        add(je.name, je.a, je.b, je.pa, je.frame, je.free)
    for b in range(mech.nb):
        if b not in placed:
            add(f"<free {mech.bodies[b]}>", GROUND, b, mech.centres[b], np.eye(3), tuple(range(6)))
    return joints, coords, n_ball


def _moves(joints: list[TreeJoint], coords: list[Coordinate], nb: int) -> np.ndarray:
    """(n, nb + 1) which coordinates move which body (column nb: the
    ground): the tree joints on its path."""
    below = np.zeros((len(coords), nb + 1), dtype=bool)
    chain: dict[int, list[int]] = {GROUND: []}
    for k, tj in enumerate(joints):
        chain[tj.child] = chain[tj.parent] + [k]
    for b in range(nb):
        for k in chain[b]:
            below[[c for c, co in enumerate(coords) if co.tree_joint == k], b] = True
    return below


def _closure_group(group: list[JointEq], full: bool, trans: tuple[int, ...], rots: tuple[tuple[int, int], ...],
                   moves: np.ndarray) -> _ClosureGroup:
    return _ClosureGroup(
        a=np.array([je.a for je in group]), b=np.array([je.b for je in group]),
        pa=np.array([je.pa for je in group]), pb=np.array([je.pb for je in group]),
        frame=np.array([je.frame for je in group]), full=full, trans=trans, rots=rots,
        ma=moves[:, [je.a for je in group]].astype(float), mb=moves[:, [je.b for je in group]].astype(float),
    )


def _closure_rows(kinds: dict[tuple, list[JointEq]], mimics: list[JointEq]) -> tuple[np.ndarray, list[str]]:
    """Per row of closure(): whether it is a length, and its joint (for
    messages). The closing joints by kind, then one row per mimic
    coupling: value − k · value(master) − c."""
    rows: list[bool] = []
    names: list[str] = []
    for (full, trans, rots), group in kinds.items():
        k = len(group)
        rows += [True] * (3 * k if full else 0) + [True] * (k * len(trans)) + [False] * (k * len(rots))
        joint_names = [je.name for je in group]
        names += [n for n in joint_names for _ in range(3)] if full else []
        names += joint_names * (len(trans) + len(rots))
    rows += [je.type is JointType.PRISMATIC for je in mimics]
    names += [je.name for je in mimics]
    return np.array(rows, dtype=bool), names


def _scalar_layout(joints: list[TreeJoint]) -> tuple[np.ndarray, np.ndarray, list[tuple[TreeJoint, int]]]:
    """The coordinates stored as scalars (their columns of the increments
    and of theta), and the ball joints with the column of their first
    rotation coordinate."""
    coords: list[int] = []
    theta: list[int] = []
    balls: list[tuple[TreeJoint, int]] = []
    col = 0
    for tj in joints:
        ntr = len(tj.trans)
        if tj.ball >= 0:
            coords += list(range(col, col + ntr))
            theta += list(range(tj.first, tj.first + ntr))
            balls.append((tj, col + ntr))
            col += ntr + 3
        else:
            coords += list(range(col, col + tj.n_scalar))
            theta += list(range(tj.first, tj.first + tj.n_scalar))
            col += tj.n_scalar
    return np.array(coords, dtype=int), np.array(theta, dtype=int), balls


def _rodrigues_matrices(group: list[TreeJoint], i: int, n_rot: int, ball: bool) -> tuple[np.ndarray, np.ndarray]:
    """(k, 3, 3) K and K² of the joints' rotation axis ``i`` (zeros where
    they have none, or a ball)."""
    ks = [skew(tj.frame[tj.rot_axes[i]]) for tj in group] if n_rot > i and not ball else [np.zeros((3, 3))] * len(group)
    return np.array(ks), np.array([k @ k for k in ks])


class TreeKinematics:
    """The joint-coordinate model of a mechanism, for batches of poses."""

    def __init__(self, mech: Mechanism):
        self.mech = mech
        nb = mech.nb
        self._by_name = {je.name: je for je in mech.joints}
        joints, coords, self.n_ball = _spanning_tree(mech, self._by_name)
        self.joints = joints
        self.coords = coords
        self.n = len(coords)
        tree = set(mech.tree)
        self.closures: list[JointEq] = [je for je in mech.joints if je.name not in tree]
        kinds: dict[tuple, list[JointEq]] = {}
        for je in self.closures:
            full = len(je.trans) == 3
            kinds.setdefault((full, () if full else je.trans, je.rots), []).append(je)
        #: (n, nb + 1): coordinate c moves body b (column nb: the ground)
        self.moves = _moves(joints, coords, nb)
        self._closure_groups = [_closure_group(group, full, trans, rots, self.moves)
                                for (full, trans, rots), group in kinds.items()]
        #: the joints whose value follows another's (a row of closure() each)
        self.mimics: list[JointEq] = [je for je in mech.joints if je.mimic is not None]
        self._closure_row_lengths, self.closure_row_names = _closure_rows(kinds, self.mimics)
        # per coordinate, for the twists: carrier body, axis, sign, pivot
        self._carrier = np.array([c.carrier for c in coords], dtype=int)
        self._axis = np.array([c.axis for c in coords]).reshape(-1, 3)
        self._sign = np.array([c.sign for c in coords])
        self._body2 = np.array([joints[c.tree_joint].body2 for c in coords], dtype=int)
        self._pivot = np.array([joints[c.tree_joint].o for c in coords]).reshape(-1, 3)
        self._levels = self._level_groups(joints, nb)
        self._scalar_coords, self._scalar_theta, self._ball_joints = _scalar_layout(joints)
        self.is_translation = np.array([c.kind is Kind.TRANSLATION for c in coords], dtype=bool)

    @functools.cached_property
    def table(self) -> KinematicsTable:
        """The equations' constants as flat arrays (see :class:`KinematicsTable`)."""
        nb = self.mech.nb

        def body(b):
            return nb if b == GROUND else b

        return KinematicsTable(
            nb=nb, **joint_columns(self.joints, body),
            c_carrier=i64([body(c) for c in self._carrier]), c_axis=v3(self._axis),
            c_sign=np.asarray(self._sign, float), c_body2=i64([body(c) for c in self._body2]),
            c_pivot=v3(self._pivot), c_rot=np.asarray(~self.is_translation, dtype=np.bool_),
            moves=np.ascontiguousarray(self.moves, dtype=np.bool_),
            **closure_columns(self._closure_groups, body), **actuated_columns(self.mech, body),
            u_theta=i64(self._scalar_theta), u_coords=i64(self._scalar_coords),
            b_index=i64([tj.ball for tj, _ in self._ball_joints]), b_col=i64([col for _, col in self._ball_joints]),
            b_frame=np.array([tj.frame for tj, _ in self._ball_joints], dtype=float).reshape(-1, 3, 3),
        )

    @staticmethod
    def _level_groups(joints: list[TreeJoint], nb: int) -> list[_Level]:
        """Tree joints grouped by depth, kind and direction, in an order
        that places every parent before its children."""
        depth = {GROUND: 0}
        for tj in joints:
            depth[tj.child] = depth[tj.parent] + 1
        by: dict[tuple, list[TreeJoint]] = {}
        for tj in joints:
            key = (depth[tj.child], len(tj.trans), len(tj.rot_axes), tj.ball >= 0, tj.parent == tj.body1)
            by.setdefault(key, []).append(tj)
        out = []
        for (_, n_trans, n_rot, ball, forward), group in sorted(by.items(), key=lambda kv: kv[0][0]):
            K1, K2 = _rodrigues_matrices(group, 0, n_rot, ball)
            K1b, K2b = _rodrigues_matrices(group, 1, n_rot, ball)
            out.append(_Level(
                parent=np.array([tj.parent if tj.parent != GROUND else nb for tj in group], dtype=int),
                child=np.array([tj.child for tj in group], dtype=int),
                columns=np.array([np.arange(tj.first, tj.first + tj.n_scalar) for tj in group], dtype=int).reshape(len(group), -1),
                balls=np.array([tj.ball for tj in group], dtype=int),
                o=np.array([tj.o for tj in group]),
                trans_axes=np.array([tj.frame[list(tj.trans)] for tj in group]).reshape(len(group), n_trans, 3),
                K1=K1, K2=K2, K1b=K1b, K2b=K2b,
                n_trans=n_trans, n_rot=n_rot, ball=ball, forward=forward,
            ))
        return out

    # -- state -------------------------------------------------------------------
    def reference(self, count: int) -> State:
        return State(np.zeros((count, sum(j.n_scalar for j in self.joints))), np.tile(np.eye(3), (count, self.n_ball, 1, 1)))

    def update(self, state: State, delta: np.ndarray) -> State:
        """The state after increments ``delta`` (P, n) of the coordinates."""
        theta = state.theta.copy()
        theta[:, self._scalar_theta] += delta[:, self._scalar_coords]
        balls = state.balls
        if self._ball_joints:
            balls = balls.copy()
            for tj, col in self._ball_joints:
                # about the joint axes (rows of its frame), in body 1's reference coordinates
                phi = delta[:, col : col + 3] @ tj.frame
                balls[:, tj.ball] = exp_rotation(phi) @ state.balls[:, tj.ball]
        return State(theta, balls)

    def placements(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """Body placements ``R`` (P, nb, 3, 3), ``t`` (P, nb, 3) from the
        file's configuration."""
        R, t = self.grounded_placements(state)
        return R[:, :-1], t[:, :-1]

    def grounded_placements(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """Placements with the ground appended (index −1), tree level by
        tree level, the joints of a level and kind together."""
        P = state.theta.shape[0]
        nb = self.mech.nb
        R = np.empty((P, nb + 1, 3, 3))
        t = np.empty((P, nb + 1, 3))
        R[:, nb] = np.eye(3)
        t[:, nb] = 0.0
        eye = np.eye(3)
        for g in self._levels:
            th = state.theta[:, g.columns]  # (P, k, m)
            if g.ball:
                Rr = state.balls[:, g.balls]
            elif g.n_rot == 0:
                Rr = np.broadcast_to(eye, (P, len(g.parent), 3, 3))
            else:
                a = th[:, :, g.n_trans]
                Rr = eye + np.sin(a)[..., None, None] * g.K1 + (1.0 - np.cos(a))[..., None, None] * g.K2
                if g.n_rot == 2:
                    a = th[:, :, g.n_trans + 1]
                    Rr = Rr @ (eye + np.sin(a)[..., None, None] * g.K1b + (1.0 - np.cos(a))[..., None, None] * g.K2b)
            c = g.o - (Rr @ g.o[..., None])[..., 0]  # M: x ↦ Rr x + c
            if g.n_trans:
                c = c + np.einsum("pkm,kmi->pki", th[:, :, : g.n_trans], g.trans_axes)
            Rp = R[:, g.parent]
            if g.forward:
                Rc = Rp @ Rr
                t[:, g.child] = (Rp @ c[..., None])[..., 0] + t[:, g.parent]
            else:
                Rc = Rp @ np.swapaxes(Rr, 2, 3)
                t[:, g.child] = t[:, g.parent] - (Rc @ c[..., None])[..., 0]
            R[:, g.child] = Rc
        return R, t

    def twists(self, R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World twists of the coordinates, ``omega``, ``v0`` (P, n, 3), at
        placements with the ground appended (see :meth:`grounded_placements`)."""
        a = np.einsum("pnij,nj->pni", R[:, self._carrier], self._axis)
        pivot = np.einsum("pnij,nj->pni", R[:, self._body2], self._pivot) + t[:, self._body2]
        a *= self._sign[None, :, None]
        rot = ~self.is_translation[None, :, None]
        omega = a * rot
        v0 = np.where(rot, cross(pivot, a), a)
        return omega, v0

    def point_velocity(self, omega, v0, x, body: int) -> np.ndarray:
        """(P, n, 3): how world point ``x`` (P, 3) of ``body`` moves with each
        coordinate."""
        m = self.moves[:, body]
        return (v0 + cross(omega, x[:, None, :])) * m[None, :, None]

    # -- equations -------------------------------------------------------------
    # the placements passed to the equations carry the ground as index −1
    # (GROUND): identity rotation, no translation

    @staticmethod
    def _place(R, t, body: int, p: np.ndarray) -> np.ndarray:
        return R[:, body] @ p + t[:, body]

    @staticmethod
    def _axes(R, body: int, frame: np.ndarray) -> np.ndarray:
        """(P, 3, 3): rows the joint axes carried by ``body``, world."""
        return frame @ np.swapaxes(R[:, body], 1, 2)

    def closure(self, R, t, omega, v0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Residuals (P, e), Jacobian (P, e, n) of the loop-closing joints,
        and which rows are lengths (e,); ``R``, ``t`` with the ground
        appended. Joints with the same equations are evaluated together."""
        P, n = R.shape[0], self.n
        lengths = self._closure_row_lengths
        res = np.empty((P, lengths.size))
        jac = np.empty((P, lengths.size, n))
        omT = np.swapaxes(omega, 1, 2)  # (P, 3, n)
        v0T = np.swapaxes(v0, 1, 2)[:, None]  # (P, 1, 3, n)

        def cross_omega(x):  # (P, k, 3, n): x × ω_c = −ω_c × x, for every coordinate c
            k = x.shape[1]
            return (skew(x).reshape(P, 3 * k, 3) @ omT).reshape(P, k, 3, n)

        row = 0
        for g in self._closure_groups:
            k = g.a.size
            Ra, Rb = R[:, g.a], R[:, g.b]  # (P, k, 3, 3)
            xa = (Ra @ g.pa[..., None])[..., 0] + t[:, g.a]
            d = (Rb @ g.pb[..., None])[..., 0] + t[:, g.b] - xa
            if g.full or g.trans:
                # point velocities v0 + ω × x, (P, k, 3, n), where the body moves
                VA = (v0T - cross_omega(xa)) * g.ma.T[None, :, None, :]
                DD = (v0T - cross_omega(xa + d)) * g.mb.T[None, :, None, :] - VA
            if g.full:
                res[:, row : row + 3 * k] = d.reshape(P, -1)
                jac[:, row : row + 3 * k] = DD.reshape(P, 3 * k, n)
                row += 3 * k
            for m in g.trans:
                u = (Ra @ g.frame[:, m, :, None])[..., 0]  # (P, k, 3): axis m carried by body a
                dU = -cross_omega(u) * g.ma.T[None, :, None, :]  # ω × u where body a moves
                res[:, row : row + k] = np.einsum("pki,pki->pk", u, d)
                jac[:, row : row + k] = (u[:, :, None, :] @ DD)[:, :, 0] + (d[:, :, None, :] @ dU)[:, :, 0]
                row += k
            for i, j in g.rots:
                u = (Ra @ g.frame[:, i, :, None])[..., 0]
                w = (Rb @ g.frame[:, j, :, None])[..., 0]
                res[:, row : row + k] = np.einsum("pki,pki->pk", u, w)
                jac[:, row : row + k] = (cross(u, w) @ omT) * (g.ma - g.mb).T[None]
                row += k
        if self.mimics:
            couplings = [je.mimic for je in self.mimics if je.mimic is not None]  # (all of them)
            names = [je.name for je in self.mimics] + [master for master, _, _ in couplings]
            refs = np.array([[self._by_name[n].reference for n in names]])
            vals, jv = self.joint_values(R, t, omega, v0, names, np.broadcast_to(refs, (P, len(names))))
            m = len(self.mimics)
            gain = np.array([g for _, g, _ in couplings])
            c = np.array([offset for _, _, offset in couplings])
            res[:, row : row + m] = vals[:, :m] - gain * vals[:, m:] - c
            jac[:, row : row + m] = jv[:, :m] - gain[None, :, None] * jv[:, m:]
        return res, jac, lengths

    def joint_values(self, R, t, omega, v0, names, previous: np.ndarray | None):
        """Values (P, k) of revolute or prismatic joints ``names`` (rad or
        m, reference included) and their Jacobians (P, k, n); angles are
        unwrapped next to ``previous`` (P, k) or to their reference."""
        P = R.shape[0]
        vals = np.empty((P, len(names)))
        jac = np.zeros((P, len(names), self.n))
        for k, name in enumerate(names):
            je = self._by_name[name]
            U = self._axes(R, je.a, je.frame)
            ma = self.moves[:, je.a][None, :]
            mb = self.moves[:, je.b][None, :]
            if je.type is JointType.REVOLUTE:
                W = self._axes(R, je.b, je.frame)
                v = np.arctan2(np.einsum("pi,pi->p", U[:, 2], W[:, 1]), np.einsum("pi,pi->p", U[:, 1], W[:, 1])) + je.reference
                near = previous[:, k] if previous is not None else je.reference
                v = v + 2 * np.pi * np.round((near - v) / (2 * np.pi))
                jac[:, k] = np.einsum("pci,pi->pc", omega, U[:, 0]) * (mb.astype(float) - ma)
            else:
                xa = self._place(R, t, je.a, je.pa)
                xb = self._place(R, t, je.b, je.pb)
                d = xb - xa
                u = U[:, 0]
                dd = self.point_velocity(omega, v0, xb, je.b) - self.point_velocity(omega, v0, xa, je.a)
                du = cross(omega, u[:, None, :]) * ma[..., None]
                v = np.einsum("pi,pi->p", u, d) + je.reference
                jac[:, k] = np.einsum("pci,pi->pc", du, d) + np.einsum("pi,pci->pc", u, dd)
            vals[:, k] = v
        return vals, jac

    def tcp(self, R, t, omega, v0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """TCP position (P, 3), rotation of its body (P, 3, 3) and the
        Jacobian (P, 6, n) of [position; small rotation]."""
        assert self.mech.tcp is not None
        body, p = self.mech.tcp
        P = R.shape[0]
        x = self._place(R, t, body, p)
        Rb = R[:, body]
        J = np.zeros((P, 6, self.n))
        J[:, :3] = np.swapaxes(self.point_velocity(omega, v0, x, body), 1, 2)
        J[:, 3:] = np.swapaxes(omega * self.moves[:, body][None, :, None], 1, 2)
        return x, Rb, J
