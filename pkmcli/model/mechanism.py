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

import numpy as np

from pkmcli.fem.frames import cross, echelon_basis, exp_rotation, extent, log_rotation, skew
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
        self.length = extent([p for b in structure.bodies.values() for p in b.points.values()])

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

    # -- placements --------------------------------------------------------------
    def reference(self) -> Pose:
        return Pose(np.tile(np.eye(3), (self.nb, 1, 1)), np.zeros((self.nb, 3)))

    def placements(self, pose: Pose) -> dict[str, Placement]:
        return {n: Placement(pose.R[i], pose.t[i]) for i, n in enumerate(self.bodies)}

    def update(self, pose: Pose, delta: np.ndarray) -> Pose:
        """Pose after the increments ``delta`` (6·nb,) = [δt, δφ] per body."""
        d = delta.reshape(self.nb, 6)
        R = np.empty_like(pose.R)
        t = np.empty_like(pose.t)
        for i in range(self.nb):
            E = exp_rotation(d[i, 3:])
            o = pose.R[i] @ self.centres[i] + pose.t[i]
            R[i] = E @ pose.R[i]
            t[i] = E @ (pose.t[i] - o) + o + d[i, :3]
        return Pose(R, t)

    def _place(self, pose: Pose, body: int, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World point and its lever arm from the body's centre."""
        if body == GROUND:
            return p.copy(), np.zeros(3)
        x = pose.R[body] @ p + pose.t[body]
        o = pose.R[body] @ self.centres[body] + pose.t[body]
        return x, x - o

    def _axes(self, pose: Pose, body: int, frame: np.ndarray) -> np.ndarray:
        return frame if body == GROUND else frame @ pose.R[body].T

    # -- equations ----------------------------------------------------------------
    def closure(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, list[tuple[str, bool]]]:
        """Residuals (e,) and Jacobian (e, 6·nb) of all joint equations, and
        for each equation (joint name, is a length)."""
        rows, res, what = [], [], []
        for je in self.joints:
            r, J, kinds = self._joint(pose, je)
            rows.append(J)
            res.append(r)
            what += [(je.name, k) for k in kinds]
        for je in self.joints:  # mimic couplings: value = k · value(master) + c
            if je.mimic is not None:
                master = self._by_name[je.mimic[0]]
                v, row = self.joint_value(pose, je, je.reference)
                vm, row_m = self.joint_value(pose, master, master.reference)
                k, c = je.mimic[1], je.mimic[2]
                res.append(np.array([v - k * vm - c]))
                rows.append((row - k * row_m)[None, :])
                what.append((je.name, je.type is JointType.PRISMATIC))
        n = 6 * self.nb
        if not rows:
            return np.zeros(0), np.zeros((0, n)), []
        return np.concatenate(res), np.vstack(rows), what

    def _joint(self, pose: Pose, je: JointEq):
        n = 6 * self.nb
        xa, ra = self._place(pose, je.a, je.pa)
        xb, rb = self._place(pose, je.b, je.pb)
        U = self._axes(pose, je.a, je.frame)
        W = self._axes(pose, je.b, je.frame)
        d = xb - xa
        res, rows, kinds = [], [], []

        def row() -> np.ndarray:
            return np.zeros(n)

        if len(je.trans) == 3:
            for k in range(3):
                J = row()
                e = np.eye(3)[k]
                if je.b != GROUND:
                    J[6 * je.b : 6 * je.b + 3] = e
                    J[6 * je.b + 3 : 6 * je.b + 6] = cross(rb, e)
                if je.a != GROUND:
                    J[6 * je.a : 6 * je.a + 3] = -e
                    J[6 * je.a + 3 : 6 * je.a + 6] = -cross(ra, e)
                res.append(d[k])
                rows.append(J)
                kinds.append(True)
        else:
            for k in je.trans:
                res.append(U[k] @ d)
                rows.append(self._projection_row(je, U[k], d, ra, rb))
                kinds.append(True)
        for i, j in je.rots:
            c = cross(U[i], W[j])
            J = row()
            if je.a != GROUND:
                J[6 * je.a + 3 : 6 * je.a + 6] = c
            if je.b != GROUND:
                J[6 * je.b + 3 : 6 * je.b + 6] = -c
            res.append(U[i] @ W[j])
            rows.append(J)
            kinds.append(False)
        return np.array(res), np.array(rows).reshape(-1, n), kinds

    def joint_value(self, pose: Pose, je: JointEq, previous: float | None = None) -> tuple[float, np.ndarray]:
        """Value (rad or m, reference included) of a revolute or prismatic
        joint and its Jacobian row (6·nb,). Angles are unwrapped to be
        nearest ``previous``."""
        U = self._axes(pose, je.a, je.frame)
        if je.type is JointType.REVOLUTE:
            J = np.zeros(6 * self.nb)
            W = self._axes(pose, je.b, je.frame)
            theta = float(np.arctan2(U[2] @ W[1], U[1] @ W[1])) + je.reference
            if previous is not None:
                theta += 2 * np.pi * np.round((previous - theta) / (2 * np.pi))
            if je.b != GROUND:
                J[6 * je.b + 3 : 6 * je.b + 6] = U[0]
            if je.a != GROUND:
                J[6 * je.a + 3 : 6 * je.a + 6] = -U[0]
            return theta, J
        xa, ra = self._place(pose, je.a, je.pa)
        xb, rb = self._place(pose, je.b, je.pb)
        d = xb - xa
        return float(U[0] @ d) + je.reference, self._projection_row(je, U[0], d, ra, rb)

    def _projection_row(self, je: JointEq, u: np.ndarray, d: np.ndarray, ra: np.ndarray, rb: np.ndarray) -> np.ndarray:
        """Jacobian row (6·nb,) of ``u·(x_b − x_a)`` with ``u`` carried by
        body a: lever arms ``ra``, ``rb`` from the bodies' centres."""
        J = np.zeros(6 * self.nb)
        if je.b != GROUND:
            J[6 * je.b : 6 * je.b + 3] = u
            J[6 * je.b + 3 : 6 * je.b + 6] = cross(rb, u)
        if je.a != GROUND:
            J[6 * je.a : 6 * je.a + 3] = -u
            J[6 * je.a + 3 : 6 * je.a + 6] = -cross(ra, u) + cross(u, d)
        return J

    def tcp_pose(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """TCP task coordinates (6,) = position and rotation vector of its
        body, and the Jacobian (6, 6·nb) of [position; small rotation]."""
        body, p = self.tcp
        x, r = self._place(pose, body, p)
        J = np.zeros((6, 6 * self.nb))
        if body == GROUND:
            return np.concatenate([x, np.zeros(3)]), J, np.eye(3)
        J[0:3, 6 * body : 6 * body + 3] = np.eye(3)
        J[0:3, 6 * body + 3 : 6 * body + 6] = -skew(r)
        J[3:6, 6 * body + 3 : 6 * body + 6] = np.eye(3)
        return np.concatenate([x, log_rotation(pose.R[body])]), J, pose.R[body]

    # -- rank ------------------------------------------------------------------
    def scale(self, J: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Dimensionless Jacobian: length rows / L, δt columns · L."""
        Js = J.copy()
        Js[lengths] /= self.length
        cols = (np.arange(Js.shape[1]) % 6) < 3
        Js[:, cols] *= self.length
        return Js


def rank(J: np.ndarray, tol: float = 1e-9) -> tuple[int, np.ndarray]:
    """Numerical rank of ``J`` and an orthonormal basis (n, k) of its null
    space (SVD, relative tolerance ``tol``)."""
    n = J.shape[1]
    if J.shape[0] == 0:
        return 0, np.eye(n)
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    r = int(np.sum(s > tol * max(s[0], 1e-300))) if s.size else 0
    return r, Vt[r:].T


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
    rows, ln = [Js], []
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
