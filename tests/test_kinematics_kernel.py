"""The batched pose solver's shortcuts (pkmcli/engine/kernels/kinematics.py,
BatchPoseSolver): each gives the numbers of the longer way it replaces, to
round-off or bit for bit, and certifies exactly what the long way did."""

import numpy as np
import pytest

import pkmcli
from pkmcli.engine.certificates import REGULAR_GAP
from pkmcli.engine.kernels import kinematics as kernel
from pkmcli.model.kinematics import State

from helpers import ROBOTS


def _grams(rng, count=200, rows=24, n=16):
    """Gram matrices of Jacobians with a weak column, a column nearly
    dependent on another and graded columns: condition numbers (of the
    matrix and of its unit-diagonal form) from 1 to about 1e7."""
    J = rng.normal(size=(count, rows, n))
    J[:, :, 3] *= 10.0 ** rng.uniform(-4, 0, (count, 1))
    J[:, :, 5] = J[:, :, 4] + 10.0 ** rng.uniform(-7, 1, (count, 1)) * rng.normal(size=(count, rows))
    J[::5] *= np.logspace(0, -2, n)
    return np.swapaxes(J, 1, 2) @ J


def _condition(G, null=0, limit=1e4):
    n = G.shape[0]
    return kernel._gram_condition(G.copy(), null, limit, *(np.empty(n) for _ in range(4)))[0]


def test_condition_from_the_extreme_eigenvalues_is_lapacks():
    """The condition number from the two extreme eigenvalues (Laguerre's
    method on the tridiagonal matrix) equals LAPACK's from all of them
    (rtol 1e-12 up to κ = 1e3, ε·κ² beyond), NaN from the Gram limit on;
    graded and far-scaled matrices, and with null directions (every
    eigenvalue then, by QL)."""
    rng = np.random.default_rng(3)
    for scale in (1.0, 1e150, 1e-150):
        G = _grams(rng) * scale
        w = np.linalg.eigvalsh(G)
        for null in (0, 1):
            exact = np.sqrt(w[:, -1] / w[:, null])
            ours = np.array([_condition(g, null) for g in G])
            below, above = exact < 1e4 * (1 - 1e-6), exact > 1e4 * (1 + 1e-6)
            assert below.sum() > 50 and above.sum() > (20 if null == 0 else 5)
            assert np.isnan(ours[above]).all()
            tolerance = np.maximum(1e-12, 8 * np.finfo(float).eps * exact**2)
            assert np.all(np.abs(ours[below] / exact[below] - 1) <= tolerance[below])


def test_condition_of_singular_and_tiny_matrices():
    """A Gram matrix with a zero (or negative, by round-off) eigenvalue has
    no Gram condition (NaN: the caller takes an SVD), nor one of NaNs; 1×1
    and diagonal matrices (whose Gershgorin bound is an eigenvalue, and
    with a double eigenvalue, where Laguerre's method converges only
    linearly: to its bracket, 64ε of λ_max) have theirs."""
    rng = np.random.default_rng(4)
    J = rng.normal(size=(10, 6))
    J[:, 2] = 0.0
    assert np.isnan(_condition(J.T @ J))
    J[:, 2] = J[:, 1]
    assert np.isnan(_condition(J.T @ J))
    assert np.isnan(_condition(np.full((4, 4), np.nan)))
    assert _condition(np.array([[2.5]])) == 1.0
    np.testing.assert_allclose(_condition(np.diag([4.0, 1.0, 9.0, 1.0])), 3.0, rtol=64 * 9 * np.finfo(float).eps)
    np.testing.assert_allclose(_condition(np.diag([4.0, 1.0, 9.0, 2.0])), 3.0, rtol=1e-15)


def test_regularity_shortcut_decides_as_the_trace_bound():
    """The certificate's shortcuts (from the Gram matrix's smallest
    eigenvalue, else from a Cholesky factor of its unit-diagonal form
    shifted by 2·gap·n²) accept and refuse exactly what the trace bound
    does, around its threshold too."""
    rng = np.random.default_rng(5)
    G = _grams(rng, count=400)
    n = G.shape[1]
    for g in G:
        Li, s = np.empty((n, n)), np.empty(n)
        expected = kernel._certify(g.copy(), REGULAR_GAP, Li, s)
        lowest = kernel._gram_condition(g.copy(), 0, 1e4, *(np.empty(n) for _ in range(4)))[1]
        for known in (np.nan, lowest):
            assert kernel._certainly_regular(g.copy(), REGULAR_GAP, Li, s, known) == expected
    sure = [kernel._certify(g.copy(), REGULAR_GAP, np.empty((n, n)), np.empty(n)) for g in G]
    assert 0 < sum(sure) < len(G)


@pytest.fixture(scope="module")
def gough():
    robot = pkmcli.load(ROBOTS / "gough-stewart.yaml")
    kin = robot.batch_pose_solver
    kin.compile()
    return robot, kin


def _targets(robot, kin, rng, count, span):
    ref = robot.task_values(kin.task_ref)
    values = ref + rng.uniform(-1, 1, (count, ref.size)) * span
    target = np.tile(kin.task_ref, (count, 1))
    target[:, list(robot.structure.task_coordinates)] = values
    return values, target


def test_poses_of_one_start_share_its_factor_bit_for_bit(gough):
    """Newton from one start for many targets (the kernel factors the
    start's first step once) gives each pose's numbers bit for bit as
    alone."""
    robot, kin = gough
    rng = np.random.default_rng(6)
    values, _ = _targets(robot, kin, rng, 1, 0.02)
    start = kin.inverse(values, robot.structure.task_coordinates)
    _, target = _targets(robot, kin, rng, 6, 0.05)
    many = start.take(np.zeros(6, dtype=int))
    scale, cols = kin._scales[kin._ik], np.where(kin.tk.is_translation, kin.L, 1.0)
    run = lambda sub, tg: kernel.newton(kin._kernel, sub.state.theta, sub.state.balls, tg, sub, 20,  # noqa: E731
                                        kin.tolerance, kin.L, scale, cols, 1e-14)
    together = run(many, target)
    for i in range(6):
        alone = run(many.take([i]), target[[i]])
        for a, b in zip(together, alone):
            np.testing.assert_array_equal(a[i], b[0])


def test_continuation_steps_start_from_the_last_evaluation_bit_for_bit(gough):
    """A continuation step after the first starts from the previous
    step's last evaluation: the same numbers as evaluating its state
    again."""
    robot, kin = gough
    rng = np.random.default_rng(7)
    P = 5
    s0 = kin.tk.reference(P)
    t0 = np.tile(kin.task_ref, (P, 1))
    _, target = _targets(robot, kin, rng, P, 0.15)
    target[:, 0] = kin.task_ref[0] + 0.18 * kin.L  # two steps of 0.1 L
    R0 = kin.tk.placements(s0)[0]
    state, ok, last = kin._march(s0, t0, target, kin._ik, 0.1 * kin.L, R0)
    assert ok.all()
    half, ok1, _ = kin._march(s0, t0, (t0 + target) / 2, kin._ik, 0.1 * kin.L, R0)
    again, conv, ev = kin._newton(half, kin._ik, target)
    assert ok1.all() and conv.all()
    np.testing.assert_array_equal(again.theta, state.theta)
    for a, b in zip(ev, last):
        np.testing.assert_array_equal(a, b)


def test_far_starts_give_way_to_solved_neighbours(gough):
    """Poses several continuation steps from their starts start from a
    nearer pose of the batch solved first: the same poses (to the
    convergence floor) in fewer Newton solves."""
    robot, kin = gough
    coords = robot.structure.task_coordinates
    seed = kin.inverse(robot.task_values(kin.task_ref)[None], coords)
    ref = robot.task_values(kin.task_ref)
    values = ref + np.linspace(-1, 1, 64)[:, None] * np.where(np.array(coords) >= 3, 0.2, 0.2 * kin.L)
    starts = seed.take(np.zeros(len(values), dtype=int))
    solves = []
    newton = kin._newton

    def counted(state, *args, **kwargs):
        solves.append(len(state.theta))
        return newton(state, *args, **kwargs)

    kin._newton = counted
    try:
        rounds = kin.inverse(values, coords, starts)
        n_rounds = sum(solves)
        solves.clear()
        kin._near_first = lambda start, v0, v1, system, step, R0, warm: kin._march(start, v0, v1, system, step, R0,
                                                                                   warm)
        marched = kin.inverse(values, coords, starts)
    finally:
        del kin._newton
        del kin._near_first
    assert rounds.ok.all() and marched.ok.all()
    assert n_rounds < 0.75 * sum(solves)
    np.testing.assert_allclose(rounds.state.theta, marched.state.theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rounds.condition, marched.condition, rtol=1e-11)
    assert isinstance(rounds.state, State)
