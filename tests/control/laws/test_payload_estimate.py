"""The online payload estimate (control.laws.payload_estimate): hand-checked steps, projection."""

import copy

import numpy as np
import pytest

from stewart_fapc.config import schema
from stewart_fapc.control.blocks.feedforward import feedforward_model
from stewart_fapc.control.blocks.payload_estimate import payload_regressor_model
from stewart_fapc.control.laws.feedforward import inverse_dynamics_forces
from stewart_fapc.control.laws.payload_estimate import PayloadEstimator, payload_regressor


def law(tau=1.0, bounds=(0.0, 2000.0), nominal=500.0, h=0.01):
    return PayloadEstimator(tau, bounds, nominal, h)


def test_one_step_by_hand():
    # phi = (1, 2, 0, 0, 0, 0) N/kg, u - u_ff = (30, 10, 5, 0, 0, 0) N:
    # phi^T r / phi^T phi = (30 + 20) / 5 = 10 kg; h / tau = 0.01 / 0.5 = 0.02: +0.2 kg.
    phi = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    ff = np.array([100.0, 200.0, 300.0, 0.0, 0.0, 0.0])
    u = ff + np.array([30.0, 10.0, 5.0, 0.0, 0.0, 0.0])
    step = law(tau=0.5).step(700.0, u, ff, phi)
    assert step.correction == pytest.approx(10.0, rel=1e-15)
    assert step.payload_mass == pytest.approx(700.2, rel=1e-15)
    assert not step.clipped


def test_the_feedforward_is_affine_in_the_estimate():
    dut = law(nominal=500.0)
    nominal, phi = np.arange(6.0), np.full(6, 2.0)
    np.testing.assert_array_equal(dut.feedforward(500.0, nominal, phi), nominal)
    np.testing.assert_allclose(dut.feedforward(750.0, nominal, phi), nominal + 500.0, rtol=1e-15)


def test_an_exact_residual_decays_by_one_minus_h_over_tau_per_tick():
    # r = (m - m^) phi: the error is multiplied by (1 - h / tau) = 0.98 each tick.
    dut, phi, true = law(tau=0.5), np.linspace(1.0, 3.0, 6), 1000.0
    nominal = np.full(6, 5000.0)
    mass = 500.0
    for _ in range(100):
        ff = dut.feedforward(mass, nominal, phi)
        u = ff + (true - mass) * phi
        mass = dut.step(mass, u, ff, phi).payload_mass
    assert true - mass == pytest.approx(500.0 * 0.98 ** 100, rel=1e-9)


def test_the_projection_keeps_the_estimate_in_its_bounds_under_any_input():
    dut = law(bounds=(100.0, 1500.0))
    rng = np.random.default_rng(3)
    mass = 500.0
    hits = 0
    for _ in range(2000):
        phi = rng.normal(size=6) * 10.0 ** rng.uniform(-3, 3)
        u, ff = rng.normal(size=(2, 6)) * 10.0 ** rng.uniform(0, 7)
        step = dut.step(mass, u, ff, phi)
        assert 100.0 <= step.payload_mass <= 1500.0
        hits += step.clipped
        mass = step.payload_mass
    assert hits > 0  # the bounds were reached


def test_no_regressor_holds_the_estimate():
    step = law().step(640.0, np.full(6, 1e4), np.zeros(6), np.zeros(6))
    assert (step.payload_mass, step.correction) == (640.0, 0.0)


@pytest.mark.parametrize("kwargs, message", [
    ({"tau": 0.005}, r"payload_estimate.time_constant: must be >= the control period"),
    ({"tau": -1.0}, r"payload_estimate.time_constant: must be > 0"),
    ({"bounds": (500.0, 100.0)}, r"payload_estimate.mass_bounds: need \[m_min, m_max\]"),
    ({"bounds": (-1.0, 100.0)}, r"payload_estimate.mass_bounds"),
    ({"bounds": (0.0, np.inf)}, r"payload_estimate.mass_bounds"),
])
def test_bad_parameters_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        law(**kwargs)


def test_bad_inputs_are_named():
    dut = law()
    with pytest.raises(ValueError, match=r"control force \(actuator 3\) is not finite at t = 1 s"):
        dut.step(500.0, [0, 0, np.nan, 0, 0, 0], np.zeros(6), np.ones(6), where="at t = 1 s")
    with pytest.raises(ValueError, match="shapes differ"):
        dut.step(500.0, np.zeros(6), np.zeros(5), np.ones(6))
    with pytest.raises(ValueError, match="initial_mass: 3000.0 kg is outside mass_bounds"):
        dut.check_initial(3000.0)


def test_the_regressor_is_exact_the_feedforward_being_affine_in_the_payload():
    # u_ff at 0, 500 (nominal) and 1000 kg (moments scaled with the mass, as the study's
    # payload factor) at random poses, rates and accelerations: the regressor from
    # 500 and 600 kg predicts the other two to rounding.
    scenario = schema.Scenario()
    rng = np.random.default_rng(7)
    q = np.array([0.0, 0.0, 1.3, 0.0, 0.0, 0.0]) + rng.uniform(-1, 1, (20, 6)) * [
        0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    qd, qdd = rng.normal(size=(2, 20, 6)) * 0.5
    nominal = inverse_dynamics_forces(feedforward_model(scenario), q, qd, qdd)
    phi = payload_regressor(nominal, inverse_dynamics_forces(
        payload_regressor_model(scenario, 100.0), q, qd, qdd), 500.0, 600.0)
    for mass in (0.0, 1000.0):
        other = copy.deepcopy(scenario)
        other.control.feedforward_model.payload_mass = mass
        other.control.feedforward_model.payload_inertia = [
            mass / 500.0 * m for m in scenario.control.feedforward_model.payload_inertia]
        expected = inverse_dynamics_forces(feedforward_model(other), q, qd, qdd)
        np.testing.assert_allclose(nominal + (mass - 500.0) * phi, expected, rtol=1e-9,
                                   atol=1e-7)
    # At rest at home phi is the weight of one kilogram carried by the legs along their
    # axes n_i: the vertical components sum to g, the horizontal ones to zero.
    home = np.array([0.0, 0.0, scenario.geometry.home_height, 0.0, 0.0, 0.0])
    at_rest = payload_regressor(*(inverse_dynamics_forces(model, home, np.zeros(6), np.zeros(6))
                                  for model in (feedforward_model(scenario),
                                                payload_regressor_model(scenario))), 500.0, 600.0)
    legs = (home[:3] + np.asarray(scenario.geometry.platform_joints).reshape(6, 3)
            - np.asarray(scenario.geometry.base_joints).reshape(6, 3))
    axes = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    np.testing.assert_allclose(at_rest @ axes, [0.0, 0.0, scenario.plant.gravity], atol=1e-9)


def test_the_regressor_needs_two_masses():
    with pytest.raises(ValueError, match="the two payload masses must differ"):
        payload_regressor(np.zeros(6), np.ones(6), 500.0, 500.0)


def normalised(scale=1.0, tau=0.5):
    return PayloadEstimator(tau, (0.0, 2000.0), 500.0, 0.01, acceleration_scale=scale)


def test_the_acceleration_normalisation_by_hand():
    # The step of test_one_step_by_hand (10 kg seen, h / tau = 0.02: +0.2 kg) with a_n = 2 m/s^2
    # and max |x_d''| = 6 m/s^2 (leg 4; the sign does not matter): m_s^2 = 1 + (6 / 2)^2 = 10,
    # so +0.02 kg. At rest (x_d'' = 0) the plain step, +0.2 kg, bit for bit.
    phi = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    ff = np.array([100.0, 200.0, 300.0, 0.0, 0.0, 0.0])
    u = ff + np.array([30.0, 10.0, 5.0, 0.0, 0.0, 0.0])
    accel = np.array([1.0, -2.0, 0.5, -6.0, 3.0, 0.0])
    dut = normalised(scale=2.0)
    assert dut.normalisation(accel) == 10.0
    step = dut.step(700.0, u, ff, phi, desired_acceleration=accel)
    assert step.correction == pytest.approx(1.0, rel=1e-15)
    assert step.payload_mass == pytest.approx(700.02, rel=1e-15)
    assert dut.step(700.0, u, ff, phi, desired_acceleration=np.zeros(6)) == \
        law(tau=0.5).step(700.0, u, ff, phi)


def test_without_a_scale_the_acceleration_is_ignored():
    # acceleration_scale None (the default) is the plain normalised gradient whatever x_d''.
    phi, ff = np.linspace(1.0, 2.0, 6), np.full(6, 1000.0)
    u = ff + 50.0 * phi
    plain = law(tau=0.5)
    assert plain.acceleration_scale is None and plain.normalisation() == 1.0
    assert plain.step(600.0, u, ff, phi, desired_acceleration=np.full(6, 50.0)) == \
        plain.step(600.0, u, ff, phi)


def test_a_fast_transient_residual_hardly_moves_the_normalised_estimate():
    # A residual along phi that is not payload and comes with the move's acceleration (the
    # loop's transient: 100 kg seen each tick for 20 ticks at 5 m/s^2): the plain law moves
    # m^ by h/tau * 20 * 100 = 0.02 * 2000 = 40 kg; with a_n = 1 m/s^2 (m_s^2 = 1 + 25 = 26)
    # by 40 / 26 = 1.54 kg.
    phi, nominal = np.linspace(1.0, 3.0, 6), np.full(6, 3000.0)
    accel = np.full(6, 5.0)
    plain, robust = law(tau=0.5), normalised(scale=1.0)
    masses = {}
    for name, dut in (("plain", plain), ("normalised", robust)):
        mass = 500.0
        for _ in range(20):
            ff = dut.feedforward(mass, nominal, phi)
            mass = dut.step(mass, ff + 100.0 * phi, ff, phi,
                            desired_acceleration=accel).payload_mass
        masses[name] = mass
    assert masses["plain"] == pytest.approx(540.0, rel=1e-12)
    assert masses["normalised"] == pytest.approx(500.0 + 40.0 / 26.0, rel=1e-12)


def test_the_normalisation_needs_the_acceleration_and_names_a_bad_one():
    dut, phi = normalised(), np.ones(6)
    with pytest.raises(ValueError, match="acceleration_scale is set, so each step needs the "
                                         "desired acceleration"):
        dut.step(500.0, phi, phi, phi)
    bad = np.zeros(6)
    bad[2] = np.nan
    with pytest.raises(ValueError, match=r"desired acceleration \(actuator 3\) is not finite "
                                         r"at t = 1.5 s"):
        dut.step(500.0, phi, phi, phi, where="at t = 1.5 s", desired_acceleration=bad)
    for scale in (0.0, -1.0, np.inf):
        with pytest.raises(ValueError, match="payload_estimate.acceleration_scale"):
            normalised(scale=scale)
