"""Joint relations, rigid-body relations and joint springs (eq. 7–12, 42).

Each function returns the coefficients acting on the 12 DOF
``[ΔX_a; ΔX_b]`` of a pair of nodes, ``ΔX = [u v w θx θy θz]``.
"""

from __future__ import annotations

import numpy as np

from pkmcli.fem.frames import skew


def joint_rows(frame: np.ndarray, directions: tuple[int, ...]) -> np.ndarray:
    """Rows (..., r, 12) holding node b to node a along joint-frame
    directions; ``frame`` (..., 3, 3).

    Direction d in 0–2 is the translation along ``frame[d]``, 3–5 the small
    rotation about ``frame[d-3]``. Row k reads
    ``e·(ΔX_b − ΔX_a) = 0`` on the translation or rotation part (eq. 7–8).
    The nodes are coincident, so no lever arm enters.
    """
    frame = np.asarray(frame, dtype=float)
    rows = np.zeros(frame.shape[:-2] + (len(directions), 12))
    for k, d in enumerate(directions):
        e = frame[..., d % 3, :]
        off = 0 if d < 3 else 3
        rows[..., k, off : off + 3] = -e
        rows[..., k, 6 + off : 6 + off + 3] = e
    return rows


def rigid_rows(p_slave: np.ndarray, p_master: np.ndarray) -> np.ndarray:
    """Rows (..., 6, 12) tying a slave node to a master node of one rigid
    body, positions (..., 3).

    With r = P_slave − P_master (eq. 9–12):
    ``δ_s − δ_m = 0`` and ``dP_s − dP_m − δ_m × r = 0``.
    Node order in the 12 columns: ``[slave, master]``.
    """
    r = np.asarray(p_slave, dtype=float) - np.asarray(p_master, dtype=float)
    rows = np.zeros(r.shape[:-1] + (6, 12))
    eye = np.eye(3)
    rows[..., 0:3, 0:3] = eye
    rows[..., 0:3, 6:9] = -eye
    rows[..., 0:3, 9:12] = skew(r)  # −δ_m × r = r × δ_m = skew(r) δ_m
    rows[..., 3:6, 3:6] = eye
    rows[..., 3:6, 9:12] = -eye
    return rows


def spring_matrix(frame: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """12×12 world-axes matrix ``[[k, −k], [−k, k]]`` of a joint spring,
    ``k = Tᵀ diag(stiffness) T``, ``T = blockdiag(frame, frame)`` (eq. 42).

    ``stiffness`` (6,) in N/m and N·m/rad along the joint-frame directions.
    """
    t = np.kron(np.eye(2), frame)
    k = t.T @ np.diag(np.asarray(stiffness, dtype=float)) @ t
    return np.block([[k, -k], [-k, k]])
