"""The safety supervisor's law, tick by tick against hand calculations."""

import math

import numpy as np
import pytest

from stewart_fapc.config import loader
from stewart_fapc.live import supervisor_law as law
from stewart_fapc.live.supervisor import parked_offset
from stewart_fapc.platform import kinematics

H = 0.01


@pytest.fixture(scope="module")
def geometry():
    return loader.load_scenario("default").geometry


class Run:
    """Drives the law tick by tick, recording every output and event."""

    def __init__(self, geometry, params=None):
        self.params = params or law.SupervisorParams(period=H)
        self.geometry = geometry
        self.home = kinematics.home_pose(geometry)
        self.parked = parked_offset(geometry, self.params.park_margin)
        self.state = law.initial_state(self.parked)
        self.k = 0
        self.poses, self.rates, self.accelerations, self.modes, self.events = [], [], [], [], []

    def strokes_of(self, offset):
        return kinematics.strokes(self.home + offset, self.geometry, check=False)

    def tick(self, cue=np.zeros(6), age=0.0, run=True):
        t = self.k * H
        self.state, out, events = law.supervise(
            self.params, self.state, t, cue, age, run, self.parked, self.strokes_of,
            (self.geometry.stroke_lower, self.geometry.stroke_upper))
        self.k += 1
        self.poses.append(out.pose)
        self.rates.append(out.rate)
        self.accelerations.append(out.acceleration)
        self.modes.append(self.state.mode)
        self.events.extend(events)
        return out

    def until_running(self):
        for _ in range(int(round(self.params.soft_start_time / H)) + 1):
            self.tick(age=math.inf)
        assert self.state.mode == law.RUNNING
        return self

    def reasons(self):
        return [event.reason for event in self.events]


def test_parked_pose_puts_every_leg_at_its_margin(geometry):
    parked = parked_offset(geometry, 0.05)
    strokes = kinematics.strokes(kinematics.home_pose(geometry) + parked, geometry)
    np.testing.assert_allclose(strokes, geometry.stroke_lower + 0.05, atol=1e-8)
    assert parked[2] < 0 and np.all(parked[[0, 1, 3, 4, 5]] == 0)


def test_quintic_blend_by_hand():
    assert law.quintic(0.5) == (0.5, 1.875, 0.0)
    assert law.quintic(0.0) == (0.0, 0.0, 0.0) and law.quintic(1.0)[0] == 1.0
    assert law.quintic(2.0)[0] == 1.0 and law.quintic(-1.0)[0] == 0.0


def test_soft_start_raises_the_platform_from_parked_to_neutral(geometry):
    run = Run(geometry)
    run.tick()
    assert run.reasons()[0].startswith("soft start")
    half = int(round(run.params.soft_start_time / H / 2))
    for _ in range(half):
        run.tick()
    # At half the soft start the blend is at quintic(0.5) = 0.5 of the way (the limiter
    # follows a target within its limits exactly).
    np.testing.assert_allclose(run.poses[half], 0.5 * run.parked, atol=1e-12)
    run.until_running()
    np.testing.assert_allclose(run.poses[-1], 0.0, atol=1e-12)
    assert "neutral reached" in run.reasons()[1]
    assert np.max(np.abs(run.rates)) <= 0.3 and not any("limit" in r for r in run.reasons())


def test_the_cue_fades_in_only_with_valid_telemetry_and_is_then_followed(geometry):
    run = Run(geometry).until_running()
    cue = np.array([0.05, -0.02, 0.01, 0.02, -0.03, 0.04])
    for _ in range(20):
        run.tick(cue, age=math.inf)
    np.testing.assert_allclose(run.poses[-1], 0.0, atol=1e-12)  # no telemetry yet: neutral
    for _ in range(int(round(run.params.fade_time / H)) + 10):
        run.tick(cue, age=0.0)
    np.testing.assert_allclose(run.poses[-1], cue, atol=1e-12)
    assert "telemetry valid: fading the cue in" in run.reasons()


def test_watchdog_washes_out_after_100_ms_then_parks_after_2_s_and_stays_parked(geometry):
    run = Run(geometry).until_running()
    cue = np.array([0.08, 0.0, 0.0, 0.0, 0.1, 0.0])
    for _ in range(60):
        run.tick(cue, age=0.0)
    start = run.k
    lost = None
    while run.k < start + 400:
        age = (run.k - start + 1) * H
        run.tick(cue, age=age)
        if lost is None and any("wash out" in r for r in run.reasons()):
            lost = run.k - 1
    assert (lost - start + 1) * H == pytest.approx(0.11)  # the first tick with age > 0.1 s
    neutral = next(k for k in range(lost, run.k) if np.max(np.abs(run.poses[k])) < 1e-3)
    assert (neutral - start) * H <= 0.5
    parking = next(k for k in range(run.k) if run.modes[k] == law.PARKING)
    assert (parking - start + 1) * H == pytest.approx(2.01)
    parked = next(k for k in range(parking, run.k) if run.modes[k] == law.PARKED)
    assert (parked - start) * H <= 3.0
    np.testing.assert_allclose(run.poses[-1], run.parked, atol=1e-9)
    for _ in range(50):  # telemetry back: latched, no restart
        run.tick(cue, age=0.0)
    assert run.state.mode == law.PARKED and run.state.latched


def test_the_return_freezes_the_pose_and_is_a_quintic_the_cue_cannot_push(geometry):
    run = Run(geometry).until_running()
    cue = np.array([0.08, 0.0, 0.0, 0.0, 0.1, 0.0])
    for _ in range(60):
        run.tick(cue, age=0.0)
    start = run.k
    for j in range(60):  # stale from here; the washout's cue keeps moving, and is ignored
        run.tick(cue * (1.0 + 0.5 * j), age=0.2)
    # The watchdog froze the pose of the tick before (= the cue, followed exactly) and
    # blends it to neutral along quintic(u), u = (t - t_start) / return_time, within the
    # limits, so followed exactly. By hand: tick 13 after the start, u = 0.13 / 0.39 = 1/3,
    # quintic(1/3) = (1/27)(10 - 5 + 2/3) = 17/81, so the pose is 64/81 of the cue.
    T = run.params.return_time
    assert T == 0.39
    np.testing.assert_allclose(run.poses[start + 13], 64 / 81 * cue, atol=1e-12)
    np.testing.assert_allclose(run.poses[start + int(round(T / H))], 0.0, atol=1e-12)
    assert any("a return over 0.39 s" in r for r in run.reasons())
    # Telemetry back: the live cue fades in again (over fade_time) from neutral.
    for _ in range(int(round(run.params.fade_time / H)) + 10):
        run.tick(cue, age=0.0)
    np.testing.assert_allclose(run.poses[-1], cue, atol=1e-12)
    assert not run.state.returning and run.reasons()[-1] == "telemetry valid: fading the cue in"


def test_return_times_by_hand():
    v, a = np.array([0.8, 1.5]), np.array([8.0, 15.0])
    # Bang-coast-bang: 0.25 m at 0.8 m/s, 8 m/s^2: 0.25/0.8 + 0.8/8 = 0.4125 s; 0.5 rad at
    # 1.5 rad/s, 15 rad/s^2: 0.5/1.5 + 0.1 = 0.4333 s (the worst pose of the default box).
    assert law.time_optimal_return_time([0.25, 0.0], v, a) == pytest.approx(0.4125)
    assert law.time_optimal_return_time([0.25, 0.5], v, a) == pytest.approx(0.5 / 1.5 + 0.1)
    assert law.time_optimal_return_time([0.02, 0.0], v, a) == pytest.approx(2 * math.sqrt(0.02 / 8))
    # Quintic: 1.875 d / v or sqrt(5.7735 d / a): 0.1 m -> max(0.234, 0.269) = 0.2687 s.
    assert law.quintic_return_time([0.1, 0.0], v, a) == pytest.approx(math.sqrt(
        10 * math.sqrt(3) / 3 * 0.1 / 8))
    assert law.quintic_return_time([0.0, 0.5], v, a) == pytest.approx(1.875 * 0.5 / 1.5)
    # The default return (0.39 s) keeps within the default limits up to 0.166 m, 0.312 rad.
    p = law.SupervisorParams()
    d = np.minimum(np.asarray(p.velocity_limit) * p.return_time / 1.875,
                   np.asarray(p.acceleration_limit) * p.return_time**2 / (10 * math.sqrt(3) / 3))
    np.testing.assert_allclose(d, [0.1664, 0.1664, 0.1664, 0.312, 0.312, 0.312], atol=1e-4)
    assert law.quintic_return_time(d, p.velocity_limit, p.acceleration_limit) == \
        pytest.approx(p.return_time)
    # From the worst pose of the box nothing returns within 0.5 s of the last packet.
    assert p.neutral_timeout + p.period + law.time_optimal_return_time(
        p.pose_limit, p.velocity_limit, p.acceleration_limit) > 0.5


def test_park_request_parks_from_running(geometry):
    run = Run(geometry).until_running()
    for _ in range(10):
        run.tick(np.zeros(6), age=0.0)
    run.tick(np.zeros(6), age=0.0, run=False)
    assert run.state.mode == law.PARKING and "park requested" in run.reasons()[-1]
    for _ in range(int(round(run.params.park_time / H)) + 1):
        run.tick(np.zeros(6), age=0.0, run=False)
    assert run.state.mode == law.PARKED and run.reasons()[-1] == "parked"


def test_no_telemetry_ever_parks_two_seconds_after_neutral(geometry):
    run = Run(geometry).until_running()
    start = run.k - 1
    for _ in range(250):
        run.tick(np.zeros(6), age=1e30)
    parking = next(k for k in range(run.k) if run.modes[k] == law.PARKING)
    assert (parking - start) * H == pytest.approx(2.01)


def test_pose_and_stroke_limits_clip_the_cue_and_are_logged(geometry):
    run = Run(geometry).until_running()
    limit = np.asarray(run.params.pose_limit)
    big_surge = np.array([1.0, 0, 0, 0, 0, 0])
    for _ in range(200):
        run.tick(big_surge, age=0.0)
    assert run.poses[-1][0] == pytest.approx(limit[0]) or \
        np.all(run.strokes_of(run.poses[-1]) <= geometry.stroke_upper - run.params.stroke_margin + 1e-9)
    assert any(r.startswith("pose limit acting (surge)") for r in run.reasons())
    # A heave and pitch inside the box but past the strokes is scaled towards neutral.
    run2 = Run(geometry).until_running()
    cue = np.array([0.0, 0.0, 0.19, 0.0, 0.3, 0.0])
    for _ in range(200):
        run2.tick(cue, age=0.0)
    x = run2.strokes_of(run2.poses[-1])
    assert np.max(x) <= geometry.stroke_upper - run2.params.stroke_margin + 1e-6
    assert np.min(x) >= geometry.stroke_lower + run2.params.stroke_margin - 1e-6
    assert "stroke limit acting" in run2.reasons()
    scale, scaled = law.limit_to_strokes(cue, run2.strokes_of, geometry.stroke_lower + 0.02,
                                         geometry.stroke_upper - 0.02)
    np.testing.assert_allclose(run2.poses[-1], scaled, atol=1e-9)
    assert 0.0 < scale < 1.0


def test_velocity_and_acceleration_limits_hold_on_every_tick(geometry):
    run = Run(geometry).until_running()
    rng = np.random.default_rng(7)
    for k in range(300):  # a random step every 10 ticks, within the pose box
        if k % 10 == 0:
            cue = rng.uniform(-1, 1, 6) * np.array([0.1, 0.1, 0.05, 0.1, 0.1, 0.1])
        run.tick(cue, age=0.0)
    v = np.abs(np.array(run.rates))
    a = np.abs(np.array(run.accelerations))
    assert np.all(v <= np.asarray(run.params.velocity_limit) + 1e-12)
    assert np.all(a <= np.asarray(run.params.acceleration_limit) + 1e-9)
    assert "velocity limit acting" in run.reasons() or "acceleration limit acting" in run.reasons()
    # The trajectory is a double integrator: q[k] = q[k-1] + h v[k], v[k] = v[k-1] + h a[k].
    q, rate, acc = (np.array(x) for x in (run.poses, run.rates, run.accelerations))
    np.testing.assert_allclose(q[1:], q[:-1] + H * rate[1:], atol=1e-12)
    np.testing.assert_allclose(rate[1:], rate[:-1] + H * acc[1:], atol=1e-12)


def test_limiter_by_hand():
    v_max, a_max = np.full(6, 1.0), np.full(6, 10.0)
    target = np.full(6, 0.005)  # moving 0.5 m/s from rest: needs 50 m/s^2, gets 10
    pose, rate, acc, v_hit, a_hit = law.rate_acceleration_limit(
        np.zeros(6), np.zeros(6), np.zeros(6), target, H, v_max, a_max)
    np.testing.assert_allclose(rate, 0.1)  # h a_max
    np.testing.assert_allclose(pose, 0.001)
    np.testing.assert_allclose(acc, 10.0)
    assert not v_hit and a_hit
    # A target within the limits, with no lag, is followed exactly.
    pose, rate, acc, v_hit, a_hit = law.rate_acceleration_limit(
        np.full(6, 0.01), np.full(6, 0.1), np.full(6, 0.01), np.full(6, 0.0115), H, v_max, a_max)
    np.testing.assert_allclose(pose, 0.0115)
    np.testing.assert_allclose(rate, 0.15)
    np.testing.assert_allclose(acc, 5.0)
    assert not (v_hit or a_hit)


def test_step_target_has_no_overshoot():
    v_max, a_max = np.full(6, 0.8), np.full(6, 8.0)
    pose, rate, previous = np.zeros(6), np.zeros(6), np.zeros(6)
    target = np.full(6, 0.2)
    trace = []
    for _ in range(150):
        pose, rate, _, _, _ = law.rate_acceleration_limit(pose, rate, previous, target, H,
                                                          v_max, a_max)
        previous = target
        trace.append(pose[0])
    assert max(trace) <= 0.2 + 1e-12 and trace[-1] == pytest.approx(0.2, abs=1e-6)


def test_non_finite_cue_never_passes(geometry):
    run = Run(geometry).until_running()
    for _ in range(50):
        run.tick(np.array([np.nan, 0, 0, 0, 0, 0]), age=0.0)
    assert np.all(np.isfinite(run.poses))
    np.testing.assert_allclose(run.poses[-1], 0.0, atol=1e-15)
    assert "non-finite cue replaced by neutral" in run.reasons()


def test_state_vector_round_trip(geometry):
    run = Run(geometry).until_running()
    run.tick(np.full(6, 0.01), age=0.0)
    vector = law.state_to_vector(run.state)
    assert vector.shape == (law.STATE_SIZE,)
    back = law.state_from_vector(vector)
    np.testing.assert_array_equal(law.state_to_vector(back), vector)
    assert back.mode == run.state.mode and back.active == run.state.active


@pytest.mark.parametrize("field, value, match", [
    ("fade_time", 0.0, "supervisor.fade_time"),
    ("return_time", -1.0, "supervisor.return_time"),
    ("velocity_limit", (1.0,) * 5, "supervisor.velocity_limit"),
    ("park_timeout", 0.05, "supervisor.park_timeout"),
    ("stroke_margin", -0.1, "supervisor.stroke_margin"),
])
def test_bad_params_name_the_field(field, value, match):
    params = law.SupervisorParams(**{field: value})
    with pytest.raises(ValueError, match=match):
        law.check_params(params)


def _central(values):
    """(f[k+1] - f[k-1]) / 2h for the interior ticks."""
    values = np.asarray(values)
    return (values[2:] - values[:-2]) / (2 * H)


def test_feedforward_motion_is_the_analytic_derivative_of_the_pose(geometry):
    params = law.SupervisorParams(period=H, soft_start_time=0.6)
    run = Run(geometry, params)
    ff_rates, ff_accelerations, targets_followed = [], [], []

    def tick(*args, **kwargs):
        out = run.tick(*args, **kwargs)
        ff_rates.append(out.feedforward_rate)
        ff_accelerations.append(out.feedforward_acceleration)

    for _ in range(61):  # the soft start, from parked to neutral
        tick(age=math.inf)
    soft = slice(1, 58)  # tick 60 is RUNNING (the limiter's rates), outside the differences
    cue = np.array([0.08, 0.0, 0.0, 0.0, 0.1, 0.0])
    for _ in range(60):
        tick(cue, age=0.0)
    start = run.k
    for _ in range(50):
        tick(cue, age=0.2)  # the return (the stale cue is ignored)
    ret = slice(start + 1, start + 38)  # inside the quintic (its ends are C2, not C3)
    T = params.return_time
    # By hand at u = (t - t_start) / T = 1/3 (tick 13 of the return): the pose is
    # (1 - s(u)) cue, so its rate is -s'(u) cue / T, s'(1/3) = 30 (1/9) (4/9) = 40/27, and its
    # acceleration -s''(u) cue / T^2, s''(1/3) = 60 (1/3) (2/3) (1/3) = 40/9.
    np.testing.assert_allclose(ff_rates[start + 13], -40 / 27 * cue / T, rtol=1e-12)
    np.testing.assert_allclose(ff_accelerations[start + 13], -40 / 9 * cue / T**2, rtol=1e-12)
    # Against finite differences of the pose (central: O(h^2), here < 2e-3 m/s and
    # 0.03 m/s^2 by the quintic's third and fourth derivatives; the limiter's backward
    # differences, which lag by h/2 and h, are off by ~0.015 m/s and ~0.8 m/s^2).
    poses, rates = np.array(run.poses), np.array(ff_rates)
    accelerations = np.array(ff_accelerations)
    for part in (soft, ret):
        inner = slice(part.start, part.stop)
        fd_rate = _central(poses[inner.start - 1:inner.stop + 1])
        fd_acceleration = _central(rates[inner.start - 1:inner.stop + 1])
        np.testing.assert_allclose(rates[inner], fd_rate, atol=2e-3)
        np.testing.assert_allclose(accelerations[inner], fd_acceleration, atol=0.03)
        assert np.max(np.abs(accelerations[inner])) > 1.0  # a real motion, not zeros
    limiter_rate = np.array(run.rates)[ret]
    assert np.max(np.abs(limiter_rate - _central(poses[ret.start - 1:ret.stop + 1]))) > 5e-3
    # The park (a quintic over park_time) too.
    for _ in range(200):
        tick(age=3.0)
    park_start = next(i for i, m in enumerate(run.modes) if m == law.PARKING)
    park = slice(park_start + 1, park_start + int(round(params.park_time / H)) - 1)
    np.testing.assert_allclose(np.array(ff_rates)[park],
                               _central(np.array(run.poses)[park.start - 1:park.stop + 1]),
                               atol=2e-3)
    # On the live cue (not a known blend) they are the limiter's own.
    np.testing.assert_array_equal(ff_rates[start - 1], run.rates[start - 1])


def test_feedforward_motion_falls_back_to_the_limiter_when_it_acts():
    pose, rate, acceleration = np.full(6, 0.1), np.full(6, 0.2), np.full(6, 0.3)
    target = np.full(6, 0.1)
    analytic = (np.full(6, 9.0), np.full(6, 99.0))
    assert np.all(law.feedforward_motion(pose, rate, acceleration, target, *analytic,
                                         False)[0] == 9.0)
    for limited, moved in ((True, target), (False, target + 2e-6)):  # limited, or lagging
        out = law.feedforward_motion(pose, rate, acceleration, moved, *analytic, limited)
        np.testing.assert_array_equal(out[0], rate)
        np.testing.assert_array_equal(out[1], acceleration)
    out = law.feedforward_motion(pose, rate, acceleration, target, None, None, False)
    np.testing.assert_array_equal(out[0], rate)
