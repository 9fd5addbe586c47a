"""The joint-coordinate model as flat arrays for compiled code: the table
view of :class:`~pkmcli.model.kinematics.TreeKinematics` that the kernel
(:mod:`pkmcli.engine.kernels.kinematics`) reads instead of the model's
own structures."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from pkmcli.model.mechanism import Mechanism
from pkmcli.model.structure import JointType


@dataclass(frozen=True)
class KinematicsTable:
    """The constants of the joint-coordinate equations as flat arrays, for
    compiled code (:mod:`pkmcli.engine.kernels.kinematics`): the numbers of
    :class:`~pkmcli.model.kinematics.TreeKinematics`, built once by :attr:`TreeKinematics.table <pkmcli.model.kinematics.TreeKinematics.table>`.

    Bodies are indices with the ground as ``nb``; points in m and axes
    (unit vectors) in the reference coordinates of the body named beside
    them; integer arrays int64, flags bool, the rest float64. J tree
    joints, n coordinates, C closing joints, k ball joints, na actuated
    joints.
    """

    nb: int
    j_parent: np.ndarray  #: (J,) parent body, the joints in an order that places parents first
    j_child: np.ndarray  #: (J,) child body
    j_forward: np.ndarray  #: (J,) bool: the parent is the joint's body 1
    j_o: np.ndarray  #: (J, 3) joint point (m, body 1)
    j_first: np.ndarray  #: (J,) its first column in theta
    j_ntrans: np.ndarray  #: (J,) its translation coordinates (0 to 3)
    j_trans: np.ndarray  #: (J, 3, 3) their axes (rows, zero padding)
    j_nrot: np.ndarray  #: (J,) scalar rotations: 0, 1 or 2 (0 for a ball)
    j_rot: np.ndarray  #: (J, 2, 3) their axes (rows)
    j_ball: np.ndarray  #: (J,) index of its ball rotation, or −1
    c_carrier: np.ndarray  #: (n,) per coordinate: the body carrying its axis
    c_axis: np.ndarray  #: (n, 3) the axis
    c_sign: np.ndarray  #: (n,) −1 where the tree runs from the joint's body 2 to its body 1
    c_body2: np.ndarray  #: (n,) the body of its pivot
    c_pivot: np.ndarray  #: (n, 3) the pivot (m)
    c_rot: np.ndarray  #: (n,) bool: a rotation (else a translation)
    moves: np.ndarray  #: (n, nb + 1) bool: coordinate c moves body b
    k_a: np.ndarray  #: (C,) per closing joint, in the order of closure()'s rows: its body a
    k_b: np.ndarray  #: (C,) its body b
    k_pa: np.ndarray  #: (C, 3) its point on a (m)
    k_pb: np.ndarray  #: (C, 3) its point on b (m)
    k_frame: np.ndarray  #: (C, 3, 3) its axes (rows)
    k_full: np.ndarray  #: (C,) the first of its 3 point rows, or −1
    k_trans: np.ndarray  #: (C, 3, 2) (row, axis m) of its held translations, row −1 padding
    k_rots: np.ndarray  #: (C, 3, 3) (row, axis i of a, axis j of b) of its held rotations, row −1 padding
    rows: int  #: closure rows
    tcp_body: int  #: the TCP's body (nb without a TCP)
    tcp_point: np.ndarray  #: (3,) the TCP on it (m)
    u_theta: np.ndarray  #: state update: theta[u_theta] += delta[u_coords]
    u_coords: np.ndarray
    b_index: np.ndarray  #: (k,) per ball joint: its rotation in the state
    b_col: np.ndarray  #: (k,) its first coordinate
    b_frame: np.ndarray  #: (k, 3, 3) its axes (rows)
    q_revolute: np.ndarray  #: (na,) bool per actuated joint: revolute (else prismatic)
    q_a: np.ndarray  #: (na,) its body a
    q_b: np.ndarray  #: (na,) its body b
    q_pa: np.ndarray  #: (na, 3) its point on a (m)
    q_pb: np.ndarray  #: (na, 3) its point on b (m)
    q_frame: np.ndarray  #: (na, 3, 3) its axes (rows)
    q_ref: np.ndarray  #: (na,) its value in the file's configuration (rad or m)


def i64(x) -> np.ndarray:
    """``x`` as a flat int64 array."""
    return np.array(x, dtype=np.int64).reshape(-1)


def v3(x) -> np.ndarray:
    """``x`` as float rows of three."""
    return np.array(x, dtype=float).reshape(-1, 3)


def joint_columns(joints: Sequence, body: Callable[[int], int]) -> dict[str, Any]:
    """The columns ``j_*`` of the :class:`KinematicsTable` of tree joints
    (:class:`~pkmcli.model.kinematics.TreeJoint`); ``body`` maps a body
    index to the table's (the ground to ``nb``)."""
    J = len(joints)
    trans = np.zeros((J, 3, 3))
    rot = np.zeros((J, 2, 3))
    for k, tj in enumerate(joints):
        for i, d in enumerate(tj.trans):
            trans[k, i] = tj.frame[d]
        if tj.ball < 0:
            for i, d in enumerate(tj.rot_axes):
                rot[k, i] = tj.frame[d]
    return dict(
        j_parent=i64([body(tj.parent) for tj in joints]), j_child=i64([body(tj.child) for tj in joints]),
        j_forward=np.array([tj.parent == tj.body1 for tj in joints], dtype=np.bool_),
        j_o=v3([tj.o for tj in joints]), j_first=i64([tj.first for tj in joints]),
        j_ntrans=i64([len(tj.trans) for tj in joints]), j_trans=trans,
        j_nrot=i64([0 if tj.ball >= 0 else len(tj.rot_axes) for tj in joints]), j_rot=rot,
        j_ball=i64([tj.ball for tj in joints]),
    )


def closure_columns(groups: Sequence, body: Callable[[int], int]) -> dict[str, Any]:
    """The columns ``k_*`` and ``rows`` of the :class:`KinematicsTable` of
    closing joints grouped by their equations (the groups of
    :meth:`TreeKinematics.closure <pkmcli.model.kinematics.TreeKinematics.closure>`),
    in its row order: by group, then its rows."""
    rows = 0
    a, b, pa, pb, frame, full, ktrans, krots = ([] for _ in range(8))
    for g in groups:
        k = g.a.size
        first_full = rows if g.full else -1
        rows += 3 * k if g.full else 0
        trans_rows = [rows + m_i * k for m_i in range(len(g.trans))]
        rows += k * len(g.trans)
        rot_rows = [rows + r_i * k for r_i in range(len(g.rots))]
        rows += k * len(g.rots)
        for jj in range(k):
            a.append(body(g.a[jj]))
            b.append(body(g.b[jj]))
            pa.append(g.pa[jj])
            pb.append(g.pb[jj])
            frame.append(g.frame[jj])
            full.append(-1 if first_full < 0 else first_full + 3 * jj)
            t = np.full((3, 2), -1, dtype=np.int64)
            for m_i, m in enumerate(g.trans):
                t[m_i] = (trans_rows[m_i] + jj, m)
            ktrans.append(t)
            r = np.full((3, 3), -1, dtype=np.int64)
            for r_i, (i, j) in enumerate(g.rots):
                r[r_i] = (rot_rows[r_i] + jj, i, j)
            krots.append(r)
    return dict(
        k_a=i64(a), k_b=i64(b), k_pa=v3(pa), k_pb=v3(pb), k_frame=np.array(frame, dtype=float).reshape(-1, 3, 3),
        k_full=i64(full), k_trans=np.array(ktrans, dtype=np.int64).reshape(-1, 3, 2),
        k_rots=np.array(krots, dtype=np.int64).reshape(-1, 3, 3), rows=rows,
    )


def actuated_columns(mech: Mechanism, body: Callable[[int], int]) -> dict[str, Any]:
    """The columns ``tcp_*`` and ``q_*`` of the :class:`KinematicsTable`:
    ``mech``'s TCP and actuated joints."""
    act = mech.actuated
    tcp_body, tcp_point = (mech.nb, np.zeros(3)) if mech.tcp is None else \
        (body(mech.tcp[0]), np.asarray(mech.tcp[1], float))
    return dict(
        tcp_body=int(tcp_body), tcp_point=tcp_point,
        q_revolute=np.array([je.type is JointType.REVOLUTE for je in act], dtype=np.bool_),
        q_a=i64([body(je.a) for je in act]), q_b=i64([body(je.b) for je in act]),
        q_pa=v3([je.pa for je in act]), q_pb=v3([je.pb for je in act]),
        q_frame=np.array([je.frame for je in act], dtype=float).reshape(-1, 3, 3),
        q_ref=np.array([je.reference for je in act], dtype=float),
    )
