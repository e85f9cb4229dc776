"""MujocoPlatform's context-free accessors (reset_data, data, slide_addresses, servo_period),
what loop.twin steps without a Drake context."""

import mujoco
import numpy as np
import pytest

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.platform import kinematics
from stewart_fapc.platform.mujoco_engine import MUJOCO_STATE, MujocoPlatform


@pytest.mark.parametrize("name", ("simulation", "experiment-hydraulic"))
def test_reset_data_is_set_pose_without_a_context(name):
    scenario = load_scenario(name)
    scenario.plant.engine = "mujoco"
    dut = MujocoPlatform(scenario, scenario.control.period)
    pose = kinematics.home_pose(scenario.geometry) + np.array([0.01, -0.02, 0.03, 0.02, -0.01, 0.03])
    context = dut.CreateDefaultContext()
    dut.set_pose(context, pose)
    groups = dut.reset_data(pose)
    assert len(groups) == context.num_discrete_state_groups()
    for index, group in enumerate(groups):
        assert np.array_equal(group, context.get_discrete_state(index).value()), index
    # The scratch MjData is left at the pose: its state is the context's MuJoCo group.
    state = np.empty(mujoco.mj_stateSize(dut.model, MUJOCO_STATE))
    mujoco.mj_getState(dut.model, dut.data, state, MUJOCO_STATE)
    assert np.array_equal(state, dut.mujoco_state(context))
    slide_q, slide_v = dut.slide_addresses
    assert np.array_equal(dut.data.qpos[slide_q], groups[1])
    assert np.array_equal(dut.data.qvel[slide_v], groups[2]) and not np.any(groups[2])
    assert (dut.servo_period is None) == (scenario.actuator.model != "servo-valve")
