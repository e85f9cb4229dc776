"""platform.batched: numpy's einsum of the batched rotations, bit for bit."""

import numpy as np
import pytest

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.platform import batched, kinematics


def same_bits(a, b) -> bool:
    return (a.shape == b.shape and np.array_equal(a, b)
            and np.array_equal(np.signbit(a), np.signbit(b)))


def test_the_probe_decides_once_and_the_formula_is_used_here():
    batched.rotate_points(np.eye(3)[None], np.ones((6, 3)))
    assert batched.FORMULA is batched._probe()
    # On this project's machines the formula is einsum's (else every call is einsum: the
    # tests below pass either way, this one says which path they cover).
    assert batched.FORMULA


@pytest.mark.parametrize("n", [1, 3, 8, 351, 1001])
def test_rotate_points_is_einsum_on_random_batches(n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        R = rng.standard_normal((n, 3, 3)) * 10.0 ** rng.integers(-8, 8, (n, 3, 3))
        R[rng.random(R.shape) < 0.2] = -0.0
        p = rng.standard_normal((6, 3))
        assert same_bits(batched.rotate_points(R, p), np.einsum("nij,kj->nki", R, p))


@pytest.mark.parametrize("n", [1, 3, 8, 1001])
def test_rotate_rows_is_einsum_on_random_batches(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(20):
        R = rng.standard_normal((6, 3, 3))
        v = rng.standard_normal((n, 6, 3)) * 10.0 ** rng.integers(-8, 8, (n, 6, 3))
        v[rng.random(v.shape) < 0.2] = 0.0
        assert same_bits(batched.rotate_rows(R, v), np.einsum("kij,nkj->nki", R, v))


def test_the_platforms_rotations_are_einsums():
    # Bryant rotations of poses of the reference's range, the paper geometry's joints.
    geometry = load_scenario("simulation").geometry
    _, p = kinematics._joints(geometry)
    rng = np.random.default_rng(7)
    q = kinematics.home_pose(geometry) + rng.uniform(-0.2, 0.2, (1001, 6))
    q[::7, 3:] = 0.0  # level poses: exact zeros in R
    R = kinematics.bryant_rotation(q[:, 3], q[:, 4], q[:, 5])
    assert same_bits(batched.rotate_points(R, p), np.einsum("nij,kj->nki", R, p))


def test_other_layouts_fall_back_to_einsum():
    rng = np.random.default_rng(3)
    R = rng.standard_normal((5, 3, 3)).transpose(0, 2, 1)  # not C-contiguous
    p = rng.standard_normal((6, 3))
    assert same_bits(batched.rotate_points(R, p), np.einsum("nij,kj->nki", R, p))
    wide = rng.standard_normal((5, 3, 4))  # not 3x3: einsum's own error or result
    with pytest.raises(ValueError):
        batched.rotate_points(wide, p)


def test_forward_kinematics_is_the_einsum_versions(monkeypatch):
    # The whole Newton iteration with the formula, and with einsum everywhere (FORMULA off).
    geometry = load_scenario("simulation").geometry
    rng = np.random.default_rng(11)
    q = kinematics.home_pose(geometry) + rng.uniform(-0.05, 0.05, (500, 6))
    lengths = kinematics._lengths(q, geometry) + rng.normal(0.0, 1e-6, (500, 6))
    guess = q + rng.normal(0.0, 1e-4, q.shape)
    fast = kinematics.forward_kinematics_batch(lengths, geometry, initial_guess=guess)
    monkeypatch.setattr(batched, "FORMULA", False)
    slow = kinematics.forward_kinematics_batch(lengths, geometry, initial_guess=guess)
    assert same_bits(fast, slow)


@pytest.mark.parametrize("n", [1, 4, 351, 1001])
def test_multiply_rows_is_einsum_on_the_jacobians_layout(n):
    rng = np.random.default_rng(200 + n)
    for _ in range(20):
        J = rng.standard_normal((n, 6, 6)) * 10.0 ** rng.integers(-8, 8, (n, 6, 6))
        J[rng.random(J.shape) < 0.2] = -0.0
        T = rng.standard_normal((n, 3, 3))
        T[:, 0, 1] = 0.0
        assert same_bits(batched.multiply_rows(J[..., 3:], T),
                         np.einsum("nkj,nji->nki", J[..., 3:], T))


def test_the_jacobian_is_the_einsum_versions(monkeypatch):
    geometry = load_scenario("simulation").geometry
    rng = np.random.default_rng(5)
    q = kinematics.home_pose(geometry) + rng.uniform(-0.1, 0.1, (300, 6))
    fast = kinematics._jacobian_batch(q, geometry)
    monkeypatch.setattr(batched, "FORMULA", False)
    assert same_bits(fast, kinematics._jacobian_batch(q, geometry))
