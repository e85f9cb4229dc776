"""The preview MPC tuned as the washout was: its search space, its stroke penalty, the box
fitted to a stroke limit (short drives, a 1 s horizon)."""

import copy

import numpy as np
import optuna
import pytest

from stewart_fapc.config import loader, schema
from stewart_fapc.cueing import comparison, mpc_preview, mpc_tuning, washout_tuning

SHORT = schema.MpcParams(horizon=1.0)


@pytest.fixture(scope="module")
def geometry():
    return loader.load_scenario().geometry


@pytest.fixture(scope="module")
def weave():
    """A 4.5 s lateral weave (one 1.5 s period of 2 m/s^2)."""
    return mpc_tuning.weave(amplitude=2.0, period=1.5, periods=1)


def test_the_suggested_parameters_scale_the_defaults():
    base = schema.MpcParams()
    values = {"pose": 2.0, "rate": 0.5, "terminal": 50.0, "omega": 3.0}
    p = mpc_preview.suggest(optuna.trial.FixedTrial(values), base)
    assert p.preview is True and p.terminal_weight == 50.0 and p.prediction_decay == 0.0
    np.testing.assert_allclose(p.pose_weight, 2.0 * np.array(base.pose_weight))
    np.testing.assert_allclose(p.rate_weight, 0.5 * np.array(base.rate_weight))
    np.testing.assert_allclose(p.angular_rate_weight, 3.0 * np.array(base.angular_rate_weight))
    assert p.specific_force_weight == base.specific_force_weight
    scaled = mpc_preview.preview_params(values, box_scale=0.5)
    np.testing.assert_allclose(scaled.workspace_box, 0.5 * np.array(base.workspace_box))
    assert mpc_preview.preview_params().preview is True
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="box_scale: must be in"):
            mpc_preview.preview_params(values, box_scale=bad)


def test_the_fitted_box_keeps_the_stroke_limit_and_is_the_largest(geometry, weave):
    full = mpc_preview._mpc_stroke_use(SHORT, weave, geometry)
    assert mpc_preview.fit_box_scale(SHORT, weave, geometry, min(1.0, 1.1 * full)) == (1.0, full)
    limit, tolerance = 0.6 * full, 0.02
    scale, use = mpc_preview.fit_box_scale(SHORT, weave, geometry, limit, tolerance)
    assert 0.0 < scale < 1.0 and use <= limit
    # Its stroke use is that of the scaled box, and a box larger by the tolerance leaves the limit.
    for factor, fits in ((scale, True), (scale + tolerance, False)):
        p = copy.deepcopy(SHORT)
        p.workspace_box = [factor * b for b in SHORT.workspace_box]
        used = mpc_preview._mpc_stroke_use(p, weave, geometry)
        assert (used <= limit) is fits
        if fits:
            assert used == use
    with pytest.raises(ValueError, match="stroke_limit: must be in"):
        mpc_preview.fit_box_scale(SHORT, weave, geometry, 0.0)
    with pytest.raises(ValueError, match="tolerance: must be in"):
        mpc_preview.fit_box_scale(SHORT, weave, geometry, 0.5, tolerance=1.0)


def test_the_objective_adds_the_stroke_penalty(geometry, weave):
    drives = {"weave": weave}
    plain, per_drive = washout_tuning.objective(schema.WashoutReference(cueing="mpc", mpc=SHORT), drives,
                                                geometry)
    use = per_drive["weave"]["stroke_use"]
    value, _ = mpc_preview.objective(SHORT, drives, geometry, {"weave": 0.5 * use})
    assert value == pytest.approx(plain + mpc_preview.BOX_PENALTY * 1.0)
    assert mpc_preview.objective(SHORT, drives, geometry, {"weave": 2 * use})[0] == pytest.approx(plain)


def test_the_tuning_runs_seeded_from_the_defaults(geometry, weave):
    drives, limits = {"weave": weave}, {"weave": 1.0}
    outcome = mpc_preview.tune(2, drives, geometry, limits, seed=0, base=SHORT)
    assert outcome.trials == 2 and outcome.value <= outcome.default_value
    assert outcome.default_value == pytest.approx(mpc_preview.objective(SHORT, drives, geometry, limits)[0])
    assert set(outcome.values) == {"pose", "rate", "terminal", "omega"}
    with pytest.raises(ValueError, match="stroke_limits: no limit for the drives \\['weave'\\]"):
        mpc_preview.tune(1, drives, geometry, {}, base=SHORT)
    with pytest.raises(ValueError, match="trials: must be >= 1"):
        mpc_preview.tune(0, drives, geometry, limits, base=SHORT)


def test_the_comparison_row_of_the_tuned_preview():
    params = mpc_preview.preview_params(box_scale=0.8)
    reference = comparison.reference_for("MPC (preview, tuned)", "slalom", None, params)
    assert reference.cueing == "mpc" and reference.mpc.workspace_box == params.workspace_box
    assert reference.mpc is not params
    with pytest.raises(ValueError, match="needs its MPC parameters"):
        comparison.reference_for("MPC (preview, tuned)", "slalom", None)


def test_the_preview_table():
    def row(name, f, w, stroke, false):
        return {"row": name, "drive": "braking", "sensed_rms_specific_force_total_m_s2": f,
                "sensed_rms_angular_rate_total_deg_s": w, "stroke_use": stroke, "false_cue_time_s": false}

    rows = [row("classical (tuned)", 1.0, 2.0, 0.4, 2.0), row("MPC (preview)", 0.7, 2.1, 0.45, 0.5),
            row("MPC (preview, tuned)", 0.75, 1.8, 0.39, 0.25)]
    table = comparison.preview_markdown(rows)
    assert "| braking | -30.0 % | +5.0 % | -25.0 % | -10.0 % | 0.450 / 0.390 / 0.400 | 0.50 / 0.25 / 2.00 |" in table
    assert "with preview: MPC (preview, tuned)" in comparison.targets_markdown(
        [dict(r, **{"row": r["row"]}) for r in rows], "MPC (preview, tuned)")
