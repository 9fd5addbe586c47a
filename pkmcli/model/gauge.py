"""Idle spins gauged out: a chain of bodies free to turn about the line
through two ball joints (a rod between two spherical joints, a hexapod leg
with a ball at each end), moving neither an actuated joint nor the TCP, is
held by making one of those ball joints hold the spin.

The convention (the same for every path: the exact pose solver, the
batched kinematics, the compiled condensation and OpenSees): each spin is
held at the first spherical joint of the file that it turns, which becomes
a universal joint for one spin through it (its cross normal to the spin
axis ``d``: ``e1``, carried by the first body, along the joint's main
relative rotation normal to ``d`` under the robot's own motions in the
file's configuration, ``e2 = d × e1`` by the second body), a revolute about
their normal for two spins, a fixed joint for three.

It is exact for the stiffness: with the idle motions N and the gauge's
rows G, G N is invertible, so projecting the equilibrium onto N makes the
gauge's multipliers vanish when no load works on N (the chain is loaded
only through joint points on its line); only the orientation of a section
that is not round (Iy ≠ Iz) follows the convention. It is not applied
where that does not hold: a spin that strains a joint spring. A point or a
file load on a gauged chain is analysed on the structure without the
gauge (:meth:`Gauged.touches`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pkmcli.fem.frames import unit
from pkmcli.model.mechanism import GROUND, Mechanism, mobility, rank
from pkmcli.model.structure import FREE_DIRECTIONS, DirectionState, JointType, Structure

#: Relative size of a motion that counts as none (null-space basis entries
#: are of order one).
MOTION_TOL = 1e-9


@dataclass(frozen=True)
class Spin:
    """One gauged idle spin: about ``axis`` (world, the file's configuration)
    at spherical joint ``joint``; ``bodies``: the chain that spins."""

    joint: str
    axis: np.ndarray
    bodies: tuple[str, ...]


@dataclass(frozen=True)
class Gauged:
    """The structure to solve (``structure``, gauged) and its ``spins``;
    ``file_mechanism``: the file's own mechanism, where the search built it."""

    structure: Structure
    spins: tuple[Spin, ...]
    file_mechanism: Mechanism | None = None

    def touches(self, bodies) -> bool:
        """Whether any of ``bodies`` belongs to a gauged chain."""
        return any(b in s.bodies for s in self.spins for b in bodies)


def _cross_frame(d: np.ndarray, swing: np.ndarray) -> np.ndarray:
    """Rows e1, e2, e1 × e2 = d: the universal joint's frame for a spin about
    ``d``, its first axis along the joint's main relative rotation under
    the robot's own motions (``swing`` (m, 3), one per motion) normal to
    ``d``, so that the joint turns about that axis and its cross keeps the
    spin's direction; ``unit(d × z)`` (``unit(d × x)`` near z) where they
    do not turn it."""
    d = unit(d)
    normal = swing - np.outer(swing @ d, d)
    _, sv, Vt = np.linalg.svd(normal.reshape(-1, 3))
    if sv.size and sv[0] > MOTION_TOL:
        e1 = Vt[0]
    else:
        e1 = np.cross(d, [0.0, 0.0, 1.0])
        if np.linalg.norm(e1) < 0.1:
            e1 = np.cross(d, [1.0, 0.0, 0.0])
    e1 = unit(e1 - (e1 @ d) * d)
    return np.array([e1, np.cross(d, e1), d])


def _scaled_back(mech: Mechanism, basis: np.ndarray) -> np.ndarray:
    """(k, nb, 6) motions from a basis (6·nb, k) of the scaled variables
    (δt / L, δφ): per body δt (m) and δφ (rad)."""
    out = basis.T.reshape(-1, mech.nb, 6).copy()
    out[:, :, :3] *= mech.length
    return out


def _motions(mech: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    """The idle motions and the robot's own motions (the closures' other
    free motions) in the file's configuration, each (k, nb, 6)."""
    idle = mobility(mech).idle
    _, J, what = mech.closure(mech.reference())
    free = rank(mech.scale(J, np.array([k for _, k in what], dtype=bool)))[1]
    if idle.shape[1]:
        q, _ = np.linalg.qr(idle)
        free = free - q @ (q.T @ free)
        _, sv, Vt = np.linalg.svd(free.T, full_matrices=False)
        free = Vt[sv > MOTION_TOL * max(sv.max(initial=0.0), 1.0)].T
    return _scaled_back(mech, idle), _scaled_back(mech, free)


def _relative(mech: Mechanism, modes: np.ndarray, je) -> np.ndarray:
    """(k, 6) the relative motion of joint ``je``'s two ends under each mode,
    in world axes: translation at the joint point, rotation."""
    def end(body, p):
        if body == GROUND:
            return np.zeros((modes.shape[0], 6))
        m = modes[:, body]
        return np.concatenate([m[:, :3] + np.cross(m[:, 3:], p - mech.centres[body]), m[:, 3:]], axis=1)

    return end(je.b, je.pb) - end(je.a, je.pa)


def _strains_a_spring(mech: Mechanism, modes: np.ndarray) -> bool:
    """Whether some idle motion moves a joint along a direction with a spring."""
    for je in mech.joints:
        joint = mech.structure.joints[je.name]
        elastic = list(joint.elastic)
        if not elastic:
            continue
        rel = _relative(mech, modes, je)
        local = np.concatenate([rel[:, :3] @ je.frame.T / mech.length, rel[:, 3:] @ je.frame.T], axis=1)
        if np.abs(local[:, elastic]).max(initial=0.0) > MOTION_TOL:
            return True
    return False


def _held_joint(structure: Structure, name: str, held: np.ndarray, swing: np.ndarray) -> Structure:
    """``structure`` with spherical joint ``name`` holding the relative
    rotations along the rows of ``held`` (r, 3): a universal joint for one
    direction (see :func:`_cross_frame` for ``swing``), a revolute about
    their normal for two, fixed for three."""
    joint = structure.joints[name]
    r = held.shape[0]
    if r == 1:
        kind, frame = JointType.UNIVERSAL, _cross_frame(held[0], swing)
    elif r == 2:
        kind, frame = JointType.REVOLUTE, np.array([unit(np.cross(held[0], held[1])), held[0], held[1]])
        frame[2] = np.cross(frame[0], frame[1])
    else:
        kind, frame = JointType.FIXED, np.eye(3)
    states = tuple(DirectionState.FREE if d in FREE_DIRECTIONS[kind] else DirectionState.HELD for d in range(6))
    gauged = dataclasses.replace(joint, type=kind, frame=frame, states=states, stiffness=np.zeros(6))
    return dataclasses.replace(structure, joints={**structure.joints, name: gauged})


def _spinning(mech: Mechanism, mode: np.ndarray) -> tuple[str, ...]:
    amp = np.abs(mode[:, 3:]).max(axis=1) * mech.length + np.abs(mode[:, :3]).max(axis=1)
    return tuple(mech.bodies[i] for i in np.flatnonzero(amp > MOTION_TOL * amp.max()))


def gauge(structure: Structure) -> Gauged:
    """``structure`` with its idle spins gauged (see the module doc); the
    structure itself where it has none, or where a spin strains a spring."""
    balls = [n for n, j in structure.joints.items()
             if j.type is JointType.SPHERICAL and all(s is DirectionState.FREE for s in j.states[3:])]
    if not balls:
        return Gauged(structure, ())
    mech = Mechanism(structure)
    modes, own = _motions(mech)
    if modes.shape[0] == 0 or _strains_a_spring(mech, modes):
        return Gauged(structure, (), mech)
    spins: list[Spin] = []
    joints = {je.name: je for je in mech.joints}
    for name in balls:
        if modes.shape[0] == 0:
            break
        if name not in joints:  # between two ground bodies: it moves nothing
            continue
        rel = _relative(mech, modes, joints[name])[:, 3:]
        _, sv, Vt = np.linalg.svd(rel)
        r = int(np.sum(sv > MOTION_TOL * max(sv.max(initial=0.0), 1.0)))
        if r == 0:
            continue
        # holding the relative rotations along Vt[:r] removes exactly the r
        # idle motions that turn the joint (its rows are independent on
        # them: Vt[:r] relᵀ has rank r) and no other motion; the idle
        # motions left are the combinations that do not turn it there
        for k in range(r):
            mode = np.einsum("k,kbs->bs", rel @ Vt[k], modes)
            spins.append(Spin(name, Vt[k].copy(), _spinning(mech, mode)))
        structure = _held_joint(structure, name, Vt[:r], _relative(mech, own, joints[name])[:, 3:])
        keep = np.linalg.svd(Vt[:r] @ rel.T)[2][r:]
        modes = np.einsum("jk,kbs->jbs", keep, modes)
    return Gauged(structure, tuple(spins), mech)
