"""CLI smoke tests: simulate, ablate, reproduce (shortened), their outputs and errors."""

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

from stewart_fapc.cli import common
from stewart_fapc.cli.app import main
from stewart_fapc.config import loader, schema
from stewart_fapc.loop import metrics
from stewart_fapc.loop.results import load_signals
from stewart_fapc.studies import ablation
from stewart_fapc.studies.claims import CLAIM_VARIANTS


def run(args):
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    return result


def test_cli_choices_match_the_configuration():
    assert common.CONTROLLERS == schema.CONTROLLERS
    assert common.COMPENSATORS == schema.COMPENSATORS
    assert common.ENGINES == schema.ENGINES


@pytest.mark.parametrize("engine", ["drake", "mujoco"])
def test_simulate_writes_metrics_signals_and_figures(tmp_path, engine):
    out = tmp_path / "run"
    result = run(["simulate", "--scenario", "default", "--compensator", "tdc", "--duration", "0.3",
                  "--engine", engine, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "observer-smc + tdc" in result.output
    data = json.loads((out / "metrics.json").read_text())
    assert data["compensator"] == "tdc" and data["duration_s"] == 0.3
    assert data["engine"] == engine
    for key in metrics.PER_ACTUATOR_KEYS:
        assert len(data["per_actuator"][key]) == 6, key
    for key in metrics.SUMMARY_KEYS:
        assert key in data
    signals = load_signals(out / "signals.npz")
    assert signals["control_force"].values.shape == (31, 6)
    np.testing.assert_allclose(signals["control_force"].times, np.arange(31) * 0.01, atol=1e-12)
    with open(out / "signals.csv") as handle:
        header = next(csv.reader(handle))
    assert header[0] == "time" and "tracking_error_1" in header and "control_force_6" in header
    for name in ("errors.png", "control.png", "estimate_errors.png", "perturbation.png",
                 "scenario.yaml"):
        assert (out / name).stat().st_size > 0, name
    assert loader.load_scenario(out / "scenario.yaml").compensator == "tdc"


def test_simulate_rejects_bad_input_clearly(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("inertia:\n  payload_mass: -1.0\n")
    result = CliRunner().invoke(main, ["simulate", "--scenario", str(bad), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "inertia.payload_mass" in result.output
    result = CliRunner().invoke(main, ["simulate", "--compensator", "kalman", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "kalman" in result.output
    far = tmp_path / "far.yaml"
    far.write_text("reference: !MotionCueReference\n  terms:\n  - {dof: heave, amplitude: 0.4, "
                   "frequency: 0.5, phase: 0.0}\n")
    result = CliRunner().invoke(main, ["simulate", "--scenario", str(far), "--out", str(tmp_path / "f")])
    assert result.exit_code == 2 and "leg" in result.output and "at t =" in result.output
    assert not (tmp_path / "f").exists()  # rejected before anything was simulated or written


def test_ablate_runs_every_variant_in_parallel(tmp_path):
    out = tmp_path / "ablation"
    result = run(["ablate", "--duration", "0.2", "--jobs", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    rows = json.loads((out / "ablation.json").read_text())
    assert [(r["controller"], r["compensator"]) for r in rows] == list(ablation.VARIANTS)
    assert set(rows[0]) == set(ablation.ROW_KEYS)
    with open(out / "ablation.csv") as handle:
        assert len(list(csv.DictReader(handle))) == len(ablation.VARIANTS)
    assert (out / "ablation.png").stat().st_size > 0


def test_ablate_on_the_mujoco_engine(tmp_path):
    out = tmp_path / "ablation"
    result = run(["ablate", "--duration", "0.2", "--jobs", "2", "--engine", "mujoco", "--out",
                  str(out)])
    assert result.exit_code == 0, result.output
    rows = json.loads((out / "ablation.json").read_text())
    assert [(r["controller"], r["compensator"]) for r in rows] == list(ablation.VARIANTS)


def test_ablate_in_process_matches_parallel(tmp_path):
    scenario = loader.load_scenario()
    scenario.duration = 0.1
    serial, _ = ablation.ablate(scenario, jobs=1, progress=False)
    parallel, _ = ablation.ablate(scenario, jobs=2, progress=False)
    for a, b in zip(serial, parallel):
        assert a["max_peak_error_mm"] == b["max_peak_error_mm"]  # deterministic


def test_reproduce_writes_claims_and_figures(tmp_path):
    out = tmp_path / "reproduce"
    result = run(["reproduce", "--duration", "0.2", "--jobs", "2", "--scenario", "simulation",
                  "--scenario", "experiment-like", "--preset", "default", "--out", str(out)])
    assert result.exit_code == 0, result.output
    text = (out / "claims.md").read_text()
    assert "| 1a |" in text and "| 8 |" in text and "simulation / default" in text
    assert "experiment-like / default" in text
    claims = json.loads((out / "claims.json").read_text())
    table, check = text.split("## Engine cross-check: simulation / default")
    assert len(claims["simulation/default"]) == table.count("\n| ") - 1
    # The proposed scheme on the other engine beside the reproduction's (MuJoCo by default).
    rows = claims["engine_cross_check"]["rows"]
    assert {row["figure"] for row in rows} >= {"peak_error_mm", "settled_rms_error_mm",
                                               "perturbation_estimate_error_N"}
    for row in rows:
        if row["mujoco"] is None:  # needs t >= 1 s (NaN, written as null)
            assert row["drake"] is None and row["difference"] is None
        else:
            assert row["difference"] == pytest.approx(abs(row["mujoco"] - row["drake"]), abs=1e-12)
    assert check.count("\n| ") == len(rows) + 1
    # The README's table: one row per claim, a verdict per scenario / preset, the totals.
    summary = (out / "claims_summary.md").read_text().splitlines()
    assert summary[0].endswith("| simulation / default | experiment-like / default |")
    assert len(summary) == 2 + len(claims["simulation/default"]) + 1
    for line, claim in zip(summary[2:], claims["simulation/default"]):
        verdicts = [cell.strip() for cell in line.split(" | ")[-2:]]
        verdicts[-1] = verdicts[-1].rstrip(" |")
        assert line.startswith(f"| {claim['number']} |")
        assert claim["printed"].replace("|", "\\|") in line  # "chaotic" for a chaotic figure
        assert verdicts[0] == ("⚠️" if claim["fragile"] else
                               {True: "✅", False: "❌", None: "n/a"}[claim["holds"]])
        assert set(verdicts) <= {"✅", "❌", "n/a", "⚠️"}
        assert claim["members"] in (2, 5)  # the nominal run and its probe, or the ensemble
    column = claims["experiment-like/default"]
    held, fragile = sum(c["holds"] is True for c in column), sum(c["fragile"] for c in column)
    assert summary[-1].endswith(f"**{held} / {len(column)}**"
                                + (f" ({fragile} fragile)" if fragile else "") + " |")
    # The ablation table's ensemble columns: every run of a claim variant has a probe member;
    # a variant that no claim reads (rpc, tdc-literal) is one run, not probed.
    with open(out / "ablation.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 14
    for row in rows:
        probed = (row["controller"], row["compensator"]) in CLAIM_VARIANTS
        assert row["ensemble_members"] in (("2", "5") if probed else ("1",))
        assert row["chaotic"] in (("True", "False") if probed else ("",))
        assert float(row["max_peak_error_mm_min"]) <= float(row["max_peak_error_mm"]) \
            <= float(row["max_peak_error_mm_max"])
    for figure in ("fig11_12_reference.png", "fig13_14_conventional_smc.png",
                   "fig15_16_fapc_rpc_errors.png", "fig17_18_fapc_rpc_estimate_errors.png",
                   "fig19_fapc_only_errors.png", "fig20_fapc_only_perturbation.png",
                   "fig21_perturbation_vs_estimate.png", "fig22_23_experiment_errors.png",
                   "fig24_experiment_estimate_errors.png", "fig25_experiment_perturbation.png",
                   "fig26_27_experiment_observer_smc.png", "fig28_control_input.png"):
        assert (out / figure).stat().st_size > 1000, figure
    rows = json.loads((out / "ablation.json").read_text())
    assert len(rows) == 2 * len(ablation.VARIANTS) and {r["scenario"] for r in rows} == {
        "simulation", "experiment-like"}


@pytest.mark.parametrize("args", [["ablate", "--jobs", "0", "--out", "x"]])
def test_bad_job_count(args, tmp_path):
    result = CliRunner().invoke(main, args[:-1] + [str(tmp_path / "x")])
    assert result.exit_code == 2 and "--jobs" in result.output


@pytest.mark.parametrize("controller", ["adrc", "arc"])
def test_simulate_runs_a_baseline_with_no_compensator(tmp_path, controller):
    out = tmp_path / "run"
    result = run(["simulate", "--scenario", "default", "--controller", controller, "--duration",
                  "0.3", "--engine", "mujoco", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert f"{controller} + none" in result.output
    data = json.loads((out / "metrics.json").read_text())
    assert data["controller"] == controller and data["compensator"] == "none"
    assert (out / "errors.png").exists() and (out / "control.png").exists()
    bad = run(["simulate", "--scenario", "default", "--controller", controller, "--compensator",
               "rpc", "--duration", "0.3", "--out", str(tmp_path / "bad")])
    assert bad.exit_code != 0 and "takes no compensator" in bad.output


def test_simulate_runs_the_robust_scenario_by_default_and_says_so(tmp_path):
    """Issue 18: what `simulate` runs without --scenario is the scheme that holds the envelope."""
    result = run(["simulate", "--duration", "0.2", "--engine", "mujoco", "--no-figures", "--out",
                  str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    assert "scenario robust (the default; --scenario default: the paper's scheme)" in result.output
    data = json.loads((tmp_path / "r" / "metrics.json").read_text())
    expected = loader.load_scenario("robust")
    assert (data["controller"], data["compensator"]) == (expected.controller, "none")
    assert expected.controller == "arc" and expected.preset == "robust"
    named = run(["simulate", "--scenario", "default", "--duration", "0.2", "--engine", "mujoco",
                 "--no-figures", "--out", str(tmp_path / "d")])
    assert named.exit_code == 0 and "the default;" not in named.output
    assert "observer-smc + fapc+rpc (default)" in named.output


def test_simulate_and_ablate_run_the_scenario_s_duration(tmp_path, monkeypatch):
    """Without --duration, the scenario's own duration (9 s here), said in the start message."""
    path = tmp_path / "nine.yaml"
    path.write_text("duration: 9.0\nplant:\n  engine: mujoco\n")
    result = run(["simulate", "--scenario", str(path), "--no-figures", "--out", str(tmp_path / "s")])
    assert result.exit_code == 0, result.output
    assert f"9 s (the duration of scenario {path})" in result.output.splitlines()[0]
    data = json.loads((tmp_path / "s" / "metrics.json").read_text())
    assert data["duration_s"] == 9.0
    assert load_signals(tmp_path / "s" / "signals.npz")["true_stroke"].times[-1] == pytest.approx(9.0)
    # ablate: the seven variants receive the scenario's 9 s (their runs are stubbed here).
    seen = []

    def fake_ablate(scenario, presets=None, jobs=1, progress=True, keep_results=False):
        seen.append(scenario.duration)
        row = {key: 1.0 for key in ablation.ROW_KEYS}
        row.update(controller=scenario.controller, compensator=scenario.compensator,
                   preset=scenario.preset)
        return [row], [None]

    monkeypatch.setattr(ablation, "ablate", fake_ablate)
    result = run(["ablate", "--scenario", str(path), "--jobs", "1", "--out", str(tmp_path / "a")])
    assert result.exit_code == 0, result.output
    assert seen == [9.0]
    assert "7 runs of 9 s (the duration of scenario" in result.output
    result = run(["ablate", "--scenario", str(path), "--duration", "0.5", "--jobs", "1", "--out",
                  str(tmp_path / "b")])
    assert seen[-1] == 0.5 and "7 runs of 0.5 s (from --duration)" in result.output


def test_simulate_refuses_a_short_vehicle_csv_and_holds_it_with_a_warning(tmp_path):
    from stewart_fapc.cueing import vehicle

    vehicle.write_vehicle_csv(tmp_path / "short.csv", vehicle.VehicleMotion.at_rest(0.5))
    path = tmp_path / "drive.yaml"
    text = ("duration: 0.8\nplant:\n  engine: mujoco\nreference: !WashoutReference\n"
            "  vehicle: short.csv\n")
    path.write_text(text)
    result = CliRunner().invoke(main, ["simulate", "--scenario", str(path), "--out",
                                       str(tmp_path / "o")])
    assert result.exit_code == 2
    assert (f"error: reference.vehicle: vehicle CSV {tmp_path / 'short.csv'}: the record ends at "
            "t = 0.5 s, before the run's duration 0.8 s") in result.output
    path.write_text(text + "  hold_last: true\n")
    result = run(["simulate", "--scenario", str(path), "--no-figures", "--out", str(tmp_path / "h")])
    assert result.exit_code == 0, result.output
    warning = "holding its last sample to the end (reference.hold_last)"
    assert warning in result.output  # the run's log: the command's output ...
    saved = json.loads((tmp_path / "h" / "metrics.json").read_text())
    assert len(saved["warnings"]) == 1 and warning in saved["warnings"][0]  # ... and metrics.json
