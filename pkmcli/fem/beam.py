"""Euler–Bernoulli 3D beam element (the paper's eq. 2 and 4–5).

Local frame: x from node 1 to node 2, y and z the section's principal axes.
``I_z`` governs bending in the local x–y plane (v, θz), ``I_y`` bending in
the local x–z plane (w, θy). Shear deformation is neglected.
"""

from __future__ import annotations

import numpy as np


def beam_stiffness_local(
    E: float, G: float, A: float, Iy: float, Iz: float, J: float, L: float
) -> np.ndarray:
    """12×12 stiffness of a beam in its local frame.

    DOF order ``[u1 v1 w1 θx1 θy1 θz1 u2 v2 w2 θx2 θy2 θz2]``; units N/m,
    N, N·m/rad in the corresponding blocks.

    Parameters
    ----------
    E, G : Young's and shear moduli (Pa).
    A : area (m²). Iy, Iz : second moments about local y and z (m⁴).
    J : torsion constant (m⁴). L : length (m).
    """
    k = np.zeros((12, 12))
    ea = E * A / L
    gj = G * J / L
    k[np.ix_([0, 6], [0, 6])] = ea * np.array([[1.0, -1.0], [-1.0, 1.0]])
    k[np.ix_([3, 9], [3, 9])] = gj * np.array([[1.0, -1.0], [-1.0, 1.0]])
    # bending in x–y: (v1, θz1, v2, θz2)
    c = E * Iz / L**3
    k[np.ix_([1, 5, 7, 11], [1, 5, 7, 11])] = c * np.array(
        [
            [12.0, 6 * L, -12.0, 6 * L],
            [6 * L, 4 * L**2, -6 * L, 2 * L**2],
            [-12.0, -6 * L, 12.0, -6 * L],
            [6 * L, 2 * L**2, -6 * L, 4 * L**2],
        ]
    )
    # bending in x–z: (w1, θy1, w2, θy2); θy = -dw/dx flips the coupling signs
    c = E * Iy / L**3
    k[np.ix_([2, 4, 8, 10], [2, 4, 8, 10])] = c * np.array(
        [
            [12.0, -6 * L, -12.0, -6 * L],
            [-6 * L, 4 * L**2, 6 * L, 2 * L**2],
            [-12.0, 6 * L, 12.0, 6 * L],
            [-6 * L, 2 * L**2, 6 * L, 4 * L**2],
        ]
    )
    return k


def to_world(k_local: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Rotate a 12×12 two-node matrix to world axes: ``Pᵀ k P`` with
    ``P = blockdiag(R, R, R, R)`` (eq. 4–5).

    ``frame`` is (3, 3) with rows the local axes in world coordinates.
    """
    p = np.kron(np.eye(4), frame)
    return p.T @ k_local @ p


def beam_factor(E: float, G: float, A: float, Iy: float, Iz: float, J: float, L: float) -> np.ndarray:
    """(6, 12) ``B`` with ``Bᵀ B`` equal to :func:`beam_stiffness_local`:
    one row per independent deformation of the element (stretch, twist, and
    per bending plane the sum and the difference of the end rotations
    measured from the chord), so the element is assembled as a Gram matrix.

    With chord rotation ψ = (v2 − v1)/L and end rotations φi = θi − ψ the
    bending energy is ``(EI/L)(3/2 (φ1+φ2)² + 1/2 (φ1−φ2)²)``.
    """
    B = np.zeros((6, 12))
    B[0, [0, 6]] = np.sqrt(E * A / L) * np.array([-1.0, 1.0])
    B[1, [3, 9]] = np.sqrt(G * J / L) * np.array([-1.0, 1.0])
    # x–y plane (v, θz): φ1 + φ2 = θz1 + θz2 − 2(v2 − v1)/L
    B[2, [1, 5, 7, 11]] = np.sqrt(3 * E * Iz / L) * np.array([2 / L, 1.0, -2 / L, 1.0])
    B[3, [5, 11]] = np.sqrt(E * Iz / L) * np.array([1.0, -1.0])
    # x–z plane (w, θy), θy = −dw/dx: φ1 + φ2 = θy1 + θy2 + 2(w2 − w1)/L
    B[4, [2, 4, 8, 10]] = np.sqrt(3 * E * Iy / L) * np.array([-2 / L, 1.0, 2 / L, 1.0])
    B[5, [4, 10]] = np.sqrt(E * Iy / L) * np.array([1.0, -1.0])
    return B
