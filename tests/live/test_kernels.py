"""The live tick's compiled twins (live.kernels) against the numpy laws they replace."""

import math

import numpy as np
import pytest

from stewart_fapc.config import loader
from stewart_fapc.live import kernels
from stewart_fapc.live import supervisor_law as law
from stewart_fapc.live.supervisor import SafetySupervisor, reference_from_pose
from stewart_fapc.platform import kinematics

H = 0.01
BOX = np.array([0.25, 0.25, 0.2, 0.35, 0.35, 0.5])


@pytest.fixture(scope="module")
def geometry():
    return loader.load_scenario("washout-braking").geometry


@pytest.fixture(scope="module")
def poses(geometry):
    rng = np.random.default_rng(7)
    return kinematics.home_pose(geometry) + rng.uniform(-1.0, 1.0, (500, 6)) * BOX


def test_leg_lengths_by_hand_for_a_pure_heave(geometry):
    # Level platform raised by w: l_i = [p_i - b_i]_xy, (home_height + w) - b_z + p_z.
    w = 0.037
    pose = kinematics.home_pose(geometry) + [0, 0, w, 0, 0, 0]
    b = np.asarray(geometry.base_joints, float).reshape(6, 3)
    p = np.asarray(geometry.platform_joints, float).reshape(6, 3)
    by_hand = [math.sqrt((p[i, 0] - b[i, 0]) ** 2 + (p[i, 1] - b[i, 1]) ** 2
                         + (pose[2] + p[i, 2] - b[i, 2]) ** 2) for i in range(6)]
    np.testing.assert_allclose(kernels.leg_lengths(pose, geometry), by_hand, rtol=0, atol=1e-15)


def test_leg_lengths_equal_the_numpy_inverse_kinematics(geometry, poses):
    np.testing.assert_allclose(kernels.leg_lengths(poses, geometry),
                               kinematics.inverse_kinematics(poses, geometry, check=False),
                               rtol=0, atol=1e-15)
    single = kernels.leg_lengths(poses[3], geometry)
    assert single.shape == (6,)
    np.testing.assert_allclose(single, kinematics.inverse_kinematics(poses[3], geometry,
                                                                     check=False), rtol=0,
                               atol=1e-15)
    with pytest.raises(ValueError, match="shape"):
        kernels.leg_lengths(np.zeros(5), geometry)


def test_pose_reference_kernel_equals_reference_from_pose(geometry, poses):
    home = kinematics.home_lengths(geometry)
    kernel = kernels.PoseReferenceKernel(geometry, H, home)
    rng = np.random.default_rng(3)
    for q in poses[:100]:
        qd, qdd = rng.normal(0, 0.5, 6), rng.normal(0, 5.0, 6)
        expected = reference_from_pose(q, qd, qdd, H, geometry, home)
        got = kernel(q, qd, qdd)
        # x_d to 1e-15 m; the differences divide by h and h^2 (their round-off grows so).
        np.testing.assert_allclose(got[0], expected[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(got[1], expected[1], rtol=0, atol=1e-13)
        np.testing.assert_allclose(got[2], expected[2], rtol=0, atol=1e-11)


def test_stroke_test_equals_the_numpy_one(geometry):
    dut = SafetySupervisor(law.SupervisorParams(period=H), geometry)
    lower, upper = geometry.stroke_lower + 0.02, geometry.stroke_upper - 0.02
    rng = np.random.default_rng(5)
    scales = np.linspace(0.0, 1.0, 17)
    inside_seen = outside_seen = 0
    for cue in rng.uniform(-1.5, 1.5, (200, 6)) * BOX:
        x = dut.strokes_of(np.outer(scales, cue))
        expected = np.all(np.isfinite(x) & (x >= lower) & (x <= upper), axis=1)
        got = dut.kernels.inside(scales, cue, lower, upper)
        np.testing.assert_array_equal(got, expected)
        inside_seen += int(np.sum(expected))
        outside_seen += int(np.sum(~expected))
        assert law.limit_to_strokes(cue, dut.strokes_of, lower, upper,
                                    inside=dut.kernels.inside)[0] == law.limit_to_strokes(
            cue, dut.strokes_of, lower, upper)[0]
    assert inside_seen > 100 and outside_seen > 100  # both outcomes exercised


def test_limiter_by_hand_and_against_the_law(geometry):
    dut = SafetySupervisor(law.SupervisorParams(period=H), geometry)
    v_max, a_max = np.full(6, 0.8), np.full(6, 8.0)
    # At rest, 0.1 m behind a still target: the catch-up rate min(0.1 / 4h, sqrt(8 * 0.1)) =
    # 0.894 m/s is cut to v_max = 0.8 (velocity limit), and that to h a_max = 0.08 m/s
    # (acceleration limit): pose 0.0008 m, acceleration 8 m/s^2.
    pose, rate, acceleration, velocity_acted, acceleration_acted = (
        dut.kernels.rate_acceleration_limit(np.zeros(6), np.zeros(6), np.full(6, 0.1),
                                            np.full(6, 0.1), H, v_max, a_max))
    np.testing.assert_allclose(rate, 0.08, rtol=0, atol=1e-15)
    np.testing.assert_allclose(pose, 0.0008, rtol=0, atol=1e-15)
    np.testing.assert_allclose(acceleration, 8.0, rtol=0, atol=1e-12)
    assert velocity_acted and acceleration_acted
    rng = np.random.default_rng(11)
    acted = [0, 0]
    for _ in range(500):
        args = (rng.normal(0, 0.05, 6), rng.normal(0, 0.5, 6), rng.normal(0, 0.05, 6),
                rng.normal(0, 0.05, 6))
        if rng.random() < 0.1:  # a target equal to the pose: lag 0, np.sign(0) = 0
            args = (args[0], args[1], args[0].copy(), args[0].copy())
        expected = law.rate_acceleration_limit(*args, H, v_max, a_max)
        got = dut.kernels.rate_acceleration_limit(*args, H, v_max, a_max)
        for a, b in zip(got[:3], expected[:3]):
            np.testing.assert_array_equal(a, b)
        assert got[3:] == expected[3:]
        acted[0] += expected[3]
        acted[1] += expected[4]
    assert acted[0] > 10 and acted[1] > 10


def test_supervise_with_the_kernels_equals_the_numpy_law(geometry):
    """A run through soft start, a live cue past the pose box and the strokes, the
    watchdog's return, the fade back in and the park: the same outputs and interventions."""
    params = law.SupervisorParams(period=H, soft_start_time=0.3)
    dut = SafetySupervisor(params, geometry)
    rng = np.random.default_rng(2)
    states = [law.initial_state(dut.parked)] * 2
    reasons = [[], []]
    cue = np.zeros(6)
    for k in range(1, 301):
        t = k * H
        cue = 0.97 * cue + rng.normal(0, 0.02, 6) * BOX
        if 100 < k < 140:  # surge and pitch past the pose box, together past the strokes
            cue = cue + BOX * [1.4, 0.0, 0.0, 0.0, 1.4, 0.0]
        if k == 150:  # cannot come from validated telemetry; replaced by neutral
            cue = cue.copy()
            cue[2] = np.nan
        elif k == 151:
            cue = np.zeros(6)
        age = 0.5 if 180 <= k < 220 else 0.005  # a 0.4 s gap: return, then fade in
        run = k < 280
        results = []
        for i, numerics in enumerate((None, dut.kernels)):
            state, out, events = law.supervise(params, states[i], t, cue, age, run, dut.parked,
                                               dut.strokes_of, dut.stroke_limits,
                                               kernels=numerics)
            states[i] = state
            reasons[i] += [e.reason for e in events]
            results.append(out)
        for field in ("pose", "rate", "acceleration", "feedforward_rate",
                      "feedforward_acceleration"):
            np.testing.assert_array_equal(getattr(results[1], field),
                                          getattr(results[0], field), err_msg=f"{field} at {t}")
        assert results[1].weight == results[0].weight
    assert reasons[1] == reasons[0]
    joined = " | ".join(reasons[0])
    for reason in ("pose limit acting", "stroke limit acting", "velocity limit acting",
                   "watchdog", "fading the cue in", "park requested", "non-finite cue"):
        assert reason in joined


def test_running_target_codes_by_hand(geometry):
    dut = SafetySupervisor(law.SupervisorParams(period=H), geometry)
    limit = np.asarray(law.SupervisorParams().pose_limit)
    lower, upper = geometry.stroke_lower + 0.02, geometry.stroke_upper - 0.02
    code, target = dut.kernels.running_target(np.full(6, 0.01), limit, lower, upper, 0.5)
    assert code == 0
    np.testing.assert_array_equal(target, np.full(6, 0.005))  # fits: weight * cue
    cue = np.array([0.3, 0, 0, 0, 0, 0])  # surge past the 0.25 m box, which the strokes allow
    code, target = dut.kernels.running_target(cue, limit, lower, upper, 1.0)
    assert code == 1
    np.testing.assert_array_equal(target, [0.25, 0, 0, 0, 0, 0])
    cue = np.array([0.25, 0, 0, 0, 0.35, 0])  # in the box, past the strokes: bit 1, unweighted
    code, target = dut.kernels.running_target(cue, limit, lower, upper, 0.5)
    assert code == 2
    np.testing.assert_array_equal(target, cue)
    assert dut.kernels.running_target(np.array([0, 0, np.inf, 0, 0, 0]), limit, lower, upper,
                                      1.0) == (-1, None)


def test_limit_and_follow_equals_the_two_laws(geometry):
    dut = SafetySupervisor(law.SupervisorParams(period=H), geometry)
    v_max, a_max = np.full(6, 0.8), np.full(6, 8.0)
    rng = np.random.default_rng(13)
    analytic_used = 0
    for n in range(400):
        pose, rate = rng.normal(0, 0.01, 6), rng.normal(0, 0.05, 6)
        previous = pose + rng.normal(0, 1e-4, 6) * (n % 2)  # every other: on the target
        target = previous + rate * H
        blend = (rng.normal(0, 0.05, 6), rng.normal(0, 0.5, 6)) if n % 3 else (None, None)
        expected = law.rate_acceleration_limit(pose, rate, previous, target, H, v_max, a_max)
        ff = law.feedforward_motion(expected[0], expected[1], expected[2], target, *blend,
                                    expected[3] or expected[4])
        got = dut.kernels.limit_and_follow(pose, rate, previous, target, H, v_max, a_max, *blend)
        for a, b in zip(got[:3] + got[5:], expected[:3] + ff):
            np.testing.assert_array_equal(a, b)
        assert got[3:5] == expected[3:]
        analytic_used += blend[0] is not None and np.array_equal(ff[0], blend[0])
    assert analytic_used > 50  # the analytic derivatives were passed on, not only the limiter's
