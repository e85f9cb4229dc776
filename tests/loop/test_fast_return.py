"""The fast return to neutral (loop.fast_return, scenario fast-return) and the robust loop on it."""

import numpy as np
import pytest

from stewart_fapc.config import loader
from stewart_fapc.files import data_path
from stewart_fapc.loop import fast_return
from stewart_fapc.loop.trajectories import PoseSeries


def test_the_move_by_hand():
    times, offsets = fast_return.fast_return_offsets(pose=(0.1, 0, 0, 0, 0.2, 0), rise_time=1.0,
                                                     return_start=2.0, return_time=0.5,
                                                     duration=3.0, step=0.25)
    np.testing.assert_allclose(times, 0.25 * np.arange(13), rtol=0, atol=0)
    # w(0.5) = 0.5 half-way up (t = 0.5 s) and half-way back (t = 2.25 s); held between.
    weight = offsets[:, 0] / 0.1
    np.testing.assert_allclose(weight[[0, 2, 4, 6, 8, 9, 10, 12]],
                               [0, 0.5, 1, 1, 1, 0.5, 0, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(offsets[:, 4], 2 * offsets[:, 0], rtol=1e-15)
    assert np.all(offsets[:, [1, 2, 3, 5]] == 0)


def test_the_quintic_return_has_the_live_supervisors_peaks():
    # A quintic over T moves d with peak rate 1.875 d / T and peak acceleration 5.7735 d / T^2.
    pose = np.array(fast_return.FAST_RETURN_POSE)
    series = PoseSeries(loader.load_scenario("default").geometry,
                        *fast_return.fast_return_offsets(step=0.001))
    t = np.arange(fast_return.RETURN_START, fast_return.RETURN_START + fast_return.RETURN_TIME,
                  1e-4)
    _, rate, accel = series.pose_offset(t)
    T = fast_return.RETURN_TIME
    np.testing.assert_allclose(np.abs(rate).max(axis=0), 1.875 * pose / T, rtol=1e-3)
    np.testing.assert_allclose(np.abs(accel).max(axis=0), 5.7735 * pose / T**2, rtol=2e-3)


def test_the_shipped_table_is_the_function_and_the_scenario_reads_it():
    times, offsets = fast_return.fast_return_offsets()
    table = np.loadtxt(data_path("poses", "fast-return.csv"), delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 0], times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(table[:, 1:], offsets, rtol=1e-8, atol=1e-12)
    scenario = loader.load_scenario("fast-return")
    assert scenario.reference.hold_last and scenario.duration == fast_return.DURATION
    assert scenario.reference.path == str(data_path("poses", "fast-return.csv").resolve())


@pytest.mark.parametrize("kwargs, message", [
    ({"pose": (0.1, 0, 0)}, "pose must be 6 finite numbers"),
    ({"pose": (np.nan, 0, 0, 0, 0, 0)}, "pose must be 6 finite numbers"),
    ({"return_time": 0.0}, "return_time must be > 0 s"),
    ({"rise_time": 3.0}, "need rise_time <= return_start"),
    ({"return_start": 5.9}, "return_start \\+ return_time <= duration"),
])
def test_bad_moves_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fast_return.fast_return_offsets(**kwargs)


def test_the_robust_loop_tracks_the_fast_return_and_its_estimate_stays_put():
    # Scenario robust (ARC + feedforward + predictor + payload estimate) on the fast return,
    # MuJoCo, 4 s (the return from 2.5 to 2.89 s and 1.1 s after it). The bound is the
    # robustness study's point target, peak |e| <= 5 mm (measured before the acceleration
    # normalisation: 5.09 mm, m^ up to 579 kg); the payload on the platform is the nominal
    # 500 kg, so a move must not be taken for payload: |m^ - 500| <= 25 kg (5 %) throughout.
    from stewart_fapc.loop.simulation import simulate

    scenario = loader.load_scenario("robust")
    scenario.reference = loader.load_scenario("fast-return").reference
    scenario.plant.engine = "mujoco"
    result = simulate(scenario, duration=4.0, stop_on_divergence=True)
    assert result.status == "ok"
    assert result.metrics["max_peak_error_mm"] <= 5.0
    mass = np.asarray(result["payload_estimate"])[:, 0]
    assert np.all(np.abs(mass - 500.0) <= 25.0), (mass.min(), mass.max())
