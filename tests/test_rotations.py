"""Rotation vectors and matrices (fem/frames.py): exp and log, one or many.

Reference: Rodrigues' formula, R = I + sin a [k]× + (1 − cos a) [k]×², for a
rotation by angle a about the unit axis k.
"""

import numpy as np

from pkmcli.fem.frames import exp_rotation, log_rotation, rotation_about


def test_exp_is_rodrigues_and_log_inverts_it():
    rng = np.random.default_rng(0)
    axes = rng.normal(size=(50, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(0.0, np.pi - 1e-3, 50)
    R = exp_rotation(axes * angles[:, None])
    for k in range(50):
        np.testing.assert_allclose(R[k], rotation_about(axes[k], angles[k]), atol=1e-14)
    np.testing.assert_allclose(log_rotation(R), axes * angles[:, None], atol=1e-12)


def test_one_rotation_zero_and_half_turn():
    assert exp_rotation(np.zeros(3)).shape == (3, 3)
    np.testing.assert_allclose(log_rotation(np.eye(3)), np.zeros(3), atol=0)
    # a half turn about (0, 0.6, 0.8): angle π, axis from the symmetric part
    k = np.array([0.0, 0.6, 0.8])
    phi = log_rotation(rotation_about(k, np.pi))
    np.testing.assert_allclose(np.abs(phi), np.pi * k, atol=1e-7)
    batch = log_rotation(np.stack([np.eye(3), rotation_about(k, np.pi)]))
    np.testing.assert_allclose(np.abs(batch[1]), np.pi * k, atol=1e-7)


def test_log_rotation_is_accurate_up_to_a_half_turn():
    # exp∘log is the identity (Rodrigues' formula); near a half turn the
    # skew part vanishes, and an arccos of the trace loses half the digits:
    # the angle comes from atan2 and the axis from the symmetric part there
    from pkmcli.fem.frames import exp_rotation, log_rotation

    rng = np.random.default_rng(180)
    for deg in (1e-6, 1.0, 90.0, 179.0, 179.99, 179.9999, 179.999999):
        k = rng.normal(size=(20, 3))
        r = k / np.linalg.norm(k, axis=1, keepdims=True) * np.radians(deg)
        assert np.abs(log_rotation(exp_rotation(r)) - r).max() < 1e-12, deg
    half = log_rotation(exp_rotation(np.array([0.0, 0.0, np.pi])))
    assert np.abs(np.abs(half) - [0, 0, np.pi]).max() < 1e-15
