"""Global assembly with scipy.sparse (eq. 6, 16, 18–23).

Nodes of ground bodies are held in all 6 DOF; their DOFs are eliminated
from the system, so a relation to the ground keeps only the other node's
columns. No dense global matrix is formed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from pkmcli.fem.beam import beam_stiffness_local
from pkmcli.fem.graph import NodeGraph


@dataclass(frozen=True)
class LinearSystem:
    """``K ΔX = F`` subject to ``A ΔX = 0`` over the free DOFs.

    Attributes
    ----------
    K : (n, n) CSR stiffness, SI. A : (m, n) CSR relation rows.
    F : (n,) nodal loads. dof_index : (6·nodes,) index of each node DOF in
    the free DOFs, −1 where held. free_dofs : (n,) the node DOF of each free
    DOF. row_relation, row_index : (m,) which relation and which of its
    rows each row of A is. row_nodes : (m, 2) the two nodes a row relates,
    −1 for a held (ground) node.
    """

    K: sp.csr_matrix
    A: sp.csr_matrix
    F: np.ndarray
    dof_index: np.ndarray
    free_dofs: np.ndarray
    row_relation: np.ndarray
    row_index: np.ndarray
    row_nodes: np.ndarray

    @property
    def n(self) -> int:
        return self.K.shape[0]


def dof_map(fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of every node DOF among the free DOFs (−1 if held), and the
    node DOF (6·node + d) of each free DOF."""
    held = np.repeat(np.asarray(fixed, dtype=bool), 6)
    free_dofs = np.flatnonzero(~held)
    index = np.full(held.size, -1, dtype=np.int64)
    index[free_dofs] = np.arange(free_dofs.size)
    return index, free_dofs


def _pair_dofs(nodes: np.ndarray) -> np.ndarray:
    """(k, 12) the node DOFs (6·node + d) of node pairs ``nodes`` (k, 2)."""
    return (6 * np.asarray(nodes, dtype=np.int64).reshape(-1, 2)[:, :, None] + np.arange(6)).reshape(-1, 12)


def _to_world(local: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Two-node matrices (e, 12, 12) from their local axes to world axes:
    ``Pᵀ k P`` with ``P = blockdiag(R, R, R, R)`` per element (frames
    (e, 3, 3), rows the local axes), 3×3 block by 3×3 block."""
    k = np.einsum("emi,exmyn,enj->exiyj", frames, local.reshape(-1, 4, 3, 4, 3), frames)
    return k.reshape(-1, 12, 12)


@lru_cache(maxsize=4096)
def _beam_local(E: float, G: float, A: float, Iy: float, Iz: float, J: float, L: float) -> np.ndarray:
    """:func:`~pkmcli.fem.beam.beam_stiffness_local`, computed once per
    element (read-only): a pose moves the elements, it does not change them."""
    k = beam_stiffness_local(E, G, A, Iy, Iz, J, L)
    k.flags.writeable = False
    return k


def _spring_local(stiffness: np.ndarray) -> np.ndarray:
    """(e, 12, 12) ``[[D, −D], [−D, D]]``, ``D = diag(stiffness)`` per spring
    (e, 6): a joint spring in its joint frame (eq. 42)."""
    D = np.einsum("ei,ij->eij", stiffness, np.eye(6))
    return np.block([[D, -D], [-D, D]])


def _stiffness(graph: NodeGraph, index: np.ndarray, n: int) -> sp.csr_matrix:
    """K: each element's 12×12 world-axes matrix on its two nodes' free DOFs
    (beams, then springs; the entries in that order, so that coincident
    ones are summed in that order)."""
    elements = graph.beams + graph.springs
    if not elements:
        return sp.csr_matrix((n, n))
    local = [_beam_local(b.E, b.G, b.A, b.Iy, b.Iz, b.J, b.length) for b in graph.beams]
    if graph.springs:
        local += list(_spring_local(np.array([s.stiffness for s in graph.springs], dtype=float)))
    blocks = _to_world(np.array(local), np.array([e.frame for e in elements]))
    g = index[_pair_dofs(np.array([e.nodes for e in elements]))]
    keep = (g[:, :, None] >= 0) & (g[:, None, :] >= 0)
    rows = np.broadcast_to(g[:, :, None], keep.shape)[keep]
    cols = np.broadcast_to(g[:, None, :], keep.shape)[keep]
    return sp.coo_matrix((blocks[keep], (rows, cols)), shape=(n, n)).tocsr()


def assemble(graph: NodeGraph) -> LinearSystem:
    """Assemble the stiffness, relation rows and loads of ``graph``."""
    index, free_dofs = dof_map(graph.fixed)
    n = free_dofs.size
    K = _stiffness(graph, index, n)

    rels = graph.relations
    counts = np.array([len(rel.rows) for rel in rels], dtype=np.int64)
    owner = np.repeat(np.arange(len(rels)), counts)
    which = np.concatenate([np.arange(c) for c in counts]) if rels else np.zeros(0, dtype=np.int64)
    coeff = np.concatenate([rel.rows for rel in rels]).reshape(-1, 12) if rels else np.zeros((0, 12))
    pairs = np.array([rel.nodes for rel in rels], dtype=np.int64).reshape(-1, 2)
    g = index[_pair_dofs(pairs)][owner]
    nz = (coeff != 0.0) & (g >= 0)
    kept = nz.any(axis=1)  # both ends held: nothing to relate
    row_of = np.cumsum(kept) - 1
    m = int(kept.sum())
    r, c = np.nonzero(nz & kept[:, None])
    A = sp.coo_matrix((coeff[r, c], (row_of[r], g[r, c])), shape=(m, n)).tocsr()
    ends = np.where(graph.fixed[pairs], -1, pairs)[owner[kept]]

    F = graph.loads.reshape(-1)[free_dofs].astype(float)
    return LinearSystem(
        K=K,
        A=A,
        F=F,
        dof_index=index,
        free_dofs=free_dofs,
        row_relation=owner[kept],
        row_index=which[kept],
        row_nodes=ends.reshape(-1, 2),
    )
