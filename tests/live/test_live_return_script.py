"""benchmarks/live_return.py's bookkeeping: its criterion by hand, its configurations, and one
short run (unpaced, loopback, bounded: 1.5 s of drive, 0.7 s of silence)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "live_return.py"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("live_return_under_test", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_criterion_is_the_first_tick_from_which_it_holds_for_a_tenth_of_a_second(script):
    t = np.arange(40) * 0.01
    mask = np.zeros(40, bool)
    mask[5:12] = True  # 7 ticks: too short
    mask[20:] = True
    assert script.first_holding(mask, t, 0.03) == pytest.approx(0.17)
    mask[35:] = False  # from 20 to 34: 15 ticks, holds
    assert script.first_holding(mask, t, 0.0) == pytest.approx(0.2)
    mask[28:] = False  # never 10 ticks in a row
    assert script.first_holding(mask, t, 0.0) is None


def test_configurations(script):
    scenario = script.scenario_of("tuned+ff", "mujoco")
    assert scenario.control.feedforward == "inverse-dynamics" and scenario.preset == "tuned"
    assert script.scenario_of("tuned", "mujoco").control.feedforward == "none"
    arc = script.scenario_of("robust@arc:limiter", "drake")
    assert (arc.controller, arc.compensator, arc.plant.engine) == ("arc", "none", "drake")
    with pytest.raises(SystemExit, match="unknown suffix"):
        script.scenario_of("tuned+fff", "mujoco")


def test_one_short_run_reports_every_figure(script):
    row = script.run_stop("tuned+ff", 1.5, 0.39, "mujoco", after=0.7, tolerance=0.005)
    assert row["config"] == "tuned+ff" and row["stop_s"] == 1.5
    # The braking has begun (the command leaves 5 mm and returns along the 0.39 s quintic,
    # after the 0.11 s watchdog), and with the feedforward the strokes follow it.
    assert 0.3 < row["command_s"] <= 0.5
    assert row["strokes_s"] is not None and row["strokes_s"] <= 0.5 and row["error_mm"] < 5.0
    assert -0.25 < row["stroke_min_m"] <= row["stroke_max_m"] < 0.25
