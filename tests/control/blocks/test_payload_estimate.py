"""The payload-estimate block, the fused controller's estimate, a closed loop on MuJoCo."""

import copy

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from stewart_fapc.config import loader
from stewart_fapc.control.blocks.payload_estimate import (
    PayloadAdaptiveFeedforward,
    PayloadEstimatorBlock,
)
from stewart_fapc.control.laws.payload_estimate import PayloadEstimator
from stewart_fapc.loop import trajectories

LAW = PayloadEstimator(0.5, [0.0, 2000.0], 500.0, 0.01)
PHI = np.array([1.5, 2.0, 1.8, 1.6, 2.1, 1.7])
NOMINAL = np.full(6, 2500.0)
U = NOMINAL + 400.0 * PHI  # the loop needs 900 kg worth of force


def test_ports_and_the_output_force():
    dut = PayloadEstimatorBlock(LAW, 700.0)
    assert [dut.get_input_port(i).get_name() for i in range(3)] == [
        "control_force", "nominal_feedforward_force", "payload_regressor"]
    assert dut.GetOutputPort("payload_estimate").size() == 1
    context = dut.CreateDefaultContext()
    for name, value in (("control_force", U), ("nominal_feedforward_force", NOMINAL),
                        ("payload_regressor", PHI)):
        dut.GetInputPort(name).FixValue(context, value)
    assert dut.GetOutputPort("payload_estimate").Eval(context)[0] == 700.0
    np.testing.assert_array_equal(dut.GetOutputPort("feedforward_force").Eval(context),
                                  LAW.feedforward(700.0, NOMINAL, PHI))
    with pytest.raises(ValueError, match="initial_mass: 2500.0 kg is outside"):
        PayloadEstimatorBlock(LAW, 2500.0)


def test_the_block_is_its_law_over_ticks():
    dut = PayloadEstimatorBlock(LAW, 500.0)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    for name, value in (("control_force", U), ("nominal_feedforward_force", NOMINAL),
                        ("payload_regressor", PHI)):
        dut.GetInputPort(name).FixValue(context, value)
    simulator.AdvanceTo(0.095)  # updates at t = 0, 0.01, ..., 0.09
    mass = 500.0
    for _ in range(10):
        mass = LAW.step(mass, U, LAW.feedforward(mass, NOMINAL, PHI), PHI).payload_mass
    assert dut.GetOutputPort("payload_estimate").Eval(context)[0] == mass
    # By hand: r = (900 - m^) phi, the error 400 kg shrinks by 0.98 per tick.
    assert mass == pytest.approx(900.0 - 400.0 * 0.98 ** 10, rel=1e-12)
    dut.GetInputPort("control_force").FixValue(context, np.full(6, np.nan))
    with pytest.raises(RuntimeError, match=r"control force \(actuator 1\) is not finite at t ="):
        simulator.AdvanceTo(0.2)


def test_with_the_normalisation_the_block_reads_the_desired_acceleration():
    law = PayloadEstimator(0.5, [0.0, 2000.0], 500.0, 0.01, acceleration_scale=1.0)
    dut = PayloadEstimatorBlock(law, 500.0)
    assert [dut.get_input_port(i).get_name() for i in range(4)] == [
        "control_force", "nominal_feedforward_force", "payload_regressor",
        "desired_acceleration"]
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    accel = np.array([0.5, -3.0, 1.0, 0.0, 2.0, 0.0])  # m_s^2 = 1 + 3^2 = 10
    for name, value in (("control_force", U), ("nominal_feedforward_force", NOMINAL),
                        ("payload_regressor", PHI), ("desired_acceleration", accel)):
        dut.GetInputPort(name).FixValue(context, value)
    simulator.AdvanceTo(0.005)  # the update at t = 0
    expected = law.step(500.0, U, NOMINAL, PHI, desired_acceleration=accel).payload_mass
    assert dut.GetOutputPort("payload_estimate").Eval(context)[0] == expected
    # By hand: 400 kg seen, h / tau = 0.02, divided by 10: +0.8 kg.
    assert expected == pytest.approx(500.8, rel=1e-12)


def test_the_adaptive_feedforward_passes_the_references_acceleration():
    scenario = robust_arc(payload=500.0)
    trajectory = trajectories.make_reference(scenario)
    payload = PayloadAdaptiveFeedforward(trajectory, 0.01, 1.0, scenario)
    assert payload.law.acceleration_scale == 0.981
    t = 0.5
    _, _, accel = trajectory(t)
    np.testing.assert_allclose(payload.desired_acceleration(t), accel, rtol=0, atol=1e-12)
    u = payload.force(500.0, t) + 50.0 * payload.regressor(t)
    assert payload.payload_step(500.0, t, u, payload.force(500.0, t)) == pytest.approx(
        payload.law.step(500.0, u, payload.force(500.0, t), payload.regressor(t),
                         desired_acceleration=accel).payload_mass, rel=1e-14)
    plain = copy.deepcopy(scenario)
    plain.control.payload_estimate.acceleration_scale = None
    unnormalised = PayloadAdaptiveFeedforward(trajectory, 0.01, 1.0, plain)
    assert unnormalised.accelerations is None and unnormalised.desired_acceleration(t) is None


def robust_arc(payload=1000.0, engine="mujoco"):
    """The scenario robust (ARC, preset robust: feedforward, predictor, payload estimate with
    tau = 10 / k1 = 0.19 s) at the robustness study's payload point."""
    from stewart_fapc.studies.sweeps.spec import apply_point

    scenario = apply_point(loader.load_scenario("robust"), {"payload": payload})
    scenario.plant.engine = engine
    control = scenario.control
    assert (control.feedforward, control.delay_compensation, control.payload_estimate.method) \
        == ("inverse-dynamics", "predictor", "gradient")
    return scenario


def test_the_fused_controller_uses_and_updates_the_estimate():
    from stewart_fapc.control.blocks.digital_controller import DigitalController
    from stewart_fapc.control.laws.tick import TickController

    scenario = robust_arc()
    scenario.control.predictor.delay_ticks = 0  # as loop.diagram resolves it (no delay)
    trajectory = trajectories.make_reference(scenario)
    table = trajectories.TickTable(trajectory, 0.01, 1.0)
    payload = PayloadAdaptiveFeedforward(trajectory, 0.01, 1.0, scenario)
    dut = DigitalController(scenario.control, "arc", "none", reference=table, feedforward=payload)
    context = dut.CreateDefaultContext()
    x0 = table(0.0)[0]
    dut.set_initial_state(context, x0)
    # Tick 0 ran with u_ff(m^[0] = 500 kg) and moved m^ by the law.
    reference = TickController(scenario.control, "arc", "none")
    reference.reset(x0)
    ff = payload.force(500.0, 0.0)
    u = reference.step(x0, *table(0.0), ff)
    np.testing.assert_array_equal(dut.GetOutputPort("control_force").Eval(context), u)
    np.testing.assert_array_equal(dut.GetOutputPort("feedforward_force").Eval(context), ff)
    assert dut.GetOutputPort("payload_estimate").Eval(context)[0] == payload.payload_step(
        500.0, 0.0, u, ff)


def test_closed_loop_on_mujoco_the_estimate_converges_to_the_true_payload():
    # The robustness study's payload 1000 kg corner with the robust preset (the feedforward
    # at the nominal 500 kg, tau = 0.19 s): m^ from 500 kg to within 1 % (10 kg) of the
    # 1000 kg on the platform in 2 s (ten time constants; measured 997 kg), inside its
    # bounds throughout, and the peak within issue 18's 5 mm (measured 4.66 mm at 0.09 s).
    from stewart_fapc.loop.simulation import simulate

    result = simulate(robust_arc(), duration=2.0, stop_on_divergence=True)
    assert result.status == "ok"
    mass = np.asarray(result["payload_estimate"])[:, 0]
    assert abs(mass[0] - 500.0) < 1.0  # m^ after tick 0 (the start: 500 kg)
    assert np.all((mass >= 0.0) & (mass <= 2500.0))
    assert abs(mass[-1] - 1000.0) < 10.0, mass[-1]
    assert result.metrics["max_peak_error_mm"] < 5.0
    assert result.metrics["final_payload_estimate_kg"] == mass[-1]


def test_closed_loop_on_drake_the_estimate_moves_to_the_payload():
    # The same corner on the Drake plant (the reference engine), 0.5 s: 2.6 time constants,
    # an ideal residual would leave e^-2.6 = 7 % of the 500 kg error; within 100 kg here
    # (measured on MuJoCo at 0.5 s: 972 kg; on Drake at 1 s: 994.8 kg).
    from stewart_fapc.loop.simulation import simulate

    result = simulate(robust_arc(engine="drake"), duration=0.5, stop_on_divergence=True)
    assert result.status == "ok"
    assert abs(result.metrics["final_payload_estimate_kg"] - 1000.0) < 100.0


def test_the_fused_controller_refuses_an_estimate_without_its_tables():
    from stewart_fapc.control.blocks.digital_controller import DigitalController

    scenario = robust_arc()
    scenario.control.predictor.delay_ticks = 0
    with pytest.raises(ValueError, match="control.payload_estimate.method 'gradient': needs "
                                         "the reference known in advance"):
        DigitalController(scenario.control, "arc", "none", feedforward=lambda t: np.zeros(6))
