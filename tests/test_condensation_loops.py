"""Condensation of components with closing relations (issue 18).

A rigid loop closed by exact joints restricts its component's tree unknowns
to the null space of the closing rows C, and the point's six DOFs are put
first. Both are eliminations with pivots chosen once, in the graph's own
geometry (:class:`pkmcli.fem.pivots.Pivots`): ``N = [−C_pp⁻¹ C_pf; I]``
and a 6×6 solve, per pose, instead of two SVDs. The condensed stiffness
does not depend on the basis: it equals the SVD basis' (orthonormal null
space, the point's DOFs by its pseudo-inverse), the exact Lagrange solve,
and the compiled kernel (:mod:`pkmcli.engine.kernels.condensation`) computes the same.
"""

import numpy as np
import pytest

import pkmcli
from pkmcli.engine.condensation import condensed_stiffness, kernel_tables
from pkmcli.fem import reduced
from pkmcli.fem.reduced import Geometry, geometry_of
from pkmcli.fem.trees import column_scale

from helpers import ROBOTS

CASES = ROBOTS.parent / "tests" / "cases"
#: Robots whose reduced model has closing relations, and offsets from the
#: file's actuated values of exact poses (None: a few hundred poses by the
#: batched forward kinematics): a parallel robot closed by rigid bodies, a
#: loop around the TCP's own node (its sphere locks it: its only pose is the
#: file's) and two hyper-static ones (rows that stay dependent: parallel
#: hinges; a revolute and a universal joint on one pair of nodes).
LOOPS = [(ROBOTS / "gough-stewart.yaml", None), (CASES / "hinge-loop.yaml", [0.0]),
         (CASES / "universal-turned.yaml", [0.0, 0.3, -0.4]),
         (CASES / "universal-drawn-turned.yaml", [0.0, 0.3, -0.4])]
#: Issue 6's agreement of two exact methods.
RTOL = 1e-10
#: Kernel against NumPy reference: as tests/test_compiled.py.
ROUND_OFF = 1e-11


def _relative(a, b) -> np.ndarray:
    """Per pose, the largest difference relative to the largest entry."""
    return np.abs(a - b).max(axis=(1, 2)) / np.abs(b).max(axis=(1, 2))


def _svd_basis(self, c, geo, M):
    """The basis by SVDs (what ReducedModel did before fixed pivots): an
    orthonormal null space of the closing rows, then the point's DOFs
    first by the pseudo-inverse of ``A = M_point N`` and A's null space."""
    cp = self.components[c]
    P, n = geo.positions.shape[0], cp.tree_size
    N = np.broadcast_to(np.diag(column_scale(cp, self.length)), (P, n, n))
    if cp.closures:
        Vt = np.linalg.svd(self._closure_matrix(c, geo, M))[2]
        N = N @ np.swapaxes(Vt[:, n - len(cp.pivots.free):], 1, 2)
    if cp.through_point:
        U, sv, Vt = np.linalg.svd(M[self.point] @ N)
        V = np.swapaxes(Vt, 1, 2)
        N = np.concatenate([N @ (V[:, :, :6] / sv[:, None, :]) @ np.swapaxes(U, 1, 2), N @ V[:, :, 6:]], axis=2)
    return N, np.ones(P, dtype=bool)


def _moved(geo: Geometry, rng, count: int) -> tuple[Geometry, np.ndarray, np.ndarray]:
    """Each geometry of ``geo`` moved rigidly (ground included) in
    ``count`` random ways: new geometries of the same graph, whose loops'
    rows are no longer aligned with the axes; also the rotations (P', 3, 3)
    and which geometry of ``geo`` each one moves."""
    R = np.linalg.qr(rng.normal(size=(count, 3, 3)))[0]
    R[:, :, 0] *= np.sign(np.linalg.det(R))[:, None]  # turns, not reflections
    P = geo.positions.shape[0]
    i = np.repeat(np.arange(P), count)
    R, t = np.tile(R, (P, 1, 1)), np.tile(rng.normal(size=(count, 3)), (P, 1))

    def frames(F):  # rows are axes: turned, F Rᵀ
        return np.einsum("pkij,plj->pkil", F[i], R)

    moved = Geometry(np.einsum("pij,pnj->pni", R, geo.positions[i]) + t[:, None], frames(geo.beam_frames),
                     frames(geo.relation_frames), frames(geo.spring_frames))
    return moved, R, i


def _geometries(robot, offsets, rng) -> Geometry:
    """Geometries of solved poses: a few hundred by the batched forward
    kinematics, or the exact poses at ``offsets`` from the file's actuated
    values, each moved rigidly in many ways."""
    compiled = robot.compiled()
    kin = compiled.kinematics
    if offsets is None:
        q = kin.q_ref + rng.uniform(-1, 1, (200, kin.q_ref.size)) * 0.03  # 3 cm along each leg
        poses = kin.forward(q)
        assert poses.ok.sum() > 150
        return compiled.geometry(poses.R[poses.ok], poses.t[poses.ok])
    graphs = [robot.graph(robot.pose(q=kin.q_ref + v, exact=True)) for v in offsets]
    return _moved(geometry_of(graphs), rng, 60)[0]


@pytest.mark.parametrize("path, offsets", LOOPS, ids=[p.name for p, _ in LOOPS])
def test_fixed_pivots_give_the_stiffness_of_the_svd_basis(path, offsets, monkeypatch):
    """At many poses the fixed-pivot basis condenses to the SVD basis'
    stiffness (1e-10), every pose certified, and the compiled kernel -- it
    applies to loops now -- computes the NumPy reference's numbers and
    certifies the same poses."""
    robot = pkmcli.load(path)
    model = robot.compiled().model
    assert kernel_tables(model) is not None
    geo = _geometries(robot, offsets, np.random.default_rng(18))
    K, ok = model.stiffness(geo)
    assert ok.all()
    compiled, ok_compiled = condensed_stiffness(model, geo)
    np.testing.assert_array_equal(ok_compiled, ok)
    assert _relative(compiled, K).max() < ROUND_OFF
    monkeypatch.setattr(reduced.ReducedModel, "_constraint_basis", _svd_basis)
    K_svd, _ = model.stiffness(geo)
    assert _relative(K, K_svd).max() < RTOL


@pytest.mark.parametrize("path, values", [
    (ROBOTS / "gough-stewart.yaml", [0.02, -0.03]),
    (ROBOTS / "planar-3rrr.yaml", [0.05, -0.08]),
    (CASES / "universal-turned.yaml", [0.3]),
], ids=["gough-stewart", "planar-3rrr", "universal-turned"])
def test_condensation_equals_the_exact_lagrange_solve(path, values):
    """The compiled condensation at exact poses equals the Lagrange
    solve of :mod:`pkmcli.fem.solve` there (relations as multipliers)."""
    robot = pkmcli.load(path)
    model = robot.compiled().model
    q_ref = robot.pose_solver.q_ref
    poses = [robot.pose(q=q_ref + v, exact=True) for v in values]
    K, ok = condensed_stiffness(model, geometry_of([robot.graph(p) for p in poses]))
    assert ok.all()
    for k, pose in zip(K, poses):
        exact = robot.solve_at(pose).stiffness
        assert np.abs(k - exact).max() / np.abs(exact).max() < RTOL


@pytest.mark.parametrize("path", [CASES / "hinge-loop.yaml", CASES / "universal-turned.yaml"],
                         ids=["hinge-loop", "universal-turned"])
def test_turned_structures_have_the_turned_stiffness(path):
    """A hyper-static loop turned as a whole: the rows that vanish in the
    file's axes (two parallel hinges hold no translation) are round-off
    in turned ones, and are taken as zero, not as independent rows: every
    turned geometry is certified, its stiffness the turned one
    ``T K Tᵀ``, T = diag(R, R) (1e-10)."""
    robot = pkmcli.load(path)
    model = robot.compiled().model
    geo = geometry_of([robot.graph()])
    moved, R, _ = _moved(geo, np.random.default_rng(6), 40)
    K0, ok0 = condensed_stiffness(model, geo)
    assert ok0.all()
    T = np.zeros((R.shape[0], 6, 6))
    T[:, :3, :3] = T[:, 3:, 3:] = R
    turned = T @ K0[0] @ np.swapaxes(T, 1, 2)
    for use in (True, False):
        K, ok = condensed_stiffness(model, moved, compiled=use)
        assert ok.all()
        assert _relative(K, turned).max() < RTOL


def _with_frame(geo: Geometry, relation: int, row: int, toward: int, angle: float) -> Geometry:
    """``geo`` with row ``row`` of joint ``relation``'s frame turned by
    ``angle`` toward its row ``toward``."""
    F = geo.relation_frames.copy()
    F[:, relation, row] = np.cos(angle) * F[:, relation, row] + np.sin(angle) * F[:, relation, toward]
    return Geometry(geo.positions, geo.beam_frames, F, geo.spring_frames)


def _hinge_of(model, node) -> int:
    """The relation of the tree link that reaches ``node``."""
    return next(lk.relation for cp in model.components for lk in cp.links if lk.node == node)


def test_hyperstatic_rows_that_become_independent_are_refused():
    """tests/cases/hinge-loop.yaml closes a loop by two parallel hinges:
    five of its six closing rows follow from the sixth. Turning one hinge's
    axis by 1e-6 rad makes them independent (the loop locks): neither path
    certifies the pose (the exact one decides); by 1e-14 rad, round-off,
    both do."""
    robot = pkmcli.load(CASES / "hinge-loop.yaml")
    model = robot.compiled().model
    cp = next(cp for cp in model.components if cp.closures)
    assert len(cp.pivots.rows) == 1 and len(cp.pivots.dependent) == 5
    geo = geometry_of([robot.graph()])
    hinge = _hinge_of(model, model.graph.relations[cp.closures[0]].nodes[0])
    for angle, certain in ((1e-6, False), (1e-14, True)):
        turned = _with_frame(geo, hinge, 0, 1, angle)
        for use in (True, False):
            assert condensed_stiffness(model, turned, compiled=use)[1][0] == certain, (angle, use)


def test_ill_conditioned_legs_are_refused():
    """A Gough–Stewart leg whose universal joint's two axes nearly
    coincide (1e-9 rad apart) loses a DOF: the pivot blocks are no longer
    clearly regular, and neither path certifies the pose. 1e-2 rad apart
    both do, and agree."""
    robot = pkmcli.load(ROBOTS / "gough-stewart.yaml")
    model = robot.compiled().model
    geo = geometry_of([robot.graph()])
    universals = [lk.relation for lk in model.components[0].links if lk.free == (3, 4)]
    assert len(universals) == 6
    for leg in (0, 3):
        near = _with_frame(geo, universals[leg], 1, 0, np.pi / 2 - 1e-9)
        apart = _with_frame(geo, universals[leg], 1, 0, np.pi / 2 - 1e-2)
        for use in (True, False):
            assert not condensed_stiffness(model, near, compiled=use)[1][0]
        K = [condensed_stiffness(model, apart, compiled=use) for use in (True, False)]
        assert K[0][1][0] and K[1][1][0]
        assert _relative(K[0][0], K[1][0])[0] < ROUND_OFF


def test_gough_stewart_pivots_on_whole_legs():
    """The pivots of Gough–Stewart's closing rows (five rigid ties of legs
    to the platform, 30 rows on the six legs' 36 joint parameters) are the
    parameters of the five legs that close loops, each leg's on its own
    loop's rows: C_pp is block diagonal, five 6×6 blocks the kernel solves
    one by one, singular only where a leg is; the free unknowns are the
    six of the leg that carries the platform in the tree."""
    model = pkmcli.load(ROBOTS / "gough-stewart.yaml").compiled().model
    cp = model.components[0]
    leg = {lk.relation: lk for lk in cp.links}
    free_links = {lk.relation for lk in cp.links if set(lk.params) & set(cp.pivots.free)}
    assert len(cp.pivots.free) == 6 and len(free_links) == 3  # universal, prismatic, spherical
    assert sum(len(leg[k].params) for k in free_links) == 6
    np.testing.assert_array_equal(kernel_tables(model).pivot_bounds, [0, 6, 12, 18, 24, 30])
