"""The inverse-dynamics feedforward law (control.laws.feedforward): statics, the Drake plant's
inverse dynamics, scaling, the known part of Psi^, bad input."""

import copy

import numpy as np
import pytest

from stewart_fapc.config import schema
from stewart_fapc.control.blocks.feedforward import feedforward_model
from stewart_fapc.control.laws.feedforward import feedforward_estimate, inverse_dynamics_forces
from stewart_fapc.platform import kinematics, model

SCENARIO = schema.Scenario()
HOME = kinematics.home_pose(SCENARIO.geometry)
SPREAD = np.array([0.08, 0.08, 0.06, 0.08, 0.08, 0.08])  # m, rad: well inside the workspace


def random_motion(rng):
    q = HOME + rng.uniform(-1, 1, 6) * SPREAD
    qd = rng.uniform(-1, 1, 6) * np.array([0.3, 0.3, 0.3, 0.4, 0.4, 0.4])
    qdd = rng.uniform(-1, 1, 6) * np.array([2.0, 2.0, 2.0, 3.0, 3.0, 3.0])
    return q, qd, qdd


def test_at_rest_it_is_the_static_leg_forces():
    # model.static_leg_forces: virtual work on the potential energy (its own derivation).
    ff = feedforward_model(SCENARIO)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = HOME + rng.uniform(-1, 1, 6) * SPREAD
        np.testing.assert_allclose(inverse_dynamics_forces(ff, q, np.zeros(6), np.zeros(6)),
                                   model.static_leg_forces(q, SCENARIO), rtol=0, atol=1e-5)


def plant_inverse_dynamics(q, qd, qdd):
    """Leg forces of the Drake MultibodyPlant from the SDF for the motion (q, q', q''):
    M v' + C(q, v) - tau_g = B f + J_c^T lambda solved for (f, lambda) (24 x 24, the six
    ball constraints' Jacobians J_c), at a consistent state (set_platform_pose) and v'
    by a central difference of the consistent v along q(t) = q + q' t + q'' t^2 / 2."""
    from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
    from pydrake.systems.framework import DiagramBuilder

    from stewart_fapc.platform.plant import add_stewart_platform

    builder = DiagramBuilder()
    platform = add_stewart_platform(builder, SCENARIO)
    plant = platform.plant
    context = plant.CreateDefaultContext()
    dt = 1e-5

    def velocities(t):
        platform.set_pose(context, q + qd * t + qdd * t * t / 2, qd + qdd * t)
        return plant.GetVelocities(context).copy()

    vdot = (velocities(dt) - velocities(-dt)) / (2 * dt)
    platform.set_pose(context, q, qd)
    tau = (plant.CalcInverseDynamics(context, vdot, MultibodyForces(plant))
           - plant.CalcGravityGeneralizedForces(context))
    world = plant.world_frame()
    rows = [plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, platform.rod_bodies[k].body_frame(),
                platform.rod_tip_offsets[k], world, world)
            - plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, platform.platform_body.body_frame(),
                platform.platform_joint_offsets[k], world, world) for k in range(6)]
    A = np.hstack([plant.MakeActuationMatrix(), np.vstack(rows).T])
    assert A.shape == (24, 24) and np.linalg.cond(A) < 100
    solution = np.linalg.solve(A, tau)
    return solution[:6]


def test_it_is_the_drake_plants_inverse_dynamics_at_random_motions():
    # Tolerance 5e-3 N (forces ~1e3 N): the law leaves out the legs' spin about their axes
    # (axial moments ~0.06 kg m^2) and v' is a central difference (O(dt^2)); measured 2e-4 N.
    ff = feedforward_model(SCENARIO)
    rng = np.random.default_rng(7)
    for _ in range(4):
        q, qd, qdd = random_motion(rng)
        expected = plant_inverse_dynamics(q, qd, qdd)
        got = inverse_dynamics_forces(ff, q, qd, qdd, viscous=False)
        np.testing.assert_allclose(got, expected, rtol=0, atol=5e-3)
        # Not vacuous: the motion's dynamic part is large beside the statics.
        static = model.static_leg_forces(q, SCENARIO)
        assert np.max(np.abs(expected - static)) > 50.0


def test_the_viscous_term_is_c_a_times_the_leg_rate():
    ff = feedforward_model(SCENARIO)
    q, qd, qdd = random_motion(np.random.default_rng(1))
    _, L_dot, _ = kinematics.leg_motion(q, qd, qdd, SCENARIO.geometry)
    np.testing.assert_allclose(inverse_dynamics_forces(ff, q, qd, qdd)
                               - inverse_dynamics_forces(ff, q, qd, qdd, viscous=False),
                               SCENARIO.actuator.viscous_damping * L_dot, rtol=1e-12)


def test_the_nominal_payload_and_the_scale_are_the_controllers():
    scenario = copy.deepcopy(SCENARIO)
    scenario.inertia.payload_mass = 0.0  # the true plant's payload: not the feedforward's
    q, qd, qdd = random_motion(np.random.default_rng(2))
    base = inverse_dynamics_forces(feedforward_model(SCENARIO), q, qd, qdd)
    np.testing.assert_array_equal(inverse_dynamics_forces(feedforward_model(scenario), q, qd, qdd),
                                  base)
    scenario.control.feedforward_model.scale = 1.5  # every mass, moment and C_A: u_ff x 1.5
    np.testing.assert_allclose(inverse_dynamics_forces(feedforward_model(scenario), q, qd, qdd),
                               1.5 * base, rtol=1e-12)
    scenario.control.feedforward_model.payload_mass = 1000.0
    heavier = inverse_dynamics_forces(feedforward_model(scenario), q, qd, qdd)
    assert np.all(heavier > 1.5 * base + 100.0)  # ~ +500 kg of weight over six legs


def test_the_robustness_studys_nominal_scale_scales_the_feedforward_too():
    from stewart_fapc.studies.sweeps.spec import apply_point

    scenario = apply_point(SCENARIO, {"nominal_scale": 0.5})
    assert scenario.control.feedforward_model.scale == 0.5
    assert scenario.control.nominal.mass[0] == 0.5 * SCENARIO.control.nominal.mass[0]
    assert SCENARIO.control.feedforward_model.scale == 1.0  # a copy


def test_the_feedforward_estimate_by_hand():
    # Psi^_ff = M_n x_d'' + C_n x_d' - u_ff: 200 * 0.5 + 2000 * 0.1 - 1000 = -700 N.
    got = feedforward_estimate(np.full(6, 200.0), np.full(6, 2000.0), np.full(6, 0.1),
                               np.full(6, 0.5), np.full(6, 1000.0))
    np.testing.assert_array_equal(got, np.full(6, -700.0))


def test_batches_equal_single_samples():
    ff = feedforward_model(SCENARIO)
    rng = np.random.default_rng(5)
    motions = [random_motion(rng) for _ in range(3)]
    batch = inverse_dynamics_forces(ff, *(np.array(m) for m in zip(*motions)))
    for row, motion in zip(batch, motions):
        np.testing.assert_allclose(row, inverse_dynamics_forces(ff, *motion), rtol=1e-13)


@pytest.mark.parametrize("argument, value, message", [
    (0, np.full(5, 1.0), r"pose must have shape \(6,\) or \(N, 6\)"),
    (1, np.array([0, 0, np.nan, 0, 0, 0.0]), r"pose rate is not finite \(sample 0, component 2"),
    (2, np.full((2, 6), 0.0), "shapes differ"),
])
def test_bad_input_is_named(argument, value, message):
    args = [HOME, np.zeros(6), np.zeros(6)]
    args[argument] = value
    with pytest.raises(ValueError, match=message):
        inverse_dynamics_forces(feedforward_model(SCENARIO), *args)


def test_a_bad_scale_is_named():
    with pytest.raises(ValueError, match="feedforward_model.scale: must be a finite factor > 0"):
        feedforward_model(SCENARIO).scaled(0.0)


def test_its_cross_product_is_numpys_bit_for_bit():
    from stewart_fapc.control.laws.feedforward import _cross

    rng = np.random.default_rng(11)
    a, b = rng.normal(size=(7, 6, 3)), rng.normal(size=(7, 6, 3))
    np.testing.assert_array_equal(_cross(a, b), np.cross(a, b))
    np.testing.assert_array_equal(_cross(a[:, :1], b), np.cross(a[:, :1], b))  # broadcast
    np.testing.assert_array_equal(_cross(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])), [0, 0, 1])
