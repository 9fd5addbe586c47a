"""Static condensation onto one node (eq. 24–31, 39–41).

The node's six DOFs are prescribed by six extra relation rows
``E x = u``; the multipliers of those rows are the forces needed to hold
the node, so six unit prescriptions give the condensed stiffness
``K_St = K_oo − K_oR K_RR⁻¹ K_Ro`` column by column, and loads elsewhere
give the condensed load ``F_St`` (eq. 31). This holds when the node carries
relations itself, and it stays defined when the node has free directions
(a ball-jointed apex cannot resist a moment: its stiffness there is zero).

A node that exact relations hold in some directions (a roller support, a
joint point, a plate pinned elsewhere) makes some of the six rows
dependent on the structure's own: the solver drops them, and the node
moves in the space ``M`` that the kept rows span. Its kept DOFs are then
coordinates ``a`` of ``M`` (``u = U a``, ``U`` the node's motion under
each unit prescription), the stiffness is known on ``M`` only (infinite
across it) and the compliance is ``C = U K_a⁻¹ Uᵀ``, which gives every
wrench a displacement with no component along the held directions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pkmcli.fem.assembly import LinearSystem
from pkmcli.fem.frames import echelon_basis
from pkmcli.fem.solve import KKTSolver

#: Condensed stiffness eigenvalue, in the solver's equilibrated units,
#: below which a direction of the node is free.
FREE_DIRECTION_TOL = 1e-12


class HeldPoint(Exception):
    """The node is held rigidly in all 6 of its directions: nothing at it
    can move, so it has no compliance to report (``ground``: it is a
    ground node; otherwise exact relations hold it)."""

    def __init__(self, ground: bool = False):
        self.ground = ground
        super().__init__("point is held rigidly")


@dataclass(frozen=True)
class Response:
    """Response to a load case: ``u`` (6,) of the node, ``x`` (n,) all free
    DOFs, ``lam`` (m,) the multipliers of the system's rows."""

    u: np.ndarray
    x: np.ndarray
    lam: np.ndarray


def held_directions(U: np.ndarray, length_scale: float) -> np.ndarray:
    """(6, 6 − r) unit vectors ``h`` with ``hᵀ u = 0`` for every motion
    ``u = U a`` of the node (``U`` (6, r)): the directions of the wrenches
    that its exact relations take, in reduced echelon form so that a
    roller's are DOF axes exactly.

    The complement is taken with rotations times ``length_scale`` (m), so
    that the numerical rank does not depend on the units.
    """
    r = U.shape[1]
    scale = np.concatenate([np.ones(3), np.full(3, length_scale)])
    Q = np.linalg.svd(scale[:, None] * U)[0]
    # h = S h_s: h_sᵀ (S U) = 0 is hᵀ U = 0
    H = echelon_basis(scale[:, None] * Q[:, r:])
    return H / np.linalg.norm(H, axis=0) if H.shape[1] else np.zeros((6, 0))


class Condensation:
    """The structure condensed onto one node.

    Attributes
    ----------
    stiffness : (6, 6) condensed stiffness, SI, world axes; NaN in the rows
        and columns of the DOFs that have a component along a held
        direction (the stiffness is infinite there, its entries undefined).
    held : (6, h) unit directions (see :func:`held_directions`) in which
        exact relations hold the node: it does not move along them.
    free : (6, k) unit directions in which the node has no stiffness.
    solver : the factorised system with the node held.
    """

    def __init__(self, system: LinearSystem, node: int, length_scale: float):
        self.system = system
        dofs = system.dof_index[6 * node + np.arange(6)]
        if np.any(dofs < 0):
            raise HeldPoint(ground=True)
        n, m = system.n, system.A.shape[0]
        E = sp.csr_matrix((np.ones(6), (np.arange(6), dofs)), shape=(6, n))
        A = sp.vstack([system.A, E]).tocsr()
        row_nodes = np.vstack([system.row_nodes, np.tile([node, -1], (6, 1))])
        rel = system.row_relation.max(initial=-1) + 1
        row_relation = np.concatenate([system.row_relation, np.full(6, rel)])
        rotational = (system.free_dofs % 6) >= 3
        # the six prescribing rows last: one the relations already imply is a
        # direction in which the point is held rigidly
        self.solver = KKTSolver(system.K, A, row_nodes, row_relation, length_scale, rotational,
                                gauge=True, last=6)
        keep = self.solver.kept[self.solver.kept >= m] - m
        if keep.size == 0:
            raise HeldPoint()
        self._m, self._keep = m, keep
        G = np.zeros((m + 6, keep.size))
        G[m + keep, np.arange(keep.size)] = 1.0
        unit = self.solver.solve(np.zeros((n, keep.size)), G)
        self._unit_x = unit.x
        self._unit_lam = unit.lam[:m]
        self._U, self.held = self._motions(unit.x[dofs], length_scale)
        Kp = -unit.lam[m + keep]
        self._Ka, self._free_a = self._split_free(0.5 * (Kp + Kp.T), self.solver.d[dofs[keep]])
        free = self._U @ self._free_a
        size = np.linalg.norm(free, axis=0)
        self.free = free / size
        self._free_a = self._free_a / size
        self.stiffness = self._world_stiffness()

    def _motions(self, U: np.ndarray, length_scale: float) -> tuple[np.ndarray, np.ndarray]:
        """The node's motion under each unit prescription (6, r), cleaned:
        exact on the prescribed DOFs, nothing along a held direction (the
        solve leaves round-off there); and the held directions (6, h)."""
        U = U.copy()
        U[self._keep] = np.eye(self._keep.size)
        H = held_directions(U, length_scale)
        if H.shape[1]:
            U -= H @ np.linalg.lstsq(H, U, rcond=None)[0]
        return U, H

    @staticmethod
    def _split_free(Kp: np.ndarray, dn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The stiffness ``Kp`` (r, r) in the kept coordinates with its free
        directions' round-off set to zero, and those directions (r, k),
        both judged in the solver's equilibrated units (``dn`` (r,))."""
        w, V = np.linalg.eigh(dn[:, None] * Kp * dn[None, :])
        is_free = w < FREE_DIRECTION_TOL * max(1.0, w.max())
        if not is_free.any():
            return Kp, np.zeros((Kp.shape[0], 0))
        # no stiffness at all there: zero, not round-off noise
        w = np.where(is_free, 0.0, w)
        Ks = (V * w) @ V.T
        return 0.5 * (Ks + Ks.T) / dn[:, None] / dn[None, :], dn[:, None] * V[:, is_free]

    def _world_stiffness(self) -> np.ndarray:
        """(6, 6) SI: the kept block where the DOF axes lie in the node's
        motions (there the kept coordinates are the DOFs themselves), NaN
        on the rows and columns of DOFs with a component along a held
        direction."""
        K = np.full((6, 6), np.nan)
        movable = np.flatnonzero(~np.any(self.held != 0.0, axis=1))
        # a movable DOF is never a dropped row (a dependency among the rows
        # involves held directions only); the filter guards round-off
        movable = movable[np.isin(movable, self._keep)]
        pos = np.searchsorted(self._keep, movable)
        K[np.ix_(movable, movable)] = self._Ka[np.ix_(pos, pos)]
        return K

    @property
    def compliance(self) -> np.ndarray | None:
        """(6, 6) ``U K_a⁻¹ Uᵀ`` (the inverse of the stiffness where the
        node is not held, zero along held directions), or None with free
        directions."""
        if self.free.shape[1]:
            return None
        C = self._U @ np.linalg.inv(self._Ka) @ self._U.T
        return 0.5 * (C + C.T)

    def motion(self, u: np.ndarray) -> np.ndarray:
        """All free DOFs (n,) or (n, k) when the node moves by ``u`` (6,)
        or (6, k), unloaded. Only ``u``'s kept DOFs count (the node's
        coordinates): a motion along a held DOF axis moves nothing."""
        return self._unit_x @ np.asarray(u)[self._keep]

    def respond(self, F: np.ndarray) -> Response:
        """The response to loads ``F`` (n,) over the free DOFs.

        Raises ValueError if the loads work on a free direction of the node.
        """
        g = np.zeros(self._m + 6)
        held = self.solver.solve(F, g)
        mu = held.lam[self._m + self._keep]  # force that holds the node: the condensed load
        Fa = self._free_a
        if Fa.shape[1]:
            along = Fa.T @ mu
            if np.abs(along).max() > 1e-9 * max(np.abs(mu).max(), 1e-300):
                raise ValueError("the load works on a free direction of the point")
            a = np.linalg.lstsq(self._Ka, mu, rcond=None)[0]
            a -= Fa @ (Fa.T @ a)
        else:
            a = np.linalg.solve(self._Ka, mu)
        return Response(u=self._U @ a, x=held.x + self._unit_x @ a, lam=held.lam[: self._m] + self._unit_lam @ a)
