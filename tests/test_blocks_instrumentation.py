"""Sensor, DAC and actual-perturbation blocks: ports and hand calculations."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from stewart_fapc.blocks.perturbation import ActualPerturbation
from stewart_fapc.blocks.sensors import StrokeSensor, ValveDriver, quantise
from stewart_fapc.config import SensorConfig


def test_stroke_sensor_noise_is_a_function_of_the_tick():
    dut = StrokeSensor(SensorConfig(stroke_noise=2e-5, stroke_resolution=1e-6, seed=3), period=0.01)
    assert dut.get_input_port().get_name() == "true_stroke"
    assert dut.get_output_port().get_name() == "measured_stroke"
    context = dut.CreateDefaultContext()
    dut.get_input_port().FixValue(context, np.full(6, 0.01))
    context.SetTime(0.05 - 1e-5)  # the command hold samples tick 5 here
    early = dut.get_output_port().Eval(context).copy()
    context.SetTime(0.05)
    np.testing.assert_array_equal(dut.get_output_port().Eval(context), early)
    expected = quantise(0.01 + 2e-5 * np.random.default_rng([3, 5]).standard_normal(6), 1e-6)
    np.testing.assert_allclose(early, expected, atol=1e-15)
    context.SetTime(0.06)
    assert not np.allclose(dut.get_output_port().Eval(context), early)  # a new tick, new noise
    samples = np.array([dut.noise(k) for k in range(2000)])
    assert np.std(samples) == pytest.approx(2e-5, rel=0.05)


def test_ideal_sensor_passes_through():
    dut = StrokeSensor(SensorConfig(), period=0.01)
    context = dut.CreateDefaultContext()
    x = np.linspace(-0.1, 0.1, 6)
    dut.get_input_port().FixValue(context, x)
    np.testing.assert_array_equal(dut.get_output_port().Eval(context), x)


def test_valve_driver_scales_and_quantises():
    dut = ValveDriver(spool_constant=2000.0, dac_resolution=10.0 / 2048)
    context = dut.CreateDefaultContext()
    dut.get_input_port().FixValue(context, [1000.0, -1000.0, 3.0, 0.0, 20000.0, 7.0])
    step = 10.0 / 2048
    np.testing.assert_allclose(dut.get_output_port().Eval(context),
                               step * np.round(np.array([0.5, -0.5, 0.0015, 0, 10, 0.0035]) / step))


def test_actual_perturbation_over_one_step():
    M, C = np.full(6, 200.0), np.full(6, 2000.0)
    dut = ActualPerturbation(M, C, spool_constant=2000.0, valve_limit=10.0, time_step=1e-3)
    context = dut.CreateDefaultContext()
    v0, u_volts = np.linspace(0, 0.05, 6), np.array([1.0, -2.0, 0.5, 12.0, 0.0, -11.0])
    dut.GetInputPort("stroke_rate").FixValue(context, v0)
    dut.GetInputPort("valve_command").FixValue(context, u_volts)
    update = dut.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update.get_vector().get_value())
    v1 = v0 + 0.002
    dut.GetInputPort("stroke_rate").FixValue(context, v1)
    force = 2000.0 * np.clip(u_volts, -10, 10)  # saturated valve
    np.testing.assert_allclose(dut.get_output_port().Eval(context), M * 0.002 / 1e-3 + C * v1 - force)
    assert not dut.HasDirectFeedthrough(input_port=1, output_port=0)


def test_blocks_wire_by_name():
    builder = DiagramBuilder()
    sensor = builder.AddNamedSystem("sensor", StrokeSensor(SensorConfig(), 0.01))
    driver = builder.AddNamedSystem("dac", ValveDriver(2000.0))
    builder.ExportInput(sensor.GetInputPort("true_stroke"), "x")
    builder.ExportInput(driver.GetInputPort("control_force"), "u")
    builder.ExportOutput(sensor.GetOutputPort("measured_stroke"), "xm")
    builder.ExportOutput(driver.GetOutputPort("valve_command"), "ua")
    diagram = builder.Build()
    assert diagram.num_input_ports() == 2 and diagram.num_output_ports() == 2


def test_pose_from_strokes_inverts_the_kinematics():
    from stewart_fapc import kinematics
    from stewart_fapc.blocks.sensors import PoseFromStrokes
    from stewart_fapc.config import Geometry

    geometry = Geometry()
    dut = PoseFromStrokes(geometry)
    context = dut.CreateDefaultContext()
    pose = kinematics.home_pose(geometry) + [0.02, -0.01, 0.03, 0.02, -0.03, 0.01]
    dut.get_input_port().FixValue(context, kinematics.strokes(pose, geometry))
    np.testing.assert_allclose(dut.get_output_port().Eval(context), pose, atol=1e-10)
