"""Small rigid motions in words, for messages about free motions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pkmcli.fem.frames import echelon_basis


def amplitude(t: np.ndarray, w: np.ndarray, length: float) -> float:
    """Size of a small motion: the larger of its translation (m) and its
    rotation (rad) times a characteristic ``length`` (m)."""
    return max(float(np.abs(t).max(initial=0.0)), length * float(np.abs(w).max(initial=0.0)))


def describe_twist(t: np.ndarray, w: np.ndarray, at: np.ndarray, length: float) -> str:
    """A small rigid motion with translation ``t`` (3,) of point ``at`` (3,)
    and rotation ``w`` (3,), as "rotation about (axis) through (point) m"
    (with "with sliding along it" for a screw) or "translation along (u)"."""
    amp = amplitude(t, w, length)
    if length * np.linalg.norm(w) > 1e-3 * amp:
        axis = w / np.linalg.norm(w)
        through = at + np.cross(w, t) / (w @ w)
        text = "rotation about ({:.3f}, {:.3f}, {:.3f})".format(*(np.round(axis, 3) + 0.0))
        text += " through ({:.4g}, {:.4g}, {:.4g}) m".format(*(np.round(through, 6) + 0.0))
        if abs(float(axis @ t)) > 1e-3 * amp:
            text += " with sliding along it"
        return text
    u = t / np.linalg.norm(t)
    return "translation along ({:.3f}, {:.3f}, {:.3f})".format(*(np.round(u, 3) + 0.0))


#: Relative size of the part of a candidate motion outside the free motions
#: (or of its part not yet in the basis) below which it is in them.
SPAN_TOL = 1e-6


@dataclass(frozen=True)
class RigidMotion:
    """A rigid motion of the moving nodes: translation ``translation`` (3,)
    of the point ``at`` (3,) and rotation ``rotation`` (3,)."""

    translation: np.ndarray
    rotation: np.ndarray
    at: np.ndarray

    def describe(self, length: float) -> str:
        return describe_twist(self.translation, self.rotation, self.at, length)


@dataclass(frozen=True)
class MotionBasis:
    """A basis of a space of free motions: ``rigid`` motions of all the
    ``moving`` (N,) nodes together (translations along world axes, then
    rotations about world axes through nodes), and the ``rest`` (N, 6, k)
    that completes it (largest component 1 each)."""

    moving: np.ndarray
    rigid: tuple[RigidMotion, ...]
    rest: np.ndarray

    @property
    def size(self) -> int:
        return len(self.rigid) + self.rest.shape[2]


def _orth(X: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the column space of ``X`` (m, k)."""
    if X.shape[1] == 0:
        return X
    Q, s, _ = np.linalg.svd(X, full_matrices=False)
    return Q[:, s > 1e-8 * max(float(s.max()), 1e-300)]


class _Quotient:
    """The free motions ``modes`` modulo the motions ``ignore`` (both flat,
    rotations times a length), and the part of it a basis already has."""

    def __init__(self, modes: np.ndarray, ignore: np.ndarray):
        self.ignore = _orth(ignore)
        self.Q = _orth(self.reduce(modes))
        self.picked = np.zeros((self.Q.shape[1], 0))

    def reduce(self, X: np.ndarray) -> np.ndarray:
        return X - self.ignore @ (self.ignore.T @ X)

    def outside(self, X: np.ndarray) -> np.ndarray:
        """The part of the columns of ``X`` outside the free motions."""
        R = self.reduce(X)
        return R - self.Q @ (self.Q.T @ R)

    def take(self, c: np.ndarray) -> bool:
        """Add the free motion ``c`` to the basis if it is one and is
        independent of those taken."""
        size = np.linalg.norm(c)
        a = self.Q.T @ self.reduce(c)
        if np.linalg.norm(self.outside(c)) > SPAN_TOL * size:
            return False
        new = a - self.picked @ (self.picked.T @ a)
        if np.linalg.norm(new) <= SPAN_TOL * size:
            return False
        self.picked = np.column_stack([self.picked, new / np.linalg.norm(new)])
        return True

    def rest(self) -> np.ndarray:
        """The free motions (flat, (m, k − taken)) that complete the basis."""
        k, s = self.picked.shape
        if s == 0:
            return self.Q
        return self.Q @ np.linalg.svd(self.picked, full_matrices=True)[0][:, s:k]


def simple_basis(modes: np.ndarray, ignore: np.ndarray, positions: np.ndarray, length: float,
                 prefer: int = 0) -> MotionBasis:
    """A simple basis of the free motions ``modes`` (N, 6, k) of N nodes at
    ``positions`` (N, 3), m, modulo the motions ``ignore`` (N, 6, j) (idle
    ones, and those that need no stiffness): the rigid motions of all the
    moving nodes along and about the world axes that lie in them (a
    rotation's axis through a node, node ``prefer`` first), then the rest.

    ``length`` (m) makes rotations commensurable with translations.
    """
    N = positions.shape[0]
    scale = np.concatenate([np.ones(3), np.full(3, length)])

    def flat(X: np.ndarray) -> np.ndarray:
        return (X * scale[None, :, None]).reshape(6 * N, -1)

    space = _Quotient(flat(modes), flat(ignore))
    amp = np.abs(space.reduce(flat(modes))).reshape(N, 6, -1).max(axis=(1, 2))
    moving = amp > SPAN_TOL * max(float(amp.max(initial=0.0)), 1e-300)
    axes = np.eye(3)
    # T[:, j]: translation of the moving nodes along axis j; R[:, j]: their
    # rotation about axis j through the origin
    T = np.zeros((N, 6, 3))
    T[moving, :3, :] = axes
    R = np.zeros((N, 6, 3))
    R[moving, :3, :] = np.cross(axes[None, :, :], positions[moving][:, None, :]).transpose(0, 2, 1)
    R[moving, 3:, :] = axes
    T, R = flat(T), flat(R)
    rigid = [RigidMotion(axes[j], np.zeros(3), positions[prefer]) for j in range(3) if space.take(T[:, j])]
    order = np.concatenate([[prefer], np.delete(np.arange(N), prefer)])
    for j in range(3):
        p = _axis_node(space, R[:, j], T, np.cross(axes[j], positions[order]))
        if p is not None and space.take(R[:, j] - T @ np.cross(axes[j], positions[order[p]])):
            rigid.append(RigidMotion(np.zeros(3), axes[j], positions[order[p]]))
    rest = space.rest()
    if rest.shape[1]:
        rest = echelon_basis(rest)
        rest = rest / np.abs(rest).max(axis=0)
    rest = rest.reshape(N, 6, -1) / scale[None, :, None]
    return MotionBasis(moving, tuple(rigid), rest)


def _axis_node(space: _Quotient, Rj: np.ndarray, T: np.ndarray, v: np.ndarray) -> int | None:
    """The first of the points whose ``v`` (P, 3) (the axis cross the
    point) makes the rotation ``Rj − T v`` about an axis through it a free
    motion, or None: all points at once, by the Gram matrices of the
    rotation about the origin and the three translations."""
    B = np.column_stack([Rj, T])
    out = space.outside(B)
    coef = np.column_stack([np.ones(len(v)), -v])  # (P, 4): Rj − T v
    res = np.einsum("pi,ij,pj->p", coef, out.T @ out, coef)
    size = np.einsum("pi,ij,pj->p", coef, B.T @ B, coef)
    ok = np.flatnonzero(res <= SPAN_TOL**2 * size)
    return int(ok[0]) if ok.size else None
