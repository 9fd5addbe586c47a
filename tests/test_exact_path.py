"""The exact per-pose path (issue 18): the vectorised closure equations
against finite differences, the shortcuts of the rank tests against the
factorisations they spare, the unreachable-pose message naming every
failing chain, and the timing function of the exact path. In process and
fast."""

import dataclasses
import re

import numpy as np
import pytest
import scipy.linalg as la
from threadpoolctl import threadpool_limits

import pkmcli
from pkmcli.engine.batched import PoseKind
from pkmcli.errors import Failure
from pkmcli.fem.frames import exp_rotation
from pkmcli.fem.solve import _clearly_independent, _independent, _unit_rows
from pkmcli.model.mechanism import Mechanism, clear_gram, rank
from pkmcli.model.posing import STEP_COND, PoseError, PoseSolver, least_squares, unreachable
from pkmcli.studies.exact_timing import time_exact

from helpers import ROBOTS


@pytest.fixture(scope="module", autouse=True)
def one_blas_thread():
    # SciPy's own BLAS is loaded by now (the session's limit came before it)
    with threadpool_limits(1, user_api="blas"):
        yield


@pytest.fixture(scope="module")
def delta():
    return pkmcli.load(ROBOTS / "delta.yaml")


def _arm_with_mimic() -> Mechanism:
    """The planar 3R arm, its wrist coupled to its elbow (value = −0.5 · elbow + 0.1)."""
    s = pkmcli.load(ROBOTS / "serial-arm.urdf").structure
    joints = dict(s.joints, wrist=dataclasses.replace(s.joints["wrist"], mimic=("elbow", -0.5, 0.1)))
    return Mechanism(dataclasses.replace(s, joints=joints, actuated=("shoulder", "elbow")))


@pytest.mark.parametrize("mech", [
    pytest.param(lambda name=name: pkmcli.load(ROBOTS / name).mechanism, id=name)
    for name in ("delta.yaml", "delta-clavel.yaml", "gough-stewart.yaml", "planar-3rrr.yaml", "tripod.yaml")
] + [pytest.param(_arm_with_mimic, id="mimic")])
def test_closure_and_joint_values_have_their_finite_difference_jacobians(mech):
    """The equations of all joints at once differentiate to their Jacobian
    at any placement of the bodies; the joint values and the mimic
    couplings (the last rows) to theirs where the joints are closed (a
    revolute joint's row is the turn about its axis)."""
    mech = mech()
    rng = np.random.default_rng(7)
    h = 1e-6

    def derivative(f, pose, direction):
        return (f(mech.update(pose, h * direction)) - f(mech.update(pose, -h * direction))) / (2 * h)

    pose = mech.reference()
    pose.R, pose.t = exp_rotation(0.3 * rng.standard_normal((mech.nb, 3))), 0.2 * rng.standard_normal((mech.nb, 3))
    direction = rng.standard_normal(6 * mech.nb)
    r, J, what = mech.closure(pose)
    assert len(what) == r.size == J.shape[0]
    joints = r.size - sum(je.mimic is not None for je in mech.joints)
    fd = derivative(lambda p: mech.closure(p)[0], pose, direction)
    np.testing.assert_allclose((J @ direction)[:joints], fd[:joints], atol=1e-7 * np.abs(fd).max())

    valued = [je for je in mech.joints if je.type.value in ("revolute", "prismatic")]
    if not mech.actuated or not valued:
        return
    solver = PoseSolver(mech)
    closed = solver.forward(solver.q_ref + 0.05).pose
    fd = derivative(lambda p: mech.closure(p)[0], closed, direction)
    np.testing.assert_allclose(mech.closure(closed)[1] @ direction, fd, atol=1e-6 * np.abs(fd).max())
    v, rows = mech.joint_values(closed, valued)
    fd = derivative(lambda p: mech.joint_values(p, valued, v)[0], closed, direction)
    np.testing.assert_allclose(rows @ direction, fd, atol=1e-6 * np.abs(fd).max())
    for k, je in enumerate(valued):  # one joint at a time: the same numbers
        value, row = mech.joint_value(closed, je)
        assert value == v[k] and np.array_equal(row, rows[k])


def _rank_cases():
    rng = np.random.default_rng(3)
    full = rng.standard_normal((30, 20))
    deficient = full.copy()
    deficient[:, 5] = deficient[:, :5] @ rng.standard_normal(5)  # rank 19
    nearly = full.copy()
    nearly[:, 5] = deficient[:, 5] + 1e-9 * rng.standard_normal(30)  # rank 20, barely
    return [full, full.T, deficient, deficient.T, nearly, np.diag(np.logspace(0, -3, 8))]


@pytest.mark.parametrize("J", _rank_cases())
def test_the_full_rank_shortcut_never_contradicts_the_svd(J):
    """Where the Cholesky shortcut says full rank, the SVD count says so
    too; where the SVD finds a rank deficiency, the shortcut declines."""
    for tol in (1e-7, 1e-9):
        svd_rank = rank(J, tol)[0]
        if clear_gram(J, tol) is not None:
            assert svd_rank == min(J.shape)
        if svd_rank < min(J.shape):
            assert clear_gram(J, tol) is None
    assert clear_gram(_rank_cases()[0], 1e-7) is not None  # a well-conditioned one is spared its SVD


@pytest.mark.parametrize("J", _rank_cases())
def test_the_newton_step_is_gelsys_solution(J):
    """Clearly of full rank or not, over- or under-determined: the step is
    the minimum-norm least-squares solution that gelsy gives."""
    b = np.random.default_rng(5).standard_normal(J.shape[0])
    expected = la.lstsq(J, b, cond=STEP_COND, lapack_driver="gelsy")[0]
    np.testing.assert_allclose(least_squares(J, b), expected, rtol=0, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("J", _rank_cases())
def test_the_independent_rows_shortcut_keeps_what_the_qr_keeps(J):
    """Rows the Gram shortcut passes are all kept by the pivoted QR; rows
    the QR finds dependent never pass it."""
    import scipy.sparse as sp

    block = _unit_rows(sp.csr_matrix(J), np.ones(J.shape[1]))
    kept = _independent(block.toarray())
    if _clearly_independent(block):
        assert kept.size == J.shape[0]
    if kept.size < J.shape[0]:
        assert not _clearly_independent(block)


def test_the_gough_stewart_cyclic_block_skips_its_qr(monkeypatch):
    """The legs of the Gough–Stewart platform close one cyclic block of
    relation rows, all independent: the solve needs no QR of it."""
    from pkmcli.fem import solve

    robot = pkmcli.load(ROBOTS / "gough-stewart.yaml")
    calls = []
    monkeypatch.setattr(solve, "_independent", lambda *a, **k: calls.append(a) or np.zeros(0, dtype=int))
    res = robot.solve(tcp=[0.02, -0.01, 0.85, 0.05, 0.0, 0.02], exact=True)
    assert calls == [] and res.compliance is not None


def test_a_delta_stretched_alike_names_all_its_chains(delta):
    """Far below its reach all three arms of the Delta stretch alike: the
    message names the closure equations that fail in every chain, not one
    joint of one of them."""
    with pytest.raises(PoseError) as e:
        delta.pose(tcp=[0.0, 0.0, -2.0], exact=True)
    msg = str(e.value)
    assert e.value.failure is Failure.UNREACHABLE
    assert re.search(r"the pose solver stops at \d+\.\d% of the way from the file's configuration", msg), msg
    assert "where the closure equations fail alike in chains 'c1', 'c2', 'c3'" in msg, msg
    assert "(at joints motor, elbow, upper1, upper2, lower1, lower2 of each)" in msg, msg
    assert re.search(r"; residual up to \d\S* m$", msg), msg


def test_a_delta_stretched_along_one_arm_names_that_chain_only(delta):
    """Far out along the y axis only chain c1 stretches: it alone is named."""
    with pytest.raises(PoseError) as e:
        delta.pose(tcp=[0.0, 1.2, -0.9], exact=True)
    msg = str(e.value)
    assert "where the closure equations fail in chain 'c1' (at joints 'c1.motor', 'c1.elbow'," in msg, msg
    assert "'c2" not in msg and "'c3" not in msg, msg


def test_the_unreachable_message_groups_the_failing_equations_by_chain():
    """Residuals at round-off are not failures; chains that fail at
    different joints are listed one by one, joints outside templates apart;
    the TCP's equations only when no joint's residual counts."""
    names = ["a.j1", "a.j1", "a.j2", "b.j1", "b.j3", "hinge", "tcp", "tcp"]
    rs = np.array([1e-4, 2e-4, 5e-5, -3e-4, 1e-9, 2e-4, 1e-4, 0.0])
    msg = str(unreachable("q = (1°)", 0.5, rs, names, 2.0))
    assert msg.startswith("q = (1°) is unreachable: the pose solver stops at 50.0% of the way")
    assert ("where the closure equations fail in chain 'a' (at joints 'a.j1', 'a.j2') and in chain 'b' "
            "(at joint 'b.j1') and at joint 'hinge'; residual up to 0.0006 m") in msg, msg
    alike = str(unreachable("x", 0.25, np.array([1e-3, 1e-3, 1e-3]), ["a.j", "b.j", "tcp"], 1.0))
    assert "fail alike in chains 'a', 'b' (at joint j of each); residual up to 0.001 m" in alike, alike
    tcp = str(unreachable("x", 0.25, np.array([1e-12, 1e-3]), ["a.j", "tcp"], 1.0))
    assert "where the TCP's equations fail; residual up to 0.001 m" in tcp, tcp
    # no residual left anywhere (the last try converged, its step turned a body too far)
    none = str(unreachable("q = (1°)", 0.5, np.zeros(3), ["a.j1", "a.j2", "b.j1"], 1.0))
    assert "where the closure equations fail in chain 'a' (at joint 'a.j1'); residual up to 0 m" in none, none


def test_time_exact_times_each_pose_of_the_exact_path(delta):
    """One time per pose, each a whole exact solve (pose, condensation,
    deflection) from the file's configuration."""
    values = np.array([[0.0, 0.0, -1.0], [0.05, -0.02, -1.05]])
    ms = time_exact(delta, values, PoseKind.TASK, [0, 0, -200, 0, 0, 0])
    assert ms.shape == (2,) and np.all(ms > 0) and np.all(np.isfinite(ms))
    no_pose = pkmcli.load(ROBOTS / "logan-5-8.yaml")
    assert time_exact(no_pose, None, None).shape == (5,)
