"""The robustness study file: the shipped one loads, bad files name the field, designs expand."""

import copy
import itertools
import json

import pytest

from stewart_fapc.config import schema
from stewart_fapc.studies.robustness import spec as robustness_spec
from stewart_fapc.studies.ablation import VARIANTS
from stewart_fapc.studies.robustness.spec import (
    RobustnessStudyError,
    load_study,
    plan_study,
)

# The issue's factors and levels (the shipped study must hold these).
ISSUE_LEVELS = {"payload": [0, 250, 500, 750, 1000], "nominal_scale": [0.5, 1.0, 1.5],
                "sensors.stroke_noise": [0.0, 10e-6, 30e-6], "actuator.valve_limit": [10.0, 5.0],
                "extra_delay_ticks": [0, 1], "servo_valve": [0, 1]}


@pytest.fixture(scope="module")
def shipped():
    return load_study()


def test_the_shipped_study_loads_with_the_issues_factors_and_every_scheme(shipped):
    study, path = shipped
    assert path.name == "robustness.yaml" and path.is_file()
    assert study.engine == "mujoco" and study.design == "ofat"
    assert study.durations == [10.0, 60.0] and study.quick.durations == [10.0]
    assert [(s.controller, s.compensator) for s in study.schemes][:7] == list(VARIANTS)
    assert [(s.controller, s.compensator, s.preset) for s in study.schemes[7:]] == [
        ("observer-smc", "fapc+rpc", "paper"), ("observer-smc", "fapc+rpc", "tuned"),
        ("observer-smc", "fapc+rpc", ""),
        ("adrc", "none", ""), ("arc", "none", ""), ("arc", "none", "robust"),
        ("arc", "none", "robust")]
    # The robust preset as the tuning confirmed it: its three issue-18 options off.
    assert study.schemes[13].options == {"control.payload_estimate.method": "none",
                                          "control.feedforward": "none",
                                          "control.delay_compensation": "none"}
    assert study.schemes[9].options == {"control.feedforward": "inverse-dynamics",
                                         "control.delay_compensation": "predictor"}
    # The relay schemes (the TDC, the paper preset) carry an ensemble of +-1 nm.
    assert {robustness_spec.scheme_entry_label(s) for s in study.schemes if s.ensemble} == {
        "observer SMC + tdc", "observer SMC + tdc-literal",
        "observer SMC + fapc+rpc, preset paper"}
    assert [(r.name, r.source, r.durations, r.target) for r in study.references] == [
        ("sine", "scenario", [], "rest"), ("hold", "hold", [10.0, 60.0, 120.0], "rest"),
        ("braking", "washout-braking", [60.0], "rest"),
        ("return", "fast-return", [6.0], "point")]
    assert [f.field for f in study.factors] == list(ISSUE_LEVELS)
    for factor in study.factors:
        assert factor.levels == pytest.approx(ISSUE_LEVELS[factor.field]), factor.field


def test_the_shipped_study_plans_580_runs_and_its_quick_form_280(shipped):
    study, path = shipped
    full = plan_study(study, "full", study_file=path)
    quick = plan_study(study, "quick", study_file=path)
    # OFAT: 1 + 4 + 2 + 2 + 1 + 1 + 1 = 12 points on the sine, x 14 schemes of which 3 run
    # 3 times (their ensembles): 20 runs per point and duration; the hold (10, 60, 120 s)
    # and the braking drive (60 s) and the fast return (6 s) at the centre point: 5 x 20
    # more; the quick form keeps the hold at 10 s and the return.
    assert full.points == quick.points == 12
    assert len(full.sweep.runs) == 12 * 20 * 2 + 5 * 20
    assert len(quick.sweep.runs) == 12 * 20 + 2 * 20
    assert plan_study(study, "full", study_file=path).reference_targets == (
        ("hold", "rest"), ("braking", "rest"), ("return", "point"))
    assert {r.key for r in quick.sweep.runs} <= {r.key for r in full.sweep.runs}
    assert [r.duration for r in full.sweep.runs] == sorted((r.duration for r in full.sweep.runs),
                                                           reverse=True)
    for run in full.sweep.runs:  # every run is at the centre but for one factor at most
        off = [f.field for f in study.factors if run.values[f.field] != f.centre]
        assert len(off) <= 1 and run.values["duration_s"] == run.duration
        assert "engine: mujoco" in run.scenario_yaml


def test_a_grid_design_is_the_full_factorial(shipped):
    study, path = copy.deepcopy(shipped)
    study.design = "grid"
    study.references = []  # the factors' grid only: no other references, no ensembles
    # Two schemes, not the shipped 13: the grid's expansion does not depend on the schemes
    # (each point runs every scheme, checked by the count below), and planning 13 x 96 runs
    # cost the suite minutes.
    study.schemes = study.schemes[:2]
    for scheme in study.schemes:
        scheme.ensemble = []
    study.quick.levels = {"payload": [0.0, 500.0], "nominal_scale": [1.0, 1.5]}
    plan = plan_study(study, "quick", study_file=path)
    assert plan.points == 2 * 2 * 3 * 2 * 2 * 2
    points = {tuple(r.values[f.field] for f in plan.factors) for r in plan.sweep.runs}
    assert points == set(itertools.product(*(f.levels for f in plan.factors)))
    assert len(plan.sweep.runs) == plan.points * len(study.schemes)


def study_text(**changes) -> str:
    document = {"scenario": "default", "engine": "mujoco", "durations": [0.2],
                "schemes": [{"controller": "observer-smc", "compensator": "fapc+rpc"}],
                "factors": [{"field": "payload", "levels": [250, 500], "centre": 500}]}
    document.update(changes)
    return json.dumps(document)  # JSON is YAML


@pytest.mark.parametrize("changes, message", [
    ({"engine": "bullet"}, r"engine: unknown value 'bullet'"),
    ({"design": "lhs"}, r"design: unknown value 'lhs'"),
    ({"durations": [10, -1]}, r"durations\[1\]: must be finite and > 0"),
    ({"seeds": 0}, r"seeds: must be an integer >= 1"),
    ({"schemes": []}, r"schemes: give at least one"),
    ({"schemes": [{"controller": "pid", "compensator": "none"}]}, r"schemes\[0\].controller"),
    ({"schemes": [{"controller": "conventional-smc", "compensator": "fapc"}]},
     r"schemes\[0\].compensator: the conventional SMC has no compensator"),
    ({"factors": [{"field": "payload", "levels": [250, 500], "centre": 400}]},
     r"factors\[0\].centre: 400.0 is not one of the levels"),
    ({"factors": [{"field": "payload", "levels": [500, 500], "centre": 500}]},
     r"factors\[0\].levels: a value is repeated"),
    ({"factors": [{"field": "", "levels": [1], "centre": 1}]}, r"factors\[0\].field"),
    ({"factors": [{"field": "payload", "levels": [500], "centre": 500, "display_scale": 0}]},
     r"factors\[0\].display_scale"),
    ({"quick": {"levels": {"paylod": [500]}}}, r"quick.levels.paylod: .*did you mean 'payload'"),
    ({"quick": {"levels": {"payload": [250]}}}, r"quick.levels.payload: must hold the centre"),
    ({"schemes": [{"controller": "observer-smc", "compensatr": "none"}]}, r"compensatr"),
    ({"factor": []}, r"malformed.*factor"),
    ({"schemes": [{"compensator": "tdc"}, {"compensator": "tdc"}]},
     r"schemes\[1\]: 'observer SMC \+ tdc' is listed twice"),
    ({"schemes": [{"compensator": "tdc", "ensemble": [0.0]}]},
     r"schemes\[0\].ensemble\[0\]: an initial heave offset must be non-zero"),
    ({"schemes": [{"compensator": "tdc", "options": {"preset": "paper"}}]},
     r"schemes\[0\].options.preset: give it as the scheme's preset field"),
    ({"references": [{"name": "a"}, {"name": "a", "source": "hold"}]},
     r"references\[1\].name: 'a' is listed twice"),
    ({"references": [{"name": "a", "durations": [0]}]}, r"references\[0\].durations\[0\]"),
    ({"references": [{"name": "a", "target": "settle"}]},
     r"references\[0\].target: one of \['rest', 'point'\], got 'settle'"),
    ({"references": [{"name": "a"}], "quick": {"references": {"b": []}}},
     r"quick.references.b: not a reference of the study"),
])
def test_a_bad_study_file_names_the_field(tmp_path, changes, message):
    path = tmp_path / "study.yaml"
    path.write_text(study_text(**changes))
    with pytest.raises(RobustnessStudyError, match=message) as info:
        load_study(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("factor, form, message", [
    ({"field": "payload", "levels": [-5, 500], "centre": 500}, "full",
     r"factors\[0\].levels \(payload\): .*payload: must be a finite mass >= 0 kg"),
    ({"field": "inertia.payload_mas", "levels": [500], "centre": 500}, "full",
     r"factors\[0\].levels \(inertia.payload_mas\): .*did you mean 'inertia.payload_mass'"),
    ({"field": "extra_delay_ticks", "levels": [0, 1.5], "centre": 0}, "full",
     r"factors\[0\].levels \(extra_delay_ticks\): .*expected an integer"),
])
def test_a_level_the_scenario_rejects_is_named_when_planning(tmp_path, factor, form, message):
    path = tmp_path / "study.yaml"
    path.write_text(study_text(factors=[factor]))
    study, _ = load_study(path)
    with pytest.raises(RobustnessStudyError, match=message):
        plan_study(study, form, study_file=path)


def test_the_quick_levels_are_named_when_the_scenario_rejects_them(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(study_text(factors=[{"field": "actuator.valve_limit", "levels": [10, 5],
                                         "centre": 10}],
                               quick={"levels": {"actuator.valve_limit": [10, -1]}}))
    study, _ = load_study(path)
    plan_study(study, "full", study_file=path)
    with pytest.raises(RobustnessStudyError, match=r"quick.levels.actuator.valve_limit: .*"
                                                   r"actuator.valve_limit: must be > 0"):
        plan_study(study, "quick", study_file=path)


def test_a_relative_scenario_path_is_relative_to_the_study_file(tmp_path):
    (tmp_path / "heavy.yaml").write_text("inertia:\n  payload_mass: 600.0\n")
    path = tmp_path / "study.yaml"
    path.write_text(study_text(scenario="heavy.yaml",
                               factors=[{"field": "nominal_scale", "levels": [1.0], "centre": 1.0}]))
    study, _ = load_study(path)
    (run,) = plan_study(study, study_file=path).sweep.runs
    assert "payload_mass: 600.0" in run.scenario_yaml


def test_a_missing_study_file_is_a_clear_error(tmp_path):
    with pytest.raises(schema.ConfigError, match="does not exist"):
        load_study(tmp_path / "nope.yaml")


def test_the_outputs_name_the_shipped_study_by_its_place_in_the_package(shipped, tmp_path):
    assert robustness_spec.study_name(shipped[1]) == \
        "stewart_fapc/data/studies/robustness.yaml (shipped)"
    assert robustness_spec.study_name(tmp_path / "s.yaml") == str(tmp_path / "s.yaml")


def test_scheme_labels():
    assert robustness_spec.scheme_label("conventional-smc", "none") == "conventional SMC"
    assert robustness_spec.scheme_label("observer-smc", "none") == "observer SMC"
    assert robustness_spec.scheme_label("observer-smc", "tdc") == "observer SMC + tdc"


def test_schemes_with_presets_references_and_ensembles_expand_into_distinct_runs(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(study_text(
        schemes=[{"compensator": "fapc+rpc"},
                 {"compensator": "fapc+rpc", "preset": "paper", "ensemble": [1e-9, -1e-9]},
                 {"compensator": "fapc+rpc", "label": "wide layer",
                  "options": {"control.smc.eps_c": "0.9"}}],
        references=[{"name": "sine"}, {"name": "hold", "source": "hold", "durations": [0.3]},
                    {"name": "braking", "source": "washout-braking"}]))
    study, _ = load_study(path)
    plan = plan_study(study, "full", study_file=path)
    labels = [label for label, _, _ in plan.schemes]
    assert labels == ["observer SMC + fapc+rpc", "observer SMC + fapc+rpc, preset paper",
                      "wide layer"]
    assert plan.references == ("sine", "hold", "braking")
    # 2 points on the sine + 1 per other reference, x (1 + 3 + 1) runs per point.
    assert len(plan.sweep.runs) == (2 + 1 + 1) * 5 == len({r.key for r in plan.sweep.runs})
    by = {(r.values["scheme"], r.values["reference"], r.values["payload"],
           r.values["perturbation_m"]): r for r in plan.sweep.runs}
    paper = by[(labels[1], "sine", 500.0, 0.0)]
    assert "eps_c: 0.02" in paper.scenario_yaml and paper.initial_offset == 0.0
    assert by[(labels[1], "sine", 500.0, 1e-9)].scenario_yaml == paper.scenario_yaml
    assert by[(labels[1], "sine", 500.0, -1e-9)].initial_offset == -1e-9
    assert "eps_c: 0.9" in by[("wide layer", "sine", 500.0, 0.0)].scenario_yaml
    hold = by[(labels[0], "hold", 500.0, 0.0)]
    assert hold.duration == 0.3 and "terms: []" in hold.scenario_yaml
    assert "!WashoutReference" in by[(labels[0], "braking", 500.0, 0.0)].scenario_yaml
    assert {r.values["payload"] for r in plan.sweep.runs if r.values["reference"] != "sine"} \
        == {500.0}  # the other references run at the centre only
