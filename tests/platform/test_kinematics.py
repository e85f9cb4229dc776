"""Kinematics (note §2): rotation, IK, Jacobian, FK, reachability."""

import numpy as np
import pytest

from stewart_fapc.config.schema import Geometry
from stewart_fapc.platform import kinematics as kin


@pytest.fixture(scope="module")
def geometry():
    return Geometry()


def random_poses(geometry, n, seed=0, scale=1.0):
    """Reachable poses around home: +-80 mm, +-8 deg (and a stroke check)."""
    rng = np.random.default_rng(seed)
    amplitude = scale * np.array([0.08, 0.08, 0.08, np.radians(8), np.radians(8), np.radians(8)])
    poses = kin.home_pose(geometry) + rng.uniform(-1, 1, size=(n, 6)) * amplitude
    kin.check_reachable(poses, geometry)
    return poses


def test_rotation_is_rx_ry_rz_and_orthogonal():
    rng = np.random.default_rng(1)
    for alpha, beta, gamma in rng.uniform(-1.2, 1.2, size=(50, 3)):
        R = kin.bryant_rotation(alpha, beta, gamma)
        ca, sa, cb, sb, cg, sg = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
        Rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
        Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        Rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
        np.testing.assert_allclose(R, Rx @ Ry @ Rz, atol=1e-14)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(kin.bryant_angles(R), [alpha, beta, gamma], atol=1e-12)


def test_rotation_entry_32_is_the_corrected_one():
    # note §2.1: printed Eq. 2 has C_a S_b S_g + S_a S_g; correct is C_a S_b S_g + S_a C_g.
    alpha, beta, gamma = 0.3, -0.2, 0.7
    R = kin.bryant_rotation(alpha, beta, gamma)
    expected = np.cos(alpha) * np.sin(beta) * np.sin(gamma) + np.sin(alpha) * np.cos(gamma)
    assert R[2, 1] == pytest.approx(expected, abs=1e-15)


def test_rotation_batch_matches_scalar():
    angles = np.random.default_rng(2).uniform(-1, 1, size=(7, 3))
    batch = kin.bryant_rotation(angles[:, 0], angles[:, 1], angles[:, 2])
    for a, R in zip(angles, batch):
        np.testing.assert_allclose(R, kin.bryant_rotation(*a), atol=0)


def test_home_is_symmetric_mid_stroke(geometry):
    L = kin.home_lengths(geometry)
    np.testing.assert_allclose(L, L[0], rtol=1e-8)  # joints rounded to 1e-9 m
    assert 1.2 < L[0] < 1.6  # a driving-simulator leg (README geometry table)
    np.testing.assert_allclose(kin.strokes(kin.home_pose(geometry), geometry), 0.0, atol=1e-15)
    assert np.linalg.cond(kin.jacobian(kin.home_pose(geometry), geometry)) < 10


def test_ik_batch_matches_single_and_definition(geometry):
    poses = random_poses(geometry, 20, seed=3)
    batch = kin.inverse_kinematics(poses, geometry)
    b = np.asarray(geometry.base_joints)
    p = np.asarray(geometry.platform_joints)
    for q, L in zip(poses, batch):
        np.testing.assert_allclose(kin.inverse_kinematics(q, geometry), L, atol=0)
        R = kin.bryant_rotation(*q[3:])
        direct = [np.linalg.norm(q[:3] + R @ p[i] - b[i]) for i in range(6)]
        np.testing.assert_allclose(L, direct, atol=1e-15)


def test_jacobian_matches_central_differences(geometry):
    step = 1e-6
    for q in random_poses(geometry, 20, seed=4):
        J = kin.jacobian(q, geometry)
        numeric = np.empty((6, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = step
            numeric[:, j] = (kin.inverse_kinematics(q + dq, geometry)
                             - kin.inverse_kinematics(q - dq, geometry)) / (2 * step)
        np.testing.assert_allclose(J, numeric, atol=1e-8)


def test_jacobian_rate_matches_differences_of_leg_rates(geometry):
    rng = np.random.default_rng(5)
    for q in random_poses(geometry, 10, seed=5):
        qd = rng.uniform(-0.5, 0.5, 6)
        Jd = kin.jacobian_rate(q, qd, geometry)
        dt = 1e-6
        numeric = (kin.jacobian(q + dt * qd, geometry) - kin.jacobian(q - dt * qd, geometry)) / (2 * dt)
        np.testing.assert_allclose(Jd, numeric, atol=1e-7)
        # Second derivative of the leg lengths along a straight line in q: Lddot = Jdot qdot.
        h = 1e-4
        Lpp = (kin.inverse_kinematics(q + h * qd, geometry) - 2 * kin.inverse_kinematics(q, geometry)
               + kin.inverse_kinematics(q - h * qd, geometry)) / h**2
        np.testing.assert_allclose(Jd @ qd, Lpp, atol=1e-5)


def test_ik_fk_round_trip_200_poses_cold_and_warm(geometry):
    poses = random_poses(geometry, 200, seed=6)
    lengths = kin.inverse_kinematics(poses, geometry)
    previous = kin.home_pose(geometry)
    for q, L in zip(poses, lengths):
        cold = kin.forward_kinematics(L, geometry)
        np.testing.assert_allclose(cold[:3], q[:3], atol=1e-9)
        np.testing.assert_allclose(cold[3:], q[3:], atol=1e-9)
        warm = kin.forward_kinematics(L, geometry, initial_guess=q + 1e-3)
        np.testing.assert_allclose(warm, q, atol=1e-9)
        np.testing.assert_allclose(kin.inverse_kinematics(cold, geometry), L, atol=1e-10)
        previous = cold
    assert previous is not None


def test_fk_reports_non_convergence(geometry):
    with pytest.raises(kin.KinematicsError, match=r"residual .* after 2 iterations"):
        kin.forward_kinematics(kin.home_lengths(geometry) + 0.2, geometry, max_iterations=2)
    with pytest.raises(kin.KinematicsError, match="6 entries"):
        kin.forward_kinematics([1.0, 2.0], geometry)
    with pytest.raises(kin.KinematicsError, match="non-finite"):
        kin.forward_kinematics([np.nan] * 6, geometry)


def test_unreachable_pose_names_leg_length_and_limit(geometry):
    q = kin.home_pose(geometry)
    q[2] += 0.4  # 400 mm of heave: every leg past its +250 mm limit
    with pytest.raises(kin.KinematicsError, match=r"leg 1 stroke .* mm is past its upper limit 250.0 mm"):
        kin.check_reachable(q, geometry)
    q = kin.home_pose(geometry)
    q[0] = 0.6  # 600 mm of surge: legs 2 and 5 past +250 mm
    with pytest.raises(kin.KinematicsError, match=r"leg 2 stroke 303\.6 mm is past its upper"):
        kin.check_reachable(q, geometry)
    batch = np.tile(kin.home_pose(geometry), (5, 1))
    batch[3, 2] -= 0.3
    with pytest.raises(kin.KinematicsError, match=r"at t = 0\.0300 s .* lower limit -250\.0 mm"):
        kin.check_reachable(batch, geometry, times=np.arange(5) * 0.01)


def test_nan_pose_is_rejected(geometry):
    q = kin.home_pose(geometry)
    q[4] = np.nan
    with pytest.raises(kin.KinematicsError, match="component 4"):
        kin.inverse_kinematics(q, geometry)
    with pytest.raises(kin.KinematicsError, match=r"shape \(6,\)"):
        kin.inverse_kinematics(np.zeros(5), geometry)


def test_leg_motion_is_consistent_with_jacobian_and_differences(geometry):
    rng = np.random.default_rng(7)
    for q in random_poses(geometry, 10, seed=7):
        qd, qdd = rng.uniform(-0.5, 0.5, 6), rng.uniform(-2, 2, 6)
        L, Ld, Ldd = kin.leg_motion(q, qd, qdd, geometry)
        np.testing.assert_allclose(L, kin.inverse_kinematics(q, geometry), atol=1e-15)
        np.testing.assert_allclose(Ld, kin.jacobian(q, geometry) @ qd, atol=1e-13)
        np.testing.assert_allclose(
            Ldd, kin.jacobian(q, geometry) @ qdd + kin.jacobian_rate(q, qd, geometry) @ qd, atol=1e-7)
        # Along the parabola q(t) = q + qd t + qdd t^2 / 2, central differences of IK.
        h = 1e-4
        path = lambda t: q + qd * t + 0.5 * qdd * t**2  # noqa: E731
        numeric = (kin.inverse_kinematics(path(h), geometry) - 2 * L
                   + kin.inverse_kinematics(path(-h), geometry)) / h**2
        np.testing.assert_allclose(Ldd, numeric, atol=1e-5)


def test_batch_fk_matches_single(geometry):
    poses = random_poses(geometry, 50, seed=8)
    lengths = kin.inverse_kinematics(poses, geometry)
    batch = kin.forward_kinematics_batch(lengths, geometry)
    np.testing.assert_allclose(batch, poses, atol=1e-9)
    with pytest.raises(kin.KinematicsError, match=r"did not converge for sample \d+: residual"):
        kin.forward_kinematics_batch(lengths + 0.2, geometry, max_iterations=2, check=False)


def test_every_function_taking_a_pose_rejects_one_past_the_stroke(geometry):
    q = kin.home_pose(geometry)
    q[2] += 1.0  # 1 m above home
    zeros = np.zeros(6)
    calls = {
        "inverse_kinematics": lambda **k: kin.inverse_kinematics(q, geometry, **k),
        "strokes": lambda **k: kin.strokes(q, geometry, **k),
        "leg_vectors": lambda **k: kin.leg_vectors(q, geometry, **k),
        "jacobian": lambda **k: kin.jacobian(q, geometry, **k),
        "jacobian_rate": lambda **k: kin.jacobian_rate(q, zeros, geometry, **k),
        "leg_motion": lambda **k: kin.leg_motion(q, zeros, zeros, geometry, **k),
    }
    for name, call in calls.items():
        with pytest.raises(kin.KinematicsError,
                           match=r"unreachable: leg 1 stroke \d+\.\d mm is past its upper limit "
                                 r"250\.0 mm"):
            call()
        call(check=False)  # a workspace study may evaluate it on purpose
    np.testing.assert_allclose(kin.inverse_kinematics(q, geometry, check=False),
                               np.linalg.norm(kin.leg_vectors(q, geometry, check=False), axis=1))
    assert np.all(kin.strokes(q, geometry, check=False) > 0.25)
    batch = np.tile(kin.home_pose(geometry), (4, 1))
    batch[2, 0] = 0.6  # 600 mm of surge: leg 2 at +303.6 mm
    with pytest.raises(kin.KinematicsError, match=r"at sample 2 is unreachable: leg 2 stroke 303\.6 mm"):
        kin.inverse_kinematics(batch, geometry)


def test_fk_rejects_lengths_outside_the_stroke(geometry):
    home = kin.home_lengths(geometry)
    with pytest.raises(kin.KinematicsError,
                       match=r"outside the stroke: leg 1 length 4\.27\d+ m is stroke 2851\.8 mm, "
                             r"past its upper limit 250\.0 mm \(lengths \[1\.17\d+, 1\.67\d+\] m\)"):
        kin.forward_kinematics(3 * home, geometry)
    # Unchecked, it solves for the pose of the issue: 4.2 m high.
    assert kin.forward_kinematics(3 * home, geometry, check=False)[2] == pytest.approx(4.2, abs=0.05)
    short = np.tile(home, (3, 1))
    short[1, 4] -= 0.3
    with pytest.raises(kin.KinematicsError, match=r"\(sample 1\) .* leg 5 .* lower limit -250\.0 mm"):
        kin.forward_kinematics_batch(short, geometry)
    assert np.all(np.isfinite(kin.forward_kinematics_batch(short, geometry, check=False)))


def test_a_pose_at_a_stroke_limit_survives_the_round_trip(geometry):
    # Heave until every leg is exactly at its upper limit: FK of those lengths, then IK.
    lengths = kin.home_lengths(geometry) + geometry.stroke_upper
    pose = kin.forward_kinematics(lengths, geometry)
    np.testing.assert_allclose(kin.strokes(pose, geometry), geometry.stroke_upper, atol=1e-10)
    kin.jacobian(pose, geometry)
    with pytest.raises(kin.KinematicsError, match="past its upper limit"):
        kin.forward_kinematics(lengths + 1e-6, geometry)


def test_home_lengths_are_computed_once_per_geometry_and_returned_as_new_arrays(geometry):
    first = kin.home_lengths(geometry)
    assert np.array_equal(first, kin._lengths(kin.home_pose(geometry)[None], geometry)[0])
    first[:] = 0.0  # the caller's own array
    assert np.all(kin.home_lengths(geometry) > 0.0)
    higher = Geometry(**{**geometry.__dict__, "home_height": geometry.home_height + 0.1})
    assert np.all(kin.home_lengths(higher) > kin.home_lengths(geometry))
