"""The washout's two per-step Python blocks (run twice per live tick) equal their numpy laws
bit for bit: TiltAngles = tilt_angles, RateLimiter = rate_limit (cueing.washout)."""

import numpy as np

from stewart_fapc.cueing.washout import RateLimiter, TiltAngles, rate_limit, tilt_angles


def test_tilt_angles_block_equals_the_law_bit_for_bit():
    dut = TiltAngles(gravity=9.81, angle_limit=0.1)
    context = dut.CreateDefaultContext()
    rng = np.random.default_rng(4)
    # small forces, forces past the angle limit, and past |f| = g (the arcsin's clip)
    forces = np.vstack([rng.normal(0, 0.5, (100, 2)), rng.normal(0, 3.0, (100, 2)),
                        rng.normal(0, 15.0, (100, 2)), [[9.81, -9.81], [0.0, -0.0]]])
    for force in forces:
        dut.GetInputPort("low_pass_specific_force").FixValue(context, force)
        got = dut.GetOutputPort("tilt_target").Eval(context)
        np.testing.assert_array_equal(got, tilt_angles(force, 9.81, 0.1))
    # by hand: f_x = -1 m/s^2 (braking): pitch = asin(1/9.81) = 0.10211 rad, clipped to 0.1
    dut.GetInputPort("low_pass_specific_force").FixValue(context, [-1.0, 0.5])
    np.testing.assert_allclose(dut.GetOutputPort("tilt_target").Eval(context),
                               [np.arcsin(0.5 / 9.81), 0.1], rtol=0, atol=1e-15)


def test_rate_limiter_block_equals_the_law_bit_for_bit():
    dut = RateLimiter(max_rate=0.05, period=0.005)
    context = dut.CreateDefaultContext()
    rng = np.random.default_rng(6)
    state = np.zeros(2)
    for target in rng.normal(0, 0.001, (300, 2)):
        context.SetDiscreteState(state)
        dut.GetInputPort("target").FixValue(context, target)
        updated = dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector().value()
        expected = rate_limit(state, target, 0.05, 0.005)
        np.testing.assert_array_equal(updated, expected)
        state = updated.copy()
    # by hand: from 0 towards 1, at most 0.05 * 0.005 = 2.5e-4 per step
    context.SetDiscreteState([0.0, 0.0])
    dut.GetInputPort("target").FixValue(context, [1.0, -1e-5])
    np.testing.assert_allclose(dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector().value(),
                               [2.5e-4, -1e-5], rtol=0, atol=1e-18)
