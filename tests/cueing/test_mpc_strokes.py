"""The MPC's stroke constraint through the Jacobian (stroke_constraint "jacobian"): the
linearisation by hand, every linearised constraint on random feasible problems, bad input,
the default box unchanged, and a short closed loop on MuJoCo."""

import copy

import numpy as np
import pytest

from stewart_fapc import simulate
from stewart_fapc.config import loader, schema
from stewart_fapc.config.validation import ConfigError, validate_reference
from stewart_fapc.cueing import mpc
from stewart_fapc.platform import kinematics

G = 9.81
V = schema.VestibularParams()
HEAD = [0.0, 0.0, 0.9]


@pytest.fixture(scope="module")
def geometry():
    return loader.load_scenario().geometry


@pytest.fixture(scope="module")
def short(geometry):
    """A 1 s horizon, the strokes through the Jacobian at 0.3 of the stroke (so they bind)."""
    params = schema.MpcParams(horizon=1.0, stroke_constraint="jacobian", stroke_use_limit=0.3)
    return params, mpc.CueingMpc(params, V, HEAD, G, geometry)


def test_the_program_is_one_coupled_program_and_the_box_mode_is_unchanged(short, geometry):
    params, dut = short
    assert dut.coupled is not None and dut._parts == [] and dut.groups == [tuple(range(6))]
    box = mpc.CueingMpc(schema.MpcParams(horizon=1.0), V, HEAD, G, geometry)
    assert box.coupled is None and len(box._parts) == 4


def test_the_linearisation_is_the_strokes_and_the_jacobian_at_the_present_pose(short, geometry):
    params, dut = short
    state = np.zeros(dut.model.num_states)
    state[:6] = [0.02, -0.01, 0.01, 0.03, -0.02, 0.05]
    dut.coupled.update(state, np.zeros(dut.E.shape[1]))
    z = np.zeros(dut.E.shape[1])
    z[5] = 1.0  # a yaw jerk on the first step
    poses = dut.coupled.planned_poses(state, z)
    # By hand: x(q0) + J(q0) (q_k - q0), q0 = home + the present offset.
    q0 = kinematics.home_pose(geometry) + state[:6]
    expected = kinematics.strokes(q0, geometry) + (poses - state[:6]) @ kinematics.jacobian(q0, geometry).T
    np.testing.assert_allclose(dut.coupled.linearised_strokes(state, z), expected, atol=1e-12)
    # At rest, the planned poses without inputs are the present pose: linearised = true strokes.
    np.testing.assert_allclose(dut.coupled.linearised_strokes(state, 0 * z),
                               np.tile(kinematics.strokes(q0, geometry), (dut.coupled.count, 1)), atol=1e-12)
    # The planned poses are those of the model's own prediction under the plan.
    x, plan = state.copy(), (dut.E @ z).reshape(-1, 6)
    states = []
    for u in plan:
        x = dut.model.A @ x + dut.model.B @ u
        states.append(x[:6])
    np.testing.assert_allclose(poses, np.array(states)[dut.constrained], atol=1e-12)


def test_random_feasible_problems_satisfy_every_linearised_constraint(short, geometry):
    params, dut = short
    rng = np.random.default_rng(7)
    c = params.stroke_use_limit
    lower, upper = c * geometry.stroke_lower, c * geometry.stroke_upper
    active = 0
    for trial in range(10):
        state = np.zeros(dut.model.num_states)
        state[:6] = rng.uniform(-0.3, 0.3, 6) * np.array([0.07, 0.07, 0.04, 0.1, 0.1, 0.1])
        state[9:11] = rng.uniform(-0.5, 0.5, 2) * params.tilt_rate_limit
        # Inside the linearised limits at the present pose (feasible at rest) ...
        q0 = kinematics.home_pose(geometry) + state[:6]
        if np.max(np.abs(kinematics.strokes(q0, geometry))) > 0.5 * c * geometry.stroke_upper:
            continue
        # ... and a strong sustained cue to push the plan to the limits.
        reference = np.tile(rng.normal(scale=[4, 4, 2, 0.3, 0.3, 0.3]), (dut.steps, 1))
        step = dut.solve(state, reference)
        assert step.success, trial
        z = dut.last_z
        A = np.vstack([dut.coupled.A_legs, dut.coupled.A_tilt])
        # OSQP's primal tolerance: eps_abs + eps_rel max(|A z|_inf, ...) (mpc.OSQP_OPTIONS).
        tol = 1e-3 + 1e-3 * max(np.max(np.abs(A @ z)), 1.0)
        x = dut.coupled.linearised_strokes(state, z)
        assert np.all(x >= lower - tol) and np.all(x <= upper + tol), trial
        active += np.any(np.abs(x - upper) < 5e-3) or np.any(np.abs(x - lower) < 5e-3)
        # The tilt angle and rate limits, from the model's states under the plan.
        xs, states = state, []
        for u in dut.last_plan:
            xs = dut.model.A @ xs + dut.model.B @ u
            states.append(xs)
        states = np.array(states)[dut.constrained]
        assert np.all(np.abs(states[:, 3:5]) <= params.tilt_angle_limit + tol), trial
        assert np.all(np.abs(states[:, 9:11]) <= params.tilt_rate_limit + tol), trial
    assert active >= 3  # the stroke constraints bound several of the plans


@pytest.mark.parametrize("field, value, match", [
    ("stroke_constraint", "sphere", r"reference.mpc.stroke_constraint: unknown value 'sphere'"),
    ("stroke_use_limit", 0.0, r"reference.mpc.stroke_use_limit: must be > 0"),
    ("stroke_use_limit", 1.5, r"reference.mpc.stroke_use_limit: must be in \(0, 1\]"),
    ("stroke_use_limit", float("nan"), r"reference.mpc.stroke_use_limit: must be finite"),
])
def test_bad_stroke_fields_are_named(field, value, match):
    reference = schema.WashoutReference(cueing="mpc")
    setattr(reference.mpc, field, value)
    with pytest.raises(ConfigError, match=match):
        validate_reference(reference)


def test_the_mpc_itself_names_a_bad_mode_and_a_missing_geometry():
    with pytest.raises(ValueError, match=r"reference.mpc.stroke_constraint: unknown value 'sphere'"):
        mpc.CueingMpc(schema.MpcParams(horizon=1.0, stroke_constraint="sphere"), V, HEAD, G)
    with pytest.raises(ValueError, match=r"reference.mpc.stroke_constraint: 'jacobian' needs the platform geometry"):
        mpc.CueingMpc(schema.MpcParams(horizon=1.0, stroke_constraint="jacobian"), V, HEAD, G)


def test_the_closed_loop_runs_with_the_jacobian_constraint_on_mujoco():
    s = loader.load_scenario()
    s.reference = schema.WashoutReference(vehicle="braking", cueing="mpc", mpc=schema.MpcParams(
        horizon=1.0, stroke_constraint="jacobian", stroke_use_limit=0.5))
    s.duration = 1.5
    s.plant.engine = "mujoco"
    result = simulate(copy.deepcopy(s))
    stats = result.metrics["cueing"]["mpc"]
    assert stats["steps"] > 0 and stats["failures"] == 0
    assert 0.0 <= stats["planned_stroke_use_max"] <= 1.0
    assert np.all(np.isfinite(result["platform_sensed_specific_force"]))
    # The braking starts at 1 s: by 1.5 s the MPC has pitched nose down (and the platform followed).
    assert result["platform_pose"][-1, 4] > result["platform_pose"][0, 4]
    assert result.metrics["cueing"]["workspace_use"] < 1.0
