"""The compiled (batched) path against the plain per-pose path.

Issue 6 requires batched results equal to the plain Lagrange solve of
:mod:`pkmcli.fem.solve` to 1e-10 for every robot in ``robots/``, hyper-static
ones and joint springs included. The plain path is the reference: the exact
pose solver (maximal coordinates, continuation from the file's
configuration: ``exact=True``), exact relations as multipliers, a
rank-revealing QR for redundant rows, SuperLU.
"""

import numpy as np
import pytest

import pkmcli
from pkmcli.engine.condensation import condensed_stiffness, kernel_tables
from pkmcli.studies.maps import PoseKind

from helpers import ROBOTS

#: Issue 6: batched equals the plain Lagrange solve to 1e-10.
RTOL = 1e-10
WRENCH = np.array([100.0, 50.0, 200.0, 3.0, 5.0, 9.0])
FILES = sorted(p.name for p in ROBOTS.glob("*.yaml"))


def _relative(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


def _poses(robot, count: int, rng) -> tuple[PoseKind, np.ndarray]:
    """Poses around the file's configuration: task coordinates within
    ±5 % of the robot's size (±3° in rotation), or actuated values ±6°."""
    solver = robot.pose_solver
    if robot.structure.tcp is not None:
        ref = robot.task_values(solver.task_ref)
        rot = np.array(robot.structure.task_coordinates) >= 3
        span = np.where(rot, np.radians(3.0), 0.05 * solver.mech.length)
        return PoseKind.TASK, ref + rng.uniform(-1, 1, (count, ref.size)) * span
    return PoseKind.JOINTS, solver.q_ref + rng.uniform(-1, 1, (count, solver.q_ref.size)) * np.radians(6.0)


@pytest.mark.parametrize("name", FILES)
def test_batch_equals_plain_solve(name):
    robot = pkmcli.load(ROBOTS / name)
    compiled = robot.compiled()
    if not robot.actuated:
        res = compiled.evaluate(None, None, WRENCH)
        plain = robot.solve(wrench=WRENCH, exact=True)
        assert res.status == ["ok"]
        assert _relative(res.stiffness[0], plain.stiffness) < RTOL
        assert _relative(res.displacement[0], plain.displacement) < RTOL
        return
    kind, values = _poses(robot, 12, np.random.default_rng(6))
    res = compiled.evaluate(kind, values, WRENCH)
    compared = 0
    for i in range(len(values)):
        kwargs = {"tcp": values[i]} if kind is PoseKind.TASK else {"q": values[i]}
        try:
            plain = robot.solve(wrench=WRENCH, exact=True, **kwargs)
        except pkmcli.errors.AnalysisError as exc:
            assert res.status[i] != "ok" or not res.batched[i], f"pose {i}: plain failed ({exc}), batch did not"
            continue
        assert res.status[i] == "ok"
        assert _relative(res.stiffness[i], plain.stiffness) < RTOL, f"pose {i}"
        assert _relative(res.displacement[i], plain.displacement) < RTOL, f"pose {i}"
        np.testing.assert_allclose(res.q[i], plain.pose.q, atol=1e-12)
        if res.task is not None:
            np.testing.assert_allclose(res.task[i], plain.pose.task, atol=1e-12)
        compared += 1
    assert compared >= 8
    if compiled.kinematics.certifies:
        # the batch path answered (not the fallback), so this compared it
        assert res.batched.sum() >= len(values) - 1
    else:
        # idle motions leave the pose undetermined along them: the exact
        # path places such mechanisms (delta-clavel's spinning sides)
        assert not res.batched.any()


def test_single_pose_api_follows_a_path():
    """The real-time API, continued from pose to pose, equals the plain
    solve at each pose; the spec's reference pose gives the spec's numbers
    (delta-spec.md: q = (15°, 45°, 75°), wrench [100, 50, 200, 3, 5, 9])."""
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    compiled = robot.compiled()
    res = compiled.solve(q=np.radians([15.0, 45.0, 75.0]), wrench=WRENCH)
    np.testing.assert_allclose(res.displacement[0][:3] * 1e6, [242.021, 319.979, 788.550], atol=6e-4)
    for x in np.linspace(-0.1, 0.1, 5):
        tcp = np.array([x, 0.05, -1.05])
        res = compiled.solve(tcp=tcp, wrench=WRENCH)
        plain = robot.solve(tcp=tcp, wrench=WRENCH, exact=True)
        assert res.batched[0]
        assert _relative(res.stiffness[0], plain.stiffness) < RTOL
        assert _relative(res.displacement[0], plain.displacement) < RTOL


@pytest.mark.parametrize("name", ["delta.yaml", "gough-stewart.yaml", "planar-3rrr.yaml"])
def test_pose_of_the_api_equals_the_exact_solver(name):
    """Robot.pose answers by the batched solver when it certifies the pose:
    the placements equal the exact solver's to round-off."""
    robot = pkmcli.load(ROBOTS / name)
    kind, values = _poses(robot, 4, np.random.default_rng(7))
    key = "tcp" if kind is PoseKind.TASK else "q"
    for v in values:
        quick, exact = robot.pose(**{key: v}), robot.pose(**{key: v}, exact=True)
        np.testing.assert_allclose(quick.pose.R, exact.pose.R, atol=1e-12)
        np.testing.assert_allclose(quick.pose.t, exact.pose.t, atol=1e-12)
        assert quick.joints.keys() == exact.joints.keys()
        np.testing.assert_allclose(list(quick.joints.values()), list(exact.joints.values()), atol=1e-12)


def test_unreachable_pose_gets_the_exact_reason():
    """A pose beyond the workspace is not answered by the batch path: the
    exact path gives the reason, the other poses are unaffected."""
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    values = np.array([[0.0, 0.0, -1.05], [0.0, 0.0, -3.0], [0.05, 0.0, -1.05]])
    res = robot.compiled().evaluate(PoseKind.TASK, values, WRENCH)
    assert res.status[0] == res.status[2] == "ok"
    assert res.status[1] == "unreachable"
    assert "unreachable" in res.message[1]
    assert np.isnan(res.stiffness[1]).all()


CASES = ROBOTS.parent / "tests" / "cases"


def test_loop_in_the_points_own_component():
    """tests/cases/hinge-loop.yaml: the TCP's plate and a second plate are
    hinged twice, a loop of relations around the TCP's own node. The
    reduced unknowns must be changed so that the TCP's DOFs come first
    (the batched stiffness was 142 % off before); it now equals the exact
    path to 1e-10."""
    robot = pkmcli.load(CASES / "hinge-loop.yaml")
    # the sphere on the fixed post3 locks the hinge: q = 0 is the only pose
    res = robot.compiled().evaluate(PoseKind.JOINTS, np.array([[0.0]]), WRENCH)
    plain = robot.solve(q=[0.0], wrench=WRENCH, exact=True)
    assert res.batched[0]
    assert _relative(res.stiffness[0], plain.stiffness) < RTOL
    assert _relative(res.displacement[0], plain.displacement) < RTOL


def test_serial_arm_held_point_and_wrapped_angles():
    """tests/cases/serial-rpr.yaml: a point of link1 is held in 5 of its 6
    directions (once refused, an exact-path reason; now reported, issue
    18: a row, not a failure, its stiffness NaN where infinite and only the
    rotation about j1's axis free, on j1's spring), and the actuated angles
    of task poses are unwrapped next to the file's configuration, as pkm
    solve reports them."""
    robot = pkmcli.load(CASES / "serial-rpr.yaml")
    held = robot.compiled("link1.O").evaluate(PoseKind.JOINTS, np.array([[0.3, 0.0, 0.2]]), WRENCH)
    assert held.status == ["ok"] and held.message == [""]
    assert np.isnan(held.stiffness[0][:5]).all() and np.isnan(held.stiffness[0][:, :5]).all()
    # the file's spring on j1 (stiffness {rx: 1e5} about its axis z), alone
    np.testing.assert_allclose(held.stiffness[0][5, 5], 1e5, rtol=1e-12)
    np.testing.assert_allclose(held.compliance[0], np.diag([0, 0, 0, 0, 0, 1e-5]), rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(held.displacement[0], [0, 0, 0, 0, 0, 1e-5 * WRENCH[5]], rtol=1e-12, atol=1e-20)
    fast = robot.compiled()
    # a circle of TCP poses around the base, turning j1 past 180°
    angles = np.radians(np.arange(0.0, 360.0, 15.0))
    tcp = np.stack([0.75 * np.cos(angles), 0.75 * np.sin(angles), angles + 0.2], axis=1)
    res = fast.evaluate(PoseKind.TASK, tcp, WRENCH)
    for i in range(0, len(tcp), 5):
        plain = robot.solve(tcp=tcp[i], wrench=WRENCH, exact=True)
        np.testing.assert_allclose(res.q[i], plain.pose.q, atol=1e-9)
        assert _relative(res.stiffness[i], plain.stiffness) < RTOL


def test_revolute_at_right_angles_is_not_singular():
    """A revolute joint's held rotations were u2·w0 and u0·w1: at 90° about
    its axis both constrain the same axis, and the exact solver called a
    serial arm with a joint at 90° a parallel singularity. With u1·w0 and
    u2·w0 the equations stay independent at any angle; both paths agree."""
    robot = pkmcli.load(CASES / "serial-rpr.yaml")
    q = np.array([np.pi / 2, 0.05, np.pi / 2])
    plain = robot.solve(q=q, wrench=WRENCH, exact=True)
    res = robot.compiled().evaluate(PoseKind.JOINTS, q[None], WRENCH)
    assert res.batched[0]
    assert _relative(res.stiffness[0], plain.stiffness) < RTOL


def test_round_off_stiffness_does_not_scale_the_lagrange_system():
    """tests/cases/cylindrical-slider.yaml at this pose: the cylindrical
    joint's springs, turned into world axes, leave round-off diagonals
    (~1e-10 against 1e6) on DOFs with no stiffness. Equilibrating by them
    made the exact Lagrange system look singular (a 'mechanism', condition
    1e78) although the structure is regular (smallest eigenvalue of the
    stiffness on the relations' null space: 531 N/m). Both paths agree."""
    robot = pkmcli.load(CASES / "cylindrical-slider.yaml")
    q = np.array([0.18076468, 0.01643241])
    plain = robot.solve(q=q, wrench=WRENCH, exact=True)
    res = robot.compiled().evaluate(PoseKind.JOINTS, q[None], WRENCH)
    assert res.batched[0]
    assert _relative(res.stiffness[0], plain.stiffness) < RTOL


KERNEL_FILES = FILES + sorted(p.name for p in ROBOTS.glob("*.urdf"))
#: Kernel against NumPy reference, relative to the largest entry: summation
#: orders differ, and the condensation amplifies round-off by the reduced
#: system's conditioning (the reference's dense and block eliminations
#: differ by 3e-12 on the Delta).
ROUND_OFF = 1e-11


@pytest.mark.parametrize("name", KERNEL_FILES)
def test_compiled_condensation_equals_the_numpy_reference(name):
    """The condensation compiled to machine code (:mod:`pkmcli.engine.kernels.condensation`)
    computes what the NumPy block elimination computes, on the same
    geometries, to round-off; both certify the same poses."""
    robot = pkmcli.load(ROBOTS / name)
    compiled = robot.compiled()
    model = compiled.model
    if model is None or compiled.kinematics is None or kernel_tables(model) is None:
        assert name not in ("delta.yaml", "delta.urdf", "delta-joint-stiffness.yaml", "planar-3rrr.yaml")
        return
    rng = np.random.default_rng(11)
    kin = compiled.kinematics
    q = kin.q_ref + rng.uniform(-1, 1, (40, kin.q_ref.size)) * np.radians(4.0)
    poses = kin.forward(q)
    idx = np.flatnonzero(poses.ok)
    assert idx.size >= 30
    geo = compiled.geometry(poses.R[idx], poses.t[idx])
    K, good = condensed_stiffness(model, geo)
    K_ref, good_ref = model.stiffness(geo)
    np.testing.assert_array_equal(good, good_ref)
    assert good.all()
    # round-off: the reference's own two eliminations (dense for a few poses,
    # block by block for many) differ by up to 3e-12 on the Delta
    assert _relative(K, K_ref) < ROUND_OFF
    # one pose at a time (the real-time path) gives the same numbers
    one = type(geo)(geo.positions[:1], geo.beam_frames[:1], geo.relation_frames[:1], geo.spring_frames[:1])
    assert _relative(condensed_stiffness(model, one)[0][0], K_ref[0]) < ROUND_OFF


def test_compiled_condensation_refuses_what_the_reference_refuses():
    """A geometry whose pivots are not positive definite (frames of zero
    beams: no stiffness anywhere) is certified by neither path."""
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    compiled = robot.compiled()
    kin = compiled.kinematics
    poses = kin.forward(kin.q_ref[None])
    geo = compiled.geometry(poses.R, poses.t)
    flat = type(geo)(geo.positions, np.zeros_like(geo.beam_frames), geo.relation_frames, geo.spring_frames)
    for use in (True, False):
        _, good = condensed_stiffness(compiled.model, flat, compiled=use)
        assert not good.any()


KINEMATIC_FILES = [ROBOTS / n for n in KERNEL_FILES] + sorted((ROBOTS.parent / "tests" / "cases").glob("*.yaml"))


@pytest.mark.parametrize("path", KINEMATIC_FILES, ids=lambda p: p.name)
def test_compiled_kinematic_equations_equal_the_numpy_reference(path):
    """The inverse kinematic equations compiled to machine code
    (:mod:`pkmcli.engine.kernels.kinematics`) -- placements, closures, TCP and their
    Jacobians -- equal the NumPy reference to round-off at states away
    from the file's configuration (ball joints turned too)."""
    from pkmcli.engine.kernels import kinematics as kernel

    robot = pkmcli.load(path)
    if not robot.actuated or robot.structure.tcp is None:
        return
    kin = robot.batch_pose_solver
    tk = kin.tk
    assert kernel.supports(tk)  # no file here has mimic couplings
    rng = np.random.default_rng(5)
    state = tk.update(tk.reference(16), rng.normal(0.0, 0.1, (16, tk.n)))
    target = kin.task_ref + rng.normal(0.0, 0.02, (16, 6))
    reference = kin._ik(state, target)
    kin._kernel = tk.table
    try:
        compiled = kin._ik(state, target)
    finally:
        kin._kernel = None
    for name, a, b in zip(("residuals", "jacobian", "lengths", "R", "t"), compiled, reference):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * max(1.0, tk.mech.length), err_msg=name)


@pytest.mark.parametrize("limit", [None, 10.0])
@pytest.mark.parametrize("path", KINEMATIC_FILES, ids=lambda p: p.name)
def test_compiled_finish_equals_the_numpy_reference(path, limit, monkeypatch):
    """The compiled end of the inverse kinematics (:func:`pkmcli.engine.kernels.kinematics.finish`:
    actuated values, task, regularity of the FK and IK Jacobians and the
    kinematic condition) equals the NumPy reference on the same Newton
    result; with the Gram limit lowered to 10, every condition comes from
    the reference's SVD instead (the path of near-singular poses)."""
    from pkmcli.engine import certificates

    robot = pkmcli.load(path)
    if not robot.actuated or robot.structure.tcp is None:
        return
    if limit is not None:
        monkeypatch.setattr(certificates, "GRAM_CONDITION", limit)
    kin = robot.batch_pose_solver
    kin.compile()
    assert kin.compiled
    _, values = _poses(robot, 16, np.random.default_rng(8))
    values = np.vstack([robot.task_values(kin.task_ref), values])  # the file's configuration first: it converges
    compiled, reference, ok = _finish_both(kin, robot, values)
    assert ok[0]
    np.testing.assert_array_equal(compiled.ok, reference.ok)
    np.testing.assert_allclose(compiled.q, reference.q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(compiled.task, reference.task, rtol=0, atol=1e-14 * max(1.0, kin.L))
    # NaN where Newton did not converge, in both. Both take the condition κ
    # from Gram eigenvalues, whose smallest carries an error of about ε·λ_max
    # (certificates.GRAM_CONDITION): κ agrees to about ε·κ², 1e-12 for the κ
    # of tens and 6e-12 for Clavel's Delta's 170
    bound = np.maximum(1e-12, 2 * np.finfo(float).eps * np.nan_to_num(reference.condition) ** 2)
    finite = np.isfinite(reference.condition)
    np.testing.assert_array_equal(np.isfinite(compiled.condition), finite)
    assert np.all(np.abs(compiled.condition - reference.condition)[finite] <= (bound * reference.condition)[finite])
    assert np.isfinite(compiled.condition).sum() == ok.sum()


def _finish_both(kin, robot, values, spoil=None):
    """The compiled and the NumPy ``_finish`` of the same Newton result at
    task ``values``; ``spoil(last)`` may change that result first."""
    P = len(values)
    target = np.tile(kin.task_ref, (P, 1))
    target[:, list(robot.structure.task_coordinates)] = values
    s0 = kin.tk.reference(P)
    state, ok, last, _, _ = kin._continue(s0, np.tile(kin.task_ref, (P, 1)), target, kin._ik, 0.1 * kin.L,
                                          kin.tk.placements(s0)[0])
    if spoil is not None:
        spoil(last)
    q_near = np.tile(kin.q_ref, (P, 1))
    compiled = kin._finish(state, ok, q_near, last, ik=True)
    saved, kin._kernel = kin._kernel, None
    try:
        reference = kin._finish(state, ok, q_near, last, ik=True)
    finally:
        kin._kernel = saved
    return compiled, reference, ok


def test_compiled_finish_of_a_singular_jacobian_is_the_references():
    """A converged pose whose Jacobian lost a column (singular: a Gram
    eigenvalue of zero, exactly for the first and last column) is not
    regular and has the NumPy reference's (SVD) kinematic condition on the
    compiled path too: the kernel hands it over instead of dividing by
    zero."""
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    kin = robot.batch_pose_solver
    kin.compile()
    _, values = _poses(robot, 4, np.random.default_rng(1))

    def spoil(last):  # poses 0, 1, 2 lose their first, a middle and their last column
        for pose, column in enumerate((0, 7, kin.tk.n - 1)):
            last[2][pose, :, column] = 0.0

    compiled, reference, ok = _finish_both(kin, robot, values, spoil)
    assert ok.all()
    assert not compiled.ok[:3].any() and not reference.ok[:3].any()
    # singular to round-off (σ_min is 0 or ε σ_max), by the same SVD
    assert np.all(reference.condition[:3] > 1e15)
    np.testing.assert_array_equal(compiled.condition[:3], reference.condition[:3])
    np.testing.assert_allclose(compiled.condition[3], reference.condition[3], rtol=1e-12)


def test_compiled_rotation_maps_equal_the_numpy_ones():
    """The kernel's exp and log of rotations equal :mod:`pkmcli.fem.frames`
    at every angle, half turns (where the axis comes from the symmetric
    part) and tiny angles included."""
    from pkmcli.engine.kernels import kinematics as kernel
    from pkmcli.fem.frames import NEAR_HALF_TURN, exp_rotation, log_rotation

    rng = np.random.default_rng(3)
    axes = rng.normal(size=(300, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi, 100), np.pi - np.logspace(-12, -2, 100), np.logspace(-12, -6, 100)])
    phis = axes * angles[:, None]
    E, v = np.empty((3, 3)), np.empty(3)
    for phi in phis:
        kernel._exp_rotation(phi, E)
        np.testing.assert_allclose(E, exp_rotation(phi), rtol=0, atol=1e-15)
        R = exp_rotation(phi)
        kernel._log_rotation(R, v, NEAR_HALF_TURN)
        np.testing.assert_allclose(v, log_rotation(R), rtol=0, atol=1e-14)
    # exact half turns, whose antisymmetric part is zero (no division by it)
    for R in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
        kernel._log_rotation(R, v, NEAR_HALF_TURN)
        np.testing.assert_allclose(np.abs(v), np.abs(log_rotation(R)), rtol=0, atol=1e-15)
        assert np.isclose(np.linalg.norm(v), np.pi)


def test_newton_step_solve_equals_lapacks():
    """The kernel's Newton step solves its normal equations by Cholesky
    (from their upper triangle), and by Gaussian elimination where a pivot
    is not positive: both equal ``np.linalg.solve`` to round-off."""
    from pkmcli.engine.kernels import kinematics as kernel

    rng = np.random.default_rng(4)
    for definite in (True, False):
        for _ in range(50):
            J = rng.normal(size=(20, 8))
            G = J.T @ J + 1e-3 * np.eye(8) if definite else J[:8].T @ np.diag(np.arange(8) - 3.5) @ J[:8]
            b = rng.normal(size=8)
            upper = np.triu(G) + np.tril(rng.normal(size=(8, 8)), -1)  # the lower triangle is scratch
            x = b.copy()
            kernel._spd_solve(upper, x, np.empty(8), np.ones(8))
            np.testing.assert_allclose(G @ x, b, rtol=0, atol=1e-9 * np.abs(G).max() * np.abs(x).max())
            np.testing.assert_allclose(x, np.linalg.solve(G, b), rtol=1e-8, atol=0)


def test_definiteness_of_the_batch_stiffness_is_decided_as_by_eigenvalues():
    """The batch path keeps a stiffness whose unit-diagonal form has its
    smallest eigenvalue above DEFINITE: the compiled bound accepts only
    such matrices (never one below), and with the eigenvalues of the
    others the decision is exactly the eigenvalue test."""
    from pkmcli.engine.batched import DEFINITE, CompiledRobot, unit_diagonal
    from pkmcli.engine.kernels import kinematics as kernel

    rng = np.random.default_rng(9)
    Q = np.linalg.qr(rng.normal(size=(400, 6, 6)))[0]
    w = np.sort(rng.uniform(0.5, 2.0, (400, 6)), axis=1)
    w[:, 0] = np.logspace(-12, 0, 400)  # through DEFINITE = 1e-8
    D = np.logspace(0, 4, 6)  # units: N/m against N·m/rad
    K = D[:, None] * ((Q * w[:, None, :]) @ np.swapaxes(Q, 1, 2)) * D[None, :]
    K = 0.5 * (K + np.swapaxes(K, 1, 2))
    exact = np.linalg.eigvalsh(unit_diagonal(K))[:, 0] > DEFINITE
    sure, inverse = kernel.clearly_definite(K, DEFINITE)
    assert not (sure & ~exact).any()
    assert sure.sum() > 0.5 * exact.sum()
    np.testing.assert_array_equal(CompiledRobot._definite(K)[0], exact)
    # where certain, the inverse from the same factor (the compliance),
    # equal to LAPACK's to round-off times the condition number
    lapack = np.linalg.inv(K[sure])
    w_unit = np.linalg.eigvalsh(unit_diagonal(K[sure]))
    error = np.abs(inverse[sure] - lapack).max(axis=(1, 2)) / np.abs(lapack).max(axis=(1, 2))
    assert np.all(error < 1e-14 * w_unit[:, -1] / w_unit[:, 0])
    np.testing.assert_array_equal(inverse[sure], np.swapaxes(inverse[sure], 1, 2))
    assert np.isnan(inverse[~sure]).all()


def test_compiled_regularity_certificate_equals_the_numpy_one():
    """The kernel's regularity certificate (Cholesky bound on the scaled
    Gram matrix) accepts and refuses the same Jacobians as the NumPy one:
    random ones, nearly dependent columns and zero columns among them."""
    from pkmcli.engine.certificates import REGULAR_GAP, clearly_regular
    from pkmcli.engine.kernels import kinematics as kernel

    rng = np.random.default_rng(0)
    for shape in ((300, 31, 16), (300, 6, 3)):
        J = rng.normal(size=shape)
        J[::7, :, 0] = J[::7, :, 1] * (1 + 1e-9)
        J[::11, :, 2] = 0.0
        J[::13, :, 1] = J[::13, :, 0] * (1 + 1e-3)  # dependent, but clearly not singular
        expected = clearly_regular(J)
        assert 0 < expected.sum() < len(J)
        np.testing.assert_array_equal(kernel.clearly_regular(J, REGULAR_GAP), expected)


@pytest.mark.parametrize("path", KINEMATIC_FILES, ids=lambda p: p.name)
def test_compiled_geometry_equals_the_numpy_reference(path):
    """Node positions, beam, joint and spring frames by the geometry kernel
    (:mod:`pkmcli.engine.kernels.geometry`) equal GeometryMap's to round-off
    at poses around the file's configuration."""
    from pkmcli.engine.kernels.geometry import geometry

    robot = pkmcli.load(path)
    if not robot.actuated:
        return
    compiled = robot.compiled()
    kin = compiled.kinematics
    q = kin.q_ref + np.random.default_rng(2).uniform(-1, 1, (20, kin.q_ref.size)) * np.radians(4.0)
    poses = kin.forward(q)
    idx = np.flatnonzero(poses.ok)
    if idx.size == 0:  # idle motions (delta-clavel), or a review case whose q cannot move freely
        assert not kin.certifies or path.parent.name == "cases"
        return
    ref = compiled.geometry(poses.R[idx], poses.t[idx])
    *arrays, placed = geometry(compiled.geometry, poses.R[idx], poses.t[idx])
    assert placed.all()
    for a, b in zip(arrays, (ref.positions, ref.beam_frames, ref.relation_frames, ref.spring_frames)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15 * max(1.0, kin.L))


def test_compiled_geometry_marks_a_degenerate_beam():
    """A beam of zero length at a pose (NumPy would raise) is marked, so
    that the exact path handles that pose."""
    from pkmcli.engine.kernels.geometry import geometry

    robot = pkmcli.load(ROBOTS / "delta.yaml")
    compiled = robot.compiled()
    kin = compiled.kinematics
    poses = kin.forward(kin.q_ref[None])
    gm = compiled.geometry
    saved = gm.beam_d0.copy()
    try:
        gm.beam_d0[0] = 0.0
        *_, placed = geometry(gm, poses.R, poses.t)
    finally:
        gm.beam_d0[:] = saved
    assert not placed.any()


def test_compiled_gram_eigenvalues_equal_lapacks():
    """The kernel's eigenvalues of JᵀJ (Householder and root-free implicit
    QL) equal LAPACK's to ε·λ_max, and the condition numbers they give
    (below 1e4, where the Gram matrix is used) to 1e-12, graded and
    rank-deficient Jacobians included, and Jacobians scaled far from 1
    (the QL squares the off-diagonals: they must neither overflow nor
    underflow)."""
    from pkmcli.engine.kernels import kinematics as kernel

    rng = np.random.default_rng(0)
    for shape, scale in (((100, 31, 16), 1.0), ((100, 28, 16), 1.0), ((100, 6, 3), 1.0), ((50, 40, 21), 1.0),
                         ((50, 28, 16), 1e100), ((50, 28, 16), 1e-140)):
        J = rng.normal(size=shape) * scale
        J[::3] *= np.logspace(0, -6, shape[2])  # condition numbers up to 1e6
        J[::7, :, 0] = 0.0
        ours = kernel.gram_eigenvalues(J)
        lapack = np.linalg.eigvalsh(np.swapaxes(J, 1, 2) @ J)
        assert np.all(np.abs(ours - lapack).max(axis=1) <= 1e-14 * lapack[:, -1])
        regular = lapack[:, 0] > 1e-8 * lapack[:, -1]
        np.testing.assert_allclose(np.sqrt(ours[regular, -1] / ours[regular, 0]),
                                   np.sqrt(lapack[regular, -1] / lapack[regular, 0]), rtol=1e-12)


def test_kernels_give_the_same_bits_compiled_or_cached(tmp_path):
    """A freshly compiled kernel and the same kernel loaded from numba's
    cache give bit-identical results (fast-math reassociation did not: the
    first map after installation differed from later ones, and from Dask
    workers, in the last digits). Two processes on an empty cache."""
    import os
    import subprocess
    import sys

    script = (
        "import hashlib, numpy as np, pkmcli\n"
        "from pkmcli.engine.batched import PoseKind\n"
        f"c = pkmcli.load({str(ROBOTS / 'delta.yaml')!r}).compiled()\n"
        "xs = np.linspace(-0.3, 0.3, 5)\n"
        "g = np.array([(x, y, -1.1) for x in xs for y in xs])\n"
        "r = c.evaluate(PoseKind.TASK, g, np.array([100, 50, 200, 3, 5, 9.0]))\n"
        "assert r.batched.all()\n"
        "parts = (r.stiffness, r.compliance, r.displacement, r.q, r.task, r.kinematic_condition)\n"
        "print(hashlib.sha256(b''.join(a.tobytes() for a in parts)).hexdigest())\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    runs = [subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
            for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    assert runs[0].stdout == runs[1].stdout
    assert any((tmp_path / "cache").rglob("*.nbi"))  # the second run did load from the cache


def test_a_pose_the_kernel_cannot_condense_goes_to_the_exact_path(monkeypatch):
    """The condensation kernel leaves NaN where it cannot certify a pose;
    that pose alone goes to the exact path (the review found the whole
    batch failing on the NaN instead)."""
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    compiled = robot.compiled()
    original = type(compiled)._geometry

    def broken(self, R, t):  # pose 1 of every batch: beams without frames, no stiffness
        geo, placed = original(self, R, t)
        if len(placed) > 1:
            geo.beam_frames[1] = 0.0
        return geo, placed

    monkeypatch.setattr(type(compiled), "_geometry", broken)
    kind, values = _poses(robot, 3, np.random.default_rng(1))
    res = compiled.evaluate(kind, values, WRENCH)
    assert res.status == ["ok"] * 3
    assert list(res.batched) == [True, False, True]
    plain = robot.solve(tcp=values[1], wrench=WRENCH, exact=True)
    assert _relative(res.stiffness[1], plain.stiffness) < RTOL


def test_kernels_read_the_reference_thresholds_when_called(monkeypatch):
    """Thresholds shared with the NumPy reference are passed to the kernels
    at each call (numba would freeze another module's constants in its
    cache): an impossible pivot ratio refuses every pose."""
    from pkmcli.fem import blocks

    robot = pkmcli.load(ROBOTS / "delta.yaml")
    compiled = robot.compiled()
    kin = compiled.kinematics
    poses = kin.forward(kin.q_ref[None])
    geo, _ = compiled._geometry(poses.R, poses.t)
    assert condensed_stiffness(compiled.model, geo)[1].all()
    monkeypatch.setattr(blocks, "PIVOT_RATIO", 2.0)
    assert not condensed_stiffness(compiled.model, geo)[1].any()


def test_newton_kernel_does_not_take_nan_for_converged():
    """A NaN residual is not convergence, in the kernel as in NumPy (numba's
    max skips NaN)."""
    from pkmcli.engine.kernels import kinematics as kernel

    assert np.isnan(kernel._max_abs(np.array([0.0, np.nan, 1.0])))
    robot = pkmcli.load(ROBOTS / "delta.yaml")
    kin = robot.compiled().kinematics
    target = np.tile(kin.task_ref, (2, 1))
    target[0, 0] = np.nan
    _, converged, _ = kin._newton(kin.tk.reference(2), kin._ik, target)
    assert list(converged) == [False, True]


def test_ctrl_c_inside_compiled_code_is_an_interruption():
    """numba turns a Ctrl-C inside compiled code into a SystemError caused
    by the KeyboardInterrupt: pkm treats it as the interruption it is."""
    from pkmcli.cli.options import interrupted

    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as inner:
            raise SystemError("returned a result with an exception set") from inner
    except SystemError as exc:
        assert interrupted(exc)
    assert interrupted(KeyboardInterrupt()) and not interrupted(SystemError("other"))
