"""The live feedforward: its block against the law, and the return to neutral it speeds up.

Loopback only; every loop bounded (ticks counted, each packet waited for at most 1 s)."""

import numpy as np
import pytest

from stewart_fapc.config import loader
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.control.blocks.feedforward import feedforward_model
from stewart_fapc.control.blocks.payload_estimate import (REGRESSOR_DELTA,
                                                          payload_regressor_model)
from stewart_fapc.control.laws.feedforward import inverse_dynamics_forces
from stewart_fapc.control.laws.payload_estimate import PayloadEstimator, payload_regressor
from stewart_fapc.live import packets as p
from stewart_fapc.live.feedforward import LiveFeedforward
from stewart_fapc.live.replay import load_drive, telemetry_samples
from stewart_fapc.platform import kinematics

from tests.live.test_diagram import H, Harness

LEAD = 1e-5


def _scenario(preset, feedforward=None):
    scenario = loader.load_scenario("washout-braking")
    scenario.plant.engine = "mujoco"
    scenario = variant_scenario(scenario, scenario.controller, scenario.compensator, preset)
    if feedforward:
        scenario.control.feedforward = feedforward
    return scenario


def _motion(scenario):
    q = kinematics.home_pose(scenario.geometry) + [0.03, -0.02, 0.01, 0.02, 0.05, -0.04]
    return q, np.array([0.2, 0.1, -0.3, 0.4, -0.2, 0.3]), np.array([3.0, -2.0, 5.0, 4.0, -6.0, 2.0])


def test_ports_and_one_evaluation_equal_the_law():
    scenario = _scenario("tuned", "inverse-dynamics")
    dut = LiveFeedforward(scenario, LEAD)
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "pose", "pose_rate", "pose_acceleration"]
    assert [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())] == [
        "feedforward_force"]
    context = dut.CreateDefaultContext()
    motion = _motion(scenario)
    for port, value in zip(("pose", "pose_rate", "pose_acceleration"), motion):
        dut.GetInputPort(port).FixValue(context, value)
    expected = inverse_dynamics_forces(feedforward_model(scenario), *motion)
    # The block evaluates the law's compiled one-pose twin: equal to rounding (its module).
    np.testing.assert_allclose(dut.GetOutputPort("feedforward_force").Eval(context), expected,
                               rtol=1e-12)
    # At rest at neutral every leg carries part of the platform's weight (pushes).
    for port, value in zip(("pose", "pose_rate", "pose_acceleration"),
                           (kinematics.home_pose(scenario.geometry), np.zeros(6), np.zeros(6))):
        dut.GetInputPort(port).FixValue(context, value)
    assert np.all(dut.GetOutputPort("feedforward_force").Eval(context) > 0)


def test_payload_estimate_one_step_equals_the_law():
    scenario = _scenario("robust")  # feedforward, predictor and payload estimate on
    control = scenario.control
    dut = LiveFeedforward(scenario, LEAD)
    assert dut.GetInputPort("control_force").size() == 6
    context = dut.CreateDefaultContext()
    motion = _motion(scenario)
    for port, value in zip(("pose", "pose_rate", "pose_acceleration"), motion):
        dut.GetInputPort(port).FixValue(context, value)
    u = np.array([3000.0, 3100.0, 2900.0, 3050.0, 2950.0, 3000.0])
    dut.GetInputPort("control_force").FixValue(context, u)
    m_n = control.feedforward_model.payload_mass
    scale = control.payload_estimate.acceleration_scale
    assert scale is not None  # the preset's acceleration normalisation is what is checked
    law = PayloadEstimator(control.payload_estimate.time_constant,
                           control.payload_estimate.mass_bounds, m_n, control.period,
                           acceleration_scale=scale)
    legs = kinematics.leg_motion(*motion, scenario.geometry, check=False)[2]  # x_d'', m/s^2
    assert law.normalisation(legs) > 1.0
    nominal = inverse_dynamics_forces(feedforward_model(scenario), *motion)
    phi = payload_regressor(nominal, inverse_dynamics_forces(payload_regressor_model(scenario),
                                                             *motion), m_n, m_n + REGRESSOR_DELTA)
    np.testing.assert_allclose(dut.GetOutputPort("feedforward_force").Eval(context), nominal,
                               rtol=1e-12)
    np.testing.assert_array_equal(dut.GetOutputPort("payload_estimate").Eval(context), [m_n])
    context.SetTime(H - LEAD / 2)
    updated = dut.EvalUniquePeriodicDiscreteUpdate(context)
    expected = law.step(m_n, u, nominal, phi, desired_acceleration=legs).payload_mass
    # u_ff and phi come from the compiled twin (equal to rounding), so m^ to rounding too.
    assert updated.get_vector(0).value()[0] == pytest.approx(expected, rel=1e-12)
    assert expected != m_n
    context.SetDiscreteState(updated.get_vector(0).value())
    np.testing.assert_allclose(dut.GetOutputPort("feedforward_force").Eval(context),
                               nominal + (expected - m_n) * phi, rtol=1e-12)


def _return_after_a_braking(scenario, stop=2.0, after=1.6):
    """Drive the braking for ``stop`` s, then silence for ``after`` s; (t - t_last, x, e)."""
    sequence, times, values = telemetry_samples(load_drive("braking"), 1.0 / H, stop)
    run = Harness(scenario)
    try:
        for k in range(len(times)):
            run.tick([p.encode(p.TELEMETRY, int(sequence[k]), float(times[k]), values[k])])
        last = (run.k - 1) * H  # the tick that read the last packet
        for _ in range(int(round(after / H))):
            run.tick()
        signals = run.signals()
    finally:
        run.close()
    t = np.arange(len(signals["true_stroke"])) * H - last
    return t, signals["true_stroke"], signals["tracking_error"], signals


def test_the_feedforward_brings_the_strokes_to_neutral_sooner():
    # The tuned loop lags the 0.39 s return's accelerations (docs/live.md, "Lost telemetry");
    # the feedforward of that known motion takes the lag away. The target: every stroke
    # within 5 mm of neutral 0.5 s after the last packet (and staying there until the park).
    t, x, e, _ = _return_after_a_braking(_scenario("tuned"))
    t_ff, x_ff, e_ff, signals = _return_after_a_braking(_scenario("tuned", "inverse-dynamics"))
    window = (t >= 0.5) & (t < 1.6)
    assert np.max(np.abs(x_ff[window])) < 0.005
    assert np.max(np.abs(x[window])) > 0.005  # without it, not yet
    after = t >= 0
    assert np.max(np.abs(e_ff[after])) < 0.5 * np.max(np.abs(e[after]))
    assert np.max(np.abs(e_ff[after])) < 0.005
    # The feedforward was used (logged by the controller); back at neutral, at rest, every
    # leg's share carries the platform's weight.
    assert np.all(signals["feedforward_force"][-1] > 0)


def test_live_builds_and_runs_the_robust_preset():
    # robust: feedforward + delay predictor (delay from sensors.delay_ticks) + payload estimate.
    scenario = _scenario("robust")
    run = Harness(scenario)
    try:
        assert run.loop.feedforward is not None and run.loop.feedforward.law is not None
        for _ in range(60):  # the soft start (0.5 s) and a little running
            run.tick()
        signals = run.signals()
    finally:
        run.close()
    bounds = scenario.control.payload_estimate.mass_bounds
    mass = signals["payload_estimate"][:, 0]
    assert np.all((mass >= bounds[0]) & (mass <= bounds[1]))
    assert np.max(np.abs(signals["tracking_error"])) < 0.01
    assert "predicted_stroke" in signals


def test_bad_feedforward_derivatives_name_the_argument():
    from stewart_fapc.live.diagram import build_live_loop
    from stewart_fapc.live.endpoints import UdpEndpoint

    with UdpEndpoint() as receiver, pytest.raises(ValueError, match="feedforward_derivatives"):
        build_live_loop(_scenario("tuned", "inverse-dynamics"), receiver,
                        feedforward_derivatives="central")
