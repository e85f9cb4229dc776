"""The supervisor block against its law, and the pose-to-stroke reference."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from stewart_fapc.config import loader
from stewart_fapc.live import supervisor_law as law
from stewart_fapc.live.supervisor import PoseReference, SafetySupervisor, reference_from_pose
from stewart_fapc.platform import kinematics

H = 0.01


@pytest.fixture(scope="module")
def geometry():
    return loader.load_scenario("default").geometry


def test_ports(geometry):
    dut = SafetySupervisor(law.SupervisorParams(period=H), geometry)
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "pose_cue", "telemetry_age", "run_request"]
    assert [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())] == [
        "pose", "pose_rate", "pose_acceleration", "supervisor_mode", "cue_weight",
        "feedforward_rate", "feedforward_acceleration"]
    context = dut.CreateDefaultContext()
    np.testing.assert_allclose(dut.GetOutputPort("pose").Eval(context),
                               kinematics.home_pose(geometry) + dut.parked)
    assert dut.mode(context) == law.PARKED


def test_one_step_equals_the_law(geometry):
    params = law.SupervisorParams(period=H)
    dut = SafetySupervisor(params, geometry)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("pose_cue").FixValue(context, np.full(6, 0.01))
    dut.GetInputPort("telemetry_age").FixValue(context, [0.0])
    dut.GetInputPort("run_request").FixValue(context, [1.0])
    context.SetTime(H - 4e-5)  # the event time of tick 1
    updated = dut.EvalUniquePeriodicDiscreteUpdate(context)
    context.get_mutable_discrete_state().SetFrom(updated)  # every group (one per output)
    state, out, events = law.supervise(params, law.initial_state(dut.parked), H, np.full(6, 0.01),
                                       0.0, True, dut.parked, dut.strokes_of, dut.stroke_limits)
    np.testing.assert_array_equal(dut.GetOutputPort("pose").Eval(context), dut.neutral + out.pose)
    np.testing.assert_array_equal(dut.GetOutputPort("pose_rate").Eval(context), out.rate)
    np.testing.assert_array_equal(dut.GetOutputPort("pose_acceleration").Eval(context),
                                  out.acceleration)
    np.testing.assert_array_equal(dut.GetOutputPort("feedforward_rate").Eval(context),
                                  out.feedforward_rate)
    np.testing.assert_array_equal(dut.GetOutputPort("feedforward_acceleration").Eval(context),
                                  out.feedforward_acceleration)
    assert dut.mode(context) == law.SOFT_START
    assert [e.reason for e in dut.interventions] == [e.reason for e in events]


def test_in_a_diagram_it_soft_starts_and_parks_on_request(geometry):
    params = law.SupervisorParams(period=H, soft_start_time=1.0)
    builder = DiagramBuilder()
    dut = builder.AddNamedSystem("supervisor", SafetySupervisor(params, geometry))
    cue = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    age = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(cue.get_output_port(), dut.GetInputPort("pose_cue"))
    builder.Connect(age.get_output_port(), dut.GetInputPort("telemetry_age"))
    builder.ExportInput(dut.GetInputPort("run_request"), "run_request")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.GetInputPort("run_request").FixValue(context, [1.0])
    simulator.AdvanceTo(1.1)
    assert dut.mode(context) == law.RUNNING
    np.testing.assert_allclose(dut.GetOutputPort("pose").Eval(dut.GetMyContextFromRoot(context)),
                               dut.neutral, atol=1e-12)
    diagram.GetInputPort("run_request").FixValue(context, [0.0])
    simulator.AdvanceTo(1.1 + params.park_time + 0.05)
    assert dut.mode(context) == law.PARKED
    reasons = [e.reason for e in dut.interventions]
    assert reasons[0].startswith("soft start") and "park requested" in reasons[-2]
    assert reasons[-1] == "parked"


def test_pose_reference_is_the_backward_difference_along_the_double_integrator(geometry):
    dut = PoseReference(geometry, H)
    context = dut.CreateDefaultContext()
    home = kinematics.home_pose(geometry)
    q = home + np.array([0.02, -0.01, 0.03, 0.01, 0.02, -0.03])
    qd = np.array([0.1, 0.0, -0.05, 0.02, 0.0, 0.01])
    qdd = np.array([1.0, 0.5, 0.0, 0.0, -0.2, 0.1])
    for port, value in zip(("pose", "pose_rate", "pose_acceleration"), (q, qd, qdd)):
        dut.GetInputPort(port).FixValue(context, value)
    x = dut.GetOutputPort("desired_stroke").Eval(context)
    v = dut.GetOutputPort("desired_rate").Eval(context)
    a = dut.GetOutputPort("desired_acceleration").Eval(context)
    q1 = q - H * qd
    q2 = q1 - H * (qd - H * qdd)
    lengths = [kinematics.inverse_kinematics(pose, geometry) for pose in (q, q1, q2)]
    np.testing.assert_allclose(x, lengths[0] - kinematics.home_lengths(geometry), atol=1e-15)
    np.testing.assert_allclose(v, (lengths[0] - lengths[1]) / H, atol=1e-12)
    np.testing.assert_allclose(a, (lengths[0] - 2 * lengths[1] + lengths[2]) / H**2, atol=1e-8)
    # ... which is the analytic J q' and J q'' + J' q' to O(h).
    _, rate, acceleration = kinematics.leg_motion(q, qd, qdd, geometry)
    np.testing.assert_allclose(v, rate, atol=0.02 * np.max(np.abs(rate)))
    np.testing.assert_allclose(a, acceleration, atol=0.05 * np.max(np.abs(acceleration)))
    np.testing.assert_array_equal(x, reference_from_pose(q, qd, qdd, H, geometry,
                                                         kinematics.home_lengths(geometry))[0])
