"""The reproduction writes the same files whether its MuJoCo runs go through Drake's Simulator
(``loop="diagram"``) or the diagram-free twin (``loop="twin"``, the default).

A reduced reproduction (two scenarios, one of them the servo valve's with noisy sensors, the
relay preset ``paper`` so that a last-bit difference anywhere would grow into another
trajectory, 1 s runs, every claim variant with its ensemble, the figures and the animation)
is run both ways; every file must be byte-identical, except ablation's real-time factor (a
wall-clock figure).
"""

import csv
import io
import json

import pytest

from stewart_fapc.loop import twin
from stewart_fapc.studies import ablation, ensemble, reproduction

ARGUMENTS = dict(duration=1.0, jobs=1, scenarios=("simulation", "experiment-hydraulic"),
                 presets=("paper",), progress=False, cross_check=False)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = {}
    for loop in ("twin", "diagram"):
        folder = tmp_path_factory.mktemp(loop)
        reproduction.reproduce(folder, loop=loop, animation=folder / "animation.html",
                               **ARGUMENTS)
        out[loop] = folder
    return out


def ablation_without_wall_clock(text: str) -> list:
    rows = list(csv.DictReader(io.StringIO(text)))
    for row in rows:
        row.pop("real_time_factor")
    return rows


def test_every_file_is_the_same_on_the_twin_and_on_the_diagram(outputs):
    names = sorted(p.name for p in outputs["diagram"].iterdir())
    assert names == sorted(p.name for p in outputs["twin"].iterdir())
    assert {"claims.md", "claims.json", "claims_summary.md", "animation.html"} <= set(names)
    assert sum(name.endswith(".png") for name in names) >= 10
    for name in names:
        on_twin, on_diagram = outputs["twin"] / name, outputs["diagram"] / name
        if name == "ablation.csv":
            assert (ablation_without_wall_clock(on_twin.read_text())
                    == ablation_without_wall_clock(on_diagram.read_text()))
        elif name == "ablation.json":
            continue  # the same rows as the csv, with the real-time factor
        else:
            assert on_twin.read_bytes() == on_diagram.read_bytes(), name


def test_the_reduced_reproduction_is_chaotic_enough_to_show_a_difference(outputs):
    # Its relay runs are sensitive to a 1e-9 m change of the initial strokes (each got its
    # whole ensemble), so a loop that differed from the diagram in the last bit would not
    # have given identical files above.
    report = json.loads((outputs["twin"] / "claims.json").read_text())["ensemble"]
    assert len(report["full_ensembles"]) >= 5  # measured: the five claim variants of simulation/paper
    assert all(run.split("/")[1] == "paper" for run in report["chaotic_runs"])


def test_the_twin_runs_the_kept_runs_only_when_asked(monkeypatch):
    base = reproduction.loader.load_scenario("simulation")
    base.duration, base.plant.engine = 0.2, "mujoco"
    calls = []
    run_twin = twin.simulate_twin
    monkeypatch.setattr(twin, "simulate_twin", lambda s: calls.append(s) or run_twin(s))
    kept = ensemble.run_tasks([(base, True)], progress=False, twin="all")
    assert len(calls) == 1 and kept[0][2] is not None
    calls.clear()
    ensemble.run_tasks([(base, True)], progress=False, twin="members")
    ensemble.run_tasks([(base, False)], progress=False, twin="none")
    assert not calls


def test_an_unknown_loop_is_refused_naming_the_choices(tmp_path):
    with pytest.raises(ValueError, match="loop: unknown value 'fast'"):
        reproduction.reproduce(tmp_path, loop="fast", **ARGUMENTS)
    with pytest.raises(ValueError, match="twin: unknown value 'yes'"):
        ensemble.run_tasks([], twin="yes")


def _divide(a, b):
    return a / b


@pytest.mark.parametrize("jobs", [1, 2])
def test_extra_calls_share_the_pool_and_follow_the_outputs(jobs):
    base = reproduction.loader.load_scenario("simulation")
    base.duration, base.plant.engine = 0.2, "mujoco"
    alone = ensemble.run_tasks([(base, False)], progress=False)
    outputs = ensemble.run_tasks([(base, False)], jobs=jobs, progress=False,
                                 extra=[(_divide, (1.0, 4.0)), (_divide, (3.0, 2.0))])
    assert len(outputs) == 3 and outputs[1:] == [0.25, 1.5]
    assert repr(outputs[0][1]) == repr(alone[0][1])  # (NaN: a 0.2 s run) the task's figures, unchanged by the calls beside it
    with pytest.raises(ZeroDivisionError):
        ensemble.run_tasks([], jobs=jobs, progress=False, extra=[(_divide, (1.0, 0.0))])


def test_warm_up_runs_every_variant_of_every_reproduction_scenario(monkeypatch):
    seen = []
    run_tasks = ensemble.run_tasks
    monkeypatch.setattr(ensemble, "run_tasks", lambda tasks, **k: seen.extend(tasks) or run_tasks(tasks, **k))
    assert reproduction.warm_up(0.02) == len(reproduction.SCENARIOS) * len(ablation.VARIANTS) + 1
    assert {(s.controller, s.compensator) for s, _ in seen} == set(ablation.VARIANTS)
    assert all(s.duration == 0.02 for s, _ in seen)
    engines = [s.plant.engine for s, _ in seen]
    assert engines.count("drake") == 1 and engines[-1] == "drake"  # the cross-check's diagram
