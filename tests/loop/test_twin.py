"""The diagram-free twin (loop.twin) against simulate(): the same run, bit for bit."""

import copy
import math

import numpy as np
import pytest

from stewart_fapc.config import schema
from stewart_fapc.config.loader import load_scenario
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.loop import twin, twin_parts, twin_tick
from stewart_fapc.loop.simulation import simulate
from stewart_fapc.studies import ablation, claims, ensemble

SCENARIOS = ("simulation", "experiment-like", "experiment-hydraulic")
DURATION = 1.0  # s: past the quintic ramp's end (1 s) by one tick


def reproduction_scenario(name, controller="observer-smc", compensator="fapc+rpc",
                          preset="paper", member=0):
    """A run of the reproduction (MuJoCo engine), as ensemble member ``member``."""
    base = load_scenario(name)
    base.plant.engine = "mujoco"
    return ensemble.member_scenario(variant_scenario(base, controller, compensator, preset), member)


def same(a, b) -> bool:
    """Exact equality of metrics / figures, a NaN equal to a NaN (NaN != NaN in Python)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return type(a) is type(b) and a == b


def assert_same_run(scenario, duration=DURATION):
    expected = simulate(scenario, duration)
    got = twin.simulate_twin(scenario, duration)
    assert list(got.signals) == list(expected.signals)
    for name, signal in expected.signals.items():
        mine = got.signals[name]
        assert np.array_equal(mine.times, signal.times), name
        assert np.array_equal(mine.values, signal.values), name
        assert mine.values.shape == signal.values.shape and mine.unit == signal.unit, name
    metrics = {k: v for k, v in expected.metrics.items() if k != "real_time_factor"}
    assert same({k: v for k, v in got.metrics.items() if k != "real_time_factor"}, metrics)
    assert same(claims.run_figures(got), claims.run_figures(expected))
    assert got.status == expected.status == "ok" and got.tick_period == expected.tick_period
    return expected, got


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("variant", ablation.VARIANTS, ids="/".join)
def test_every_variant_of_the_paper_preset_is_the_diagrams_run(name, variant):
    assert_same_run(reproduction_scenario(name, *variant))


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("preset", ("default", "tuned"))
def test_the_other_presets_are_the_diagrams_run(name, preset):
    assert_same_run(reproduction_scenario(name, preset=preset, member=1))


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("member", (1, 2, 3, 4))
def test_ensemble_members_of_a_relay_run_are_the_diagrams_runs(name, member):
    # The paper preset's conventional SMC is a relay: a last-bit difference shows.
    assert_same_run(reproduction_scenario(name, "conventional-smc", "none", member=member))


def test_a_member_moves_the_run():
    """The members tested above are distinct runs (the offset reaches the plant)."""
    nominal = twin.simulate_twin(reproduction_scenario("simulation"), 0.2)
    member = twin.simulate_twin(reproduction_scenario("simulation", member=1), 0.2)
    assert not np.array_equal(nominal["true_stroke"], member["true_stroke"])


@pytest.mark.parametrize("delay", (1, 3))
def test_a_delayed_sensor_is_the_diagrams(delay):
    scenario = reproduction_scenario("experiment-like", preset="default", member=2)
    scenario.sensors.delay_ticks = delay
    assert_same_run(scenario, 0.5)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # run_figures: no t > 0.1 s in 0.01 s
def test_odd_durations_end_at_the_diagrams_last_tick():
    scenario = reproduction_scenario("simulation", preset="default")
    for duration in (0.055, 0.3, 0.01, 0.07):
        assert_same_run(scenario, duration)  # the same ticks (times compared exactly)


def test_a_reused_plant_runs_as_a_new_one():
    # The twin keeps the MuJoCo plant of each model per thread; runs in any order agree.
    hydraulic = reproduction_scenario("experiment-hydraulic", member=3)
    linear = reproduction_scenario("experiment-like", "observer-smc", "tdc")
    first = [twin.simulate_twin(s, 0.3) for s in (hydraulic, linear)]
    again = [twin.simulate_twin(s, 0.3) for s in (linear, hydraulic)][::-1]
    for a, b in zip(first, again):
        for name in a.signals:
            assert np.array_equal(a[name], b[name]), name


def unsupported_cases():
    base = reproduction_scenario("simulation")
    drake = copy.deepcopy(base)
    drake.plant.engine = "drake"
    adrc = variant_scenario(base, "adrc", "none", "paper")
    csv = copy.deepcopy(base)
    csv.reference = schema.CsvPoseReference(path="poses.csv")
    feedforward = copy.deepcopy(base)
    feedforward.control.feedforward = "inverse-dynamics"
    predictor = copy.deepcopy(base)
    predictor.control.delay_compensation = "predictor"
    payload = copy.deepcopy(base)
    payload.control.payload_estimate.method = "gradient"  # (validated later)
    return [(drake, "twin: plant.engine 'drake' is not supported (MuJoCo only)"),
            (adrc, "twin: controller 'adrc' is not supported"),
            (csv, "twin: reference CsvPoseReference is not supported"),
            (feedforward, "twin: control.feedforward 'inverse-dynamics' is not supported"),
            (predictor, "twin: control.delay_compensation 'predictor' is not supported"),
            (payload, "twin: control.payload_estimate.method 'gradient' is not supported")]


@pytest.mark.parametrize("case", range(6))
def test_what_the_twin_does_not_model_is_refused_by_name(case):
    scenario, message = unsupported_cases()[case]
    assert not twin.supports(scenario)
    assert twin.unsupported(scenario).startswith(message)
    with pytest.raises(twin.TwinUnsupported, match=message.replace("(", r"\(").replace(")", r"\)")):
        twin.simulate_twin(scenario, 0.1)


def test_the_reproductions_runs_are_supported():
    for name in SCENARIOS:
        for preset in ("default", "paper", "tuned"):
            for variant in ablation.VARIANTS:
                assert twin.supports(reproduction_scenario(name, *variant, preset=preset))


def test_a_diverging_run_raises_as_the_diagram_does(tmp_path, monkeypatch):
    # Nominal masses of 1e6 kg and a valve limit of 1e9 V: the loop blows up within ticks.
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warnings to MUJOCO_LOG.TXT here
    scenario = reproduction_scenario("simulation", "conventional-smc", "none", preset="default")
    scenario.control.nominal.mass = [1e6] * 6
    scenario.actuator.valve_limit = 1e9
    with pytest.raises(RuntimeError) as diagram:
        simulate(scenario, 1.0)
    with pytest.raises(RuntimeError) as mine:
        twin.simulate_twin(scenario, 1.0)
    assert type(mine.value).__name__ == type(diagram.value).__name__ == "SimulationError"
    # The same failure at the same time, with the same inputs.
    assert str(mine.value).split(" failed at ")[1] == str(diagram.value).split(" failed at ")[1]


def count_compiled_calls(monkeypatch):
    """Wrap twin_tick.TICKS: the list of the (first, stop) tick spans it is called with."""
    calls, ticks = [], twin_tick.TICKS

    def counted(first, stop, *arguments):
        calls.append((first, stop))
        return ticks(first, stop, *arguments)

    monkeypatch.setattr(twin_tick, "TICKS", counted)
    return calls


@pytest.mark.parametrize("variant", ablation.VARIANTS, ids="/".join)
def test_a_run_without_the_fan_is_one_compiled_call(variant, monkeypatch):
    # Without the FAN's bells (numpy's power between a tick's halves) the whole run is one
    # compiled call; with them, one per tick (ticks 0 .. N, in order).
    assert twin_tick.AVAILABLE
    scenario = reproduction_scenario("experiment-like", *variant, member=1)
    calls = count_compiled_calls(monkeypatch)
    result = twin.simulate_twin(scenario, 0.2)
    ticks = len(result["true_stroke"])
    if "fapc" in variant[1]:
        assert calls == [(k, k + 1) for k in range(ticks)]
    else:
        assert calls == [(0, ticks)]


def test_a_diverging_run_without_the_fan_raises_from_its_one_compiled_call(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo's MUJOCO_LOG.TXT
    scenario = reproduction_scenario("simulation", "conventional-smc", "none", preset="default")
    scenario.control.nominal.mass = [1e6] * 6
    scenario.actuator.valve_limit = 1e9
    calls = count_compiled_calls(monkeypatch)
    with pytest.raises(RuntimeError) as mine:
        twin.simulate_twin(scenario, 1.0)
    assert calls == [(0, 101)]  # one call for ticks 0 .. 100; it stopped early
    assert type(mine.value).__name__ == "SimulationError"
    message = str(mine.value)
    time = float(message.split(" failed at t = ")[1].split(" s")[0])
    assert 0.0 < time < 1.0 and "MuJoCo diverged" in message, message
    # The same message as the Python loop's (which checks each period with numpy's sum).
    with pytest.raises(RuntimeError) as python:
        twin.simulate_twin(scenario, 1.0, loop="python")
    assert str(python.value) == message


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_python_loop_is_the_compiled_loop(name, monkeypatch):
    # The fallback where mj_step is not reachable from compiled code: the same numbers.
    assert twin_tick.AVAILABLE
    scenario = reproduction_scenario(name, "observer-smc", "fapc", member=2)
    run_python = twin_parts.run_python
    with monkeypatch.context() as patch:  # the compiled loop runs, not the fallback
        patch.setattr(twin_parts, "run_python", None)
        compiled = twin.simulate_twin(scenario, 0.5)
    monkeypatch.setattr(twin_tick, "run", None)
    assert twin_parts.run_python is run_python
    python = twin.simulate_twin(scenario, 0.5, loop="python")
    for signal in compiled.signals:
        assert np.array_equal(compiled[signal], python[signal]), signal


def test_an_unknown_loop_is_refused():
    with pytest.raises(ValueError, match="loop: unknown value 'numpy'"):
        twin.simulate_twin(reproduction_scenario("simulation"), 0.1, loop="numpy")
