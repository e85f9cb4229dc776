"""The reproduction's ensemble members run on the diagram-free twin (loop.twin) through
ensemble.run_tasks: the same rows and figures as on the diagram; kept runs stay on it."""

import math

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.loop import twin
from stewart_fapc.studies import ablation, claims, ensemble, reproduction

DURATION = 0.3  # s


def same(a: dict, b: dict) -> bool:
    """Exact equality of two flat dicts of numbers, a NaN equal to a NaN."""
    return a.keys() == b.keys() and all(
        (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k]
        for k in a)


def member_tasks() -> list:
    """The reproduction's stage-1 probes (member 1 of every claim variant of every scenario
    and preset) and members 2-4 of one run per scenario, as (scenario, False) tasks."""
    tasks = []
    for name in reproduction.SCENARIOS:
        base = load_scenario(name)
        base.duration = DURATION
        base.plant.engine = reproduction.ENGINE
        for preset in reproduction.PRESETS:
            for variant in claims.CLAIM_VARIANTS:
                run = variant_scenario(base, *variant, preset)
                tasks.append((ensemble.member_scenario(run, 1), False))
                if preset == "paper" and variant == claims.CLAIM_VARIANTS[0]:
                    tasks += [(ensemble.member_scenario(run, m), False) for m in (2, 3, 4)]
    return tasks


def test_members_through_run_tasks_are_the_same_with_and_without_the_twin(monkeypatch):
    tasks = member_tasks()
    assert all(twin.supports(scenario) for scenario, _ in tasks)
    calls = []
    run_twin = twin.simulate_twin
    monkeypatch.setattr(twin, "simulate_twin", lambda s: calls.append(s) or run_twin(s))
    on_twin = ensemble.run_tasks(tasks, progress=False)
    assert len(calls) == len(tasks)  # every member ran on the twin
    calls.clear()
    on_diagram = ensemble.run_tasks(tasks, progress=False, twin="none")
    assert not calls
    for (row, figures, result), (row_d, figures_d, result_d) in zip(on_twin, on_diagram):
        assert result is None and result_d is None
        assert same(figures, figures_d)
        assert same({k: v for k, v in row.items() if k != "real_time_factor"},
                    {k: v for k, v in row_d.items() if k != "real_time_factor"})
    # The verdicts of the claims from these members are the same, too.
    def verdicts(outputs):
        return [(c.holds, c.margin) for c in claims.judge_claims(
            dict(zip(claims.CLAIM_VARIANTS, [o[1] for o in outputs[:5]])))]

    assert verdicts(on_twin) == verdicts(on_diagram)


def test_kept_runs_and_unsupported_members_stay_on_the_diagram(monkeypatch):
    base = load_scenario("simulation")
    base.duration = DURATION
    mujoco = variant_scenario(base, "observer-smc", "fapc+rpc", "paper")
    mujoco.plant.engine = "mujoco"
    drake = ensemble.member_scenario(variant_scenario(base, *ablation.VARIANTS[0], "paper"), 1)
    assert not twin.supports(drake)
    calls = []
    monkeypatch.setattr(twin, "simulate_twin", lambda s: calls.append(s))
    outputs = ensemble.run_tasks([(mujoco, True), (drake, False)], progress=False)
    assert not calls  # the nominal run (kept) and the Drake member ran on the diagram
    assert outputs[0][2] is not None and outputs[0][2].metrics["engine"] == "mujoco"
    assert outputs[1][2] is None
