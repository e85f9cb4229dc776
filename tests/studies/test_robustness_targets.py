"""The robustness targets and the ensembles' spread, on hand-made rows."""

from stewart_fapc.studies.robustness import targets
from stewart_fapc.studies.robustness.spec import StudyFactor

FACTORS = (StudyFactor(field="payload", levels=[0.0, 500.0], centre=500.0, label="payload (kg)"),)


def row(scheme, peak, rms, chatter, payload=500.0, reference="sine", duration=10.0,
        status="ok", settled_peak=None, perturbation=0.0):
    return {"scheme": scheme, "status": status, "payload": payload, "reference": reference,
            "duration_s": duration, "perturbation_m": perturbation, "max_peak_error_mm": peak,
            "mean_settled_rms_error_mm": rms, "mean_chattering_N": chatter,
            "max_settled_error_mm": settled_peak}


def test_an_ensemble_folds_into_its_run_with_the_min_max_and_is_judged_by_its_worst():
    rows = [row("R", 2.0, 0.4, 100.0), row("R", 6.0, 0.3, 90.0, perturbation=1e-9),
            row("R", 1.0, 0.2, 80.0, perturbation=-1e-9), row("S", 2.0, 0.4, 100.0)]
    main = targets.attach_spread(rows, ["payload"])
    assert [(r["scheme"], r["max_peak_error_mm"]) for r in main] == [("R", 2.0), ("S", 2.0)]
    assert main[0]["spread"]["max_peak_error_mm"] == [1.0, 6.0] and main[1]["spread"] is None
    assert targets.worst(main[0], "max_peak_error_mm") == 6.0
    assert targets.misses(main[0], targets.POINT_TARGET) == ["peak 6"]  # 6 > 5 mm
    assert targets.misses(main[1], targets.POINT_TARGET) == []
    assert targets.spread_text(main[0], "max_peak_error_mm", lambda v: f"{v:g}") == "2 [1-6]"


def test_the_targets_are_met_where_one_scheme_meets_every_limit():
    rows = targets.attach_spread([
        row("A", 2.0, 0.4, 100.0), row("B", 4.0, 0.9, 149.0),              # nominal point
        row("A", 5.5, 0.4, 100.0, payload=0.0), row("B", 4.0, 1.2, 10.0, payload=0.0),
        row("A", 0.1, 0.1, 1.0, reference="hold", duration=120.0, settled_peak=0.5),
        row("B", 0.1, 0.1, 1.0, reference="hold", duration=120.0, status="diverged",
            settled_peak=0.2),
    ], ["payload"])
    result = targets.evaluate(rows, FACTORS, ["A", "B"], "sine")
    points = {e["point"]: e for e in result["points"]}
    assert points["nominal point"]["meeting"] == ["A", "B"]
    assert points["payload (kg) = 0"]["per_scheme"] == {"A": ["peak 5.5"], "B": ["RMS 1.2"]}
    assert result["nominal"][0]["meeting"] == ["A"]  # B: peak 4 > 3 mm, RMS 0.9 > 0.5 mm
    assert result["nominal"][0]["per_scheme"]["B"] == ["peak 4", "RMS 0.9"]
    assert result["rest"][0]["per_scheme"] == {"A": [], "B": ["failed (diverged)"]}
    assert result["met"] == {"points": False, "nominal": True, "rest": True}
    summary = targets.summary_table(result)
    assert "| no | 1 of 2 | payload (kg) = 0 (10 s) |" in summary
    assert "| payload (kg) = 0 (10 s) | peak 5.5 | RMS 1.2 | 0 |" in \
        targets.matrix_table(result["points"], ["A", "B"])


def test_a_reference_with_the_point_target_is_judged_like_a_point():
    # The fast return ("point"): peak <= 5 mm, RMS <= 1 mm, chattering <= 150 N; its |e| after
    # 1 s (the move itself) is not judged. The hold keeps the rest target.
    rows = targets.attach_spread([
        row("A", 2.0, 0.4, 100.0), row("B", 2.0, 0.4, 100.0),
        row("A", 4.9, 0.6, 20.0, reference="return", duration=6.0, settled_peak=4.9),
        row("B", 5.1, 0.6, 20.0, reference="return", duration=6.0, settled_peak=5.1),
        row("A", 0.1, 0.1, 1.0, reference="hold", duration=10.0, settled_peak=1.5),
        row("B", 0.1, 0.1, 1.0, reference="hold", duration=10.0, settled_peak=0.5),
    ], ["payload"])
    result = targets.evaluate(rows, FACTORS, ["A", "B"], "sine",
                              reference_targets=(("hold", "rest"), ("return", "point")))
    rest = {e["reference"]: e for e in result["rest"]}
    assert rest["return"]["per_scheme"] == {"A": [], "B": ["peak 5.1"]}
    assert rest["return"]["target"].startswith("peak |e| <= 5 mm")
    assert rest["hold"]["per_scheme"] == {"A": ["e after 1 s 1.5"], "B": []}
    # Without the pairs every other reference keeps the rest target (as before).
    plain = {e["reference"]: e for e in targets.evaluate(rows, FACTORS, ["A", "B"], "sine")["rest"]}
    assert plain["return"]["per_scheme"] == {"A": ["e after 1 s 4.9"], "B": ["e after 1 s 5.1"]}
