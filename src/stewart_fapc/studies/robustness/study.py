"""The robustness study: run it (resumable), rank the schemes, write tables and figures.

>>> from stewart_fapc.studies.robustness import spec as robustness_spec, study as robustness  # doctest: +SKIP
>>> study, path = robustness_spec.load_study()       # the shipped robustness.yaml
>>> plan = robustness_spec.plan_study(study, "quick", study_file=path)      # doctest: +SKIP
>>> outcome = robustness.run_study(plan, "results/robustness", jobs=2)    # doctest: +SKIP

Files in ``DIR``: ``runs/<key>.json`` and ``sweep.csv`` / ``sweep.json`` (the
sweep runner's, :mod:`stewart_fapc.studies.sweeps.store`), ``robustness.csv``
/ ``robustness.json`` (every distinct run, :data:`ROW_KEYS`; the JSON adds the
study, the ranking and the counts), ``robustness.md`` (the ranking and the
per-factor table) and ``robustness_<factor>.png`` (one per factor,
:func:`stewart_fapc.views.robustness_plots.factor_figure`), all written
atomically. A rerun skips the finished runs and rewrites the outputs from all
run files, so the tables are always regenerated from the runs.

The ranking (:data:`RANKING`, fixed here, never tuned to a result) orders the
schemes by, in turn: the number of failed runs (diverged or error; fewer
first), the worst settled RMS |e| over the runs that finished, the worst peak
|e| over those runs, and the median settled RMS |e| over them (lower first).
A scheme with no finished run, or no defined value, sorts last on that key.
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from dataclasses import dataclass
from pathlib import Path

from stewart_fapc.files import atomic_write_text, json_safe
from stewart_fapc.studies.robustness import report as robustness_report
from stewart_fapc.studies.robustness import targets as robustness_targets
from stewart_fapc.studies.sweeps import runner as sweep
from stewart_fapc.studies.robustness.spec import DURATION, REFERENCE, StudyPlan, study_name
from stewart_fapc.studies.sweeps.store import SweepStore, row_keys

SETTLED_PEAK = "max_settled_error_mm"  # max |e| for t >= 1 s, mm (studies.sweeps.runner.run_one)
from stewart_fapc.views import plots, robustness_plots

# The ranking criterion, in order: (key of a scheme summary, what it is). Lower is better.
RANKING = (
    ("failed", "failed runs (diverged or error)"),
    ("worst_settled_rms_mm", "worst settled RMS |e| over the finished runs, mm"),
    ("worst_peak_mm", "worst peak |e| over the finished runs, mm"),
    ("median_settled_rms_mm", "median settled RMS |e| over the finished runs, mm"),
)
FAILED = ("diverged", "error")
# Shown beside the ranking, not in it: the worst chattering (RMS of the change of u per tick)
# tells a scheme that tracks by relaying (tens of kN per tick) from one that tracks smoothly.
SHOWN = (("worst_chattering_N", "worst chattering (RMS Δu per tick) over the finished runs, N"),)
MAX_LISTED = 40  # failed runs listed in robustness.md (all are in robustness.csv)


def row_columns(plan: StudyPlan) -> tuple:
    """The columns of ``robustness.csv``: the sweep row's (the scheme's label second), and
    ``max_settled_error_mm`` (max |e| for t >= 1 s, from the run files)."""
    keys = row_keys(plan.sweep.fields)
    if "scheme" not in keys:
        keys = keys[:1] + ("scheme",) + keys[1:]
    return keys + (SETTLED_PEAK,)


def study_rows(plan: StudyPlan, sweep_rows: list[dict], out_dir=None) -> list[dict]:
    """The sweep rows with each run's scheme label (``scheme``) and, from the run files in
    ``out_dir`` (when given), ``max_settled_error_mm``."""
    labels = {(controller, compensator): label for label, controller, compensator in plan.schemes}
    store = SweepStore(out_dir) if out_dir is not None else None
    rows = []
    for row in sweep_rows:
        row = {**row, "scheme": row.get("scheme") or labels[(row["controller"],
                                                               row["compensator"])]}
        record = store.read(row["key"]) if store is not None else None
        row[SETTLED_PEAK] = ((record or {}).get("metrics") or {}).get(SETTLED_PEAK)
        rows.append(row)
    return rows


def centre_rows(plan: StudyPlan, rows: list[dict]) -> list[dict]:
    """The rows on the centre reference (the factors' OFAT lines run there)."""
    centre = plan.references[0]
    return [row for row in rows if row.get(REFERENCE, centre) == centre]


def row_durations(rows: list[dict], plan: StudyPlan) -> tuple:
    """Every duration of the rows (the references may have their own), longest last."""
    return tuple(sorted({row[DURATION] for row in rows} | set(plan.durations)))


def _values(rows, key) -> list[float]:
    return [row[key] for row in rows if row.get(key) is not None and math.isfinite(row[key])]


def describe(row: dict, factors, centre_text: str = "centre",
             centre_reference: str | None = None) -> str:
    """Where a run is: its factors off the centre (display units), its reference when it is
    not ``centre_reference`` (None: not shown), and its duration."""
    off = [f"{f.label or f.field} = {row[f.field] * f.display_scale:g}" for f in factors
           if row[f.field] != f.centre]
    if centre_reference is not None and row.get(REFERENCE, centre_reference) != centre_reference:
        off.append(f"reference {row[REFERENCE]}")
    return f"{', '.join(off) or centre_text}, {row[DURATION]:g} s"


def scheme_summary(rows: list[dict], scheme: str, factors, durations,
                   centre_reference: str | None = None) -> dict:
    """The ranking keys of one scheme over its rows (module docstring)."""
    mine = [row for row in rows if row["scheme"] == scheme]
    finished = [row for row in mine if row["status"] == "ok"]
    summary = {"scheme": scheme, "runs": len(mine),
               "diverged": sum(row["status"] == "diverged" for row in mine),
               "errors": sum(row["status"] == "error" for row in mine),
               "missing": sum(row["status"] == "missing" for row in mine),
               "failed_by_duration": {f"{d:g}": sum(row["status"] in FAILED for row in mine
                                                    if row[DURATION] == d) for d in durations}}
    summary["failed"] = summary["diverged"] + summary["errors"]
    for name, key in (("settled_rms_mm", "mean_settled_rms_error_mm"),
                      ("peak_mm", "max_peak_error_mm"), ("chattering_N", "mean_chattering_N")):
        defined = [row for row in finished if row.get(key) is not None]
        worst = max(defined, key=lambda row: row[key], default=None)
        summary[f"worst_{name}"] = None if worst is None else worst[key]
        summary[f"worst_{name}_at"] = None if worst is None else describe(
            worst, factors, centre_reference=centre_reference)
    settled = _values(finished, "mean_settled_rms_error_mm")
    summary["median_settled_rms_mm"] = statistics.median(settled) if settled else None
    return summary


def ranking_key(summary: dict) -> tuple:
    """The sort key of :data:`RANKING` (an undefined value sorts last)."""
    return tuple(math.inf if summary[key] is None else summary[key] for key, _ in RANKING)


def rank_schemes(rows: list[dict], schemes, factors, durations,
                 centre_reference: str | None = None) -> list[dict]:
    """The scheme summaries sorted by :data:`RANKING`, each with its ``rank`` (1 = most
    robust; equal keys share a rank; ties keep the order of ``schemes``)."""
    summaries = sorted((scheme_summary(rows, label, factors, durations, centre_reference)
                        for label in schemes), key=ranking_key)
    for i, summary in enumerate(summaries):
        same = i > 0 and ranking_key(summary) == ranking_key(summaries[i - 1])
        summary["rank"] = summaries[i - 1]["rank"] if same else i + 1
    return summaries


def factor_line(rows: list[dict], factor, factors) -> list[dict]:
    """The rows on ``factor``'s line: every other factor at its centre (both designs)."""
    return [row for row in rows
            if all(row[f.field] == f.centre for f in factors if f.field != factor.field)]


def factor_points(rows: list[dict], factor, factors, schemes, durations) -> dict:
    """scheme -> {duration -> [LinePoint]} along ``factor``'s line; with several seeds a
    point is the worst of its runs (and failed when any failed)."""
    line = factor_line(rows, factor, factors)
    result = {}
    for scheme in schemes:
        result[scheme] = {}
        for duration in durations:
            points = []
            for level in factor.levels:
                runs = [row for row in line if row["scheme"] == scheme and
                        row[DURATION] == duration and row[factor.field] == level]
                if not runs:
                    continue
                peak, settled = (_values(runs, k) for k in ("max_peak_error_mm",
                                                            "mean_settled_rms_error_mm"))
                points.append(robustness_plots.LinePoint(
                    level=level * factor.display_scale, peak_mm=max(peak, default=None),
                    settled_rms_mm=max(settled, default=None),
                    failed=any(row["status"] in FAILED for row in runs)))
            result[scheme][duration] = sorted(points, key=lambda p: p.level)
    return result


def format_value(value) -> str:
    """A number for the tables: 3 significant digits, whole units from 100; n/a for None."""
    return "n/a" if value is None else f"{value:.3g}" if value < 100 else f"{value:.0f}"


def ranking_table(ranking: list[dict], durations) -> str:
    """The Markdown table "which scheme is most robust"."""
    split = " / ".join(f"{d:g} s" for d in durations)
    lines = [f"| rank | scheme | runs | failed ({split}) | worst settled RMS \\|e\\| mm (where) | "
             "worst peak \\|e\\| mm (where) | median settled RMS mm | worst chattering N "
             "(where; not ranked) |",
             "|---|---|---|---|---|---|---|---|"]
    for s in ranking:
        failed = f"{s['failed']} ({' / '.join(str(n) for n in s['failed_by_duration'].values())})"
        lines.append(f"| {s['rank']} | {s['scheme']} | {s['runs']} | {failed} | "
                     f"{format_value(s['worst_settled_rms_mm'])} ({s['worst_settled_rms_mm_at'] or '-'}) | "
                     f"{format_value(s['worst_peak_mm'])} ({s['worst_peak_mm_at'] or '-'}) | "
                     f"{format_value(s['median_settled_rms_mm'])} | "
                     f"{format_value(s['worst_chattering_N'])} ({s['worst_chattering_N_at'] or '-'}) |")
    return "\n".join(lines)


def factor_table(rows: list[dict], plan: StudyPlan, ranking: list[dict]) -> str:
    """Per scheme (ranking order) and factor: the worst settled RMS along the factor's line
    over its levels and durations, and how many runs of the line failed."""
    names = [f.label or f.field for f in plan.factors]
    lines = ["| scheme | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for summary in ranking:
        cells = []
        for factor in plan.factors:
            line = [row for row in factor_line(rows, factor, plan.factors)
                    if row["scheme"] == summary["scheme"]]
            worst = max(_values([r for r in line if r["status"] == "ok"],
                                "mean_settled_rms_error_mm"), default=None)
            failed = sum(row["status"] in FAILED for row in line)
            cells.append(format_value(worst) + (f" (x{failed} failed)" if failed else ""))
        lines.append(f"| {summary['scheme']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def command_line(plan: StudyPlan, study_file) -> str:
    """The command that regenerates these outputs (``--out DIR`` left out)."""
    shipped = study_name(study_file).endswith("(shipped)")
    return ("stewart-fapc robustness" + (" --quick" if plan.form == "quick" else "")
            + ("" if shipped else f" --study {study_file}"))


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'s' if n != 1 else ''}"


def markdown(plan: StudyPlan, rows: list[dict], ranking: list[dict], study_file, figures,
             targets: dict | None = None) -> str:
    """``robustness.md``: the study, the ranking with its criterion, the per-factor table,
    the targets (when given: :func:`stewart_fapc.studies.robustness.targets.evaluate`)."""
    durations = " and ".join(f"{d:g} s" for d in row_durations(rows, plan))
    factors = "\n".join(
        f"| {f.label or f.field} | `{f.field}` | "
        f"{', '.join(f'{v * f.display_scale:g}' for v in f.levels)} | {f.centre * f.display_scale:g} |"
        for f in plan.factors)
    criterion = "; then ".join(text for _, text in RANKING)
    bad = [row for row in rows if row["status"] in FAILED]
    failures = "\n".join(f"- {row['scheme']}, {describe(row, plan.factors, centre_reference=plan.references[0])}: {row['status']}"
                         + (f" at t = {row['diverged_time_s']:g} s"
                            if row["diverged_time_s"] is not None else "")
                         + f": {row['message']}" for row in bad[:MAX_LISTED]) or "none"
    if len(bad) > MAX_LISTED:
        failures += f"\n- ... and {len(bad) - MAX_LISTED} more (robustness.csv, column status)"
    missing = sum(row["status"] == "missing" for row in rows)
    return f"""# Robustness study ({plan.form} form)

Generated by `{command_line(plan, study_file)}` from `{study_name(study_file)}`
(base scenario `{plan.scenario}`, engine `{plan.sweep.engine}`). Design: **{plan.design}**,
{plan.points} points x {len(plan.schemes)} schemes x {_count(len(plan.durations), 'duration')}
({' and '.join(f'{d:g} s' for d in plan.durations)}) x {_count(len(plan.sweep.seeds), 'seed')} on the reference `{plan.references[0]}`{robustness_report.references_text(plan)}:
{_count(len(rows), 'distinct run')} ({durations}){f' ({missing} missing)' if missing else ''}{robustness_report.ensemble_text(plan)}.

| factor | field | levels | centre |
|---|---|---|---|
{factors}

## Which scheme is most robust

Ranked by (lower first, fixed in `stewart_fapc.studies.robustness.study.RANKING`): {criterion}.
A run is failed when it diverged (a tracking error past half the stroke range, or a non-finite
signal) or raised an error. "Settled RMS" is the mean over the actuators of the RMS of e for
t >= 1 s; "peak" the largest |e| of any actuator; "chattering" the mean over the actuators of the
RMS change of the control force u per 10 ms tick (shown, not ranked).

{ranking_table(ranking, row_durations(rows, plan))}

## Per factor: worst settled RMS |e| (mm) along each factor's line

Each factor's levels with the other factors at their centre, over the durations; "x n failed":
runs of that line that diverged or failed (not in the worst).

{factor_table(centre_rows(plan, rows), plan, ranking)}
{robustness_report.extra_sections(plan, rows, targets, format_value)}
## Failed runs

{failures}

Figures: {', '.join(f'`{Path(p).name}`' for p in figures)}.
"""


def write_rows(plan: StudyPlan, rows: list[dict], ranking: list[dict], out: Path,
               study_file, targets: dict | None = None) -> dict:
    """``robustness.csv`` and ``robustness.json`` (atomic)."""
    columns = row_columns(plan)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if row[k] is None else json.dumps(row[k])
                         if isinstance(row[k], (list, dict)) else row[k] for k in columns})
    csv_path = atomic_write_text(out / "robustness.csv", text.getvalue())
    document = {"study": study_name(study_file), "form": plan.form, "design": plan.design,
                "scenario": plan.scenario, "engine": plan.sweep.engine,
                "schemes": [label for label, _, _ in plan.schemes],
                "factors": [{"field": f.field, "label": f.label, "levels": list(f.levels),
                             "centre": f.centre, "display_scale": f.display_scale}
                            for f in plan.factors],
                "durations_s": list(plan.durations), "seeds": list(plan.sweep.seeds),
                "points": plan.points, "runs": len(rows),
                "ranking_criterion": [{"key": k, "meaning": m} for k, m in RANKING],
                "shown_not_ranked": [{"key": k, "meaning": m} for k, m in SHOWN],
                "ranking": ranking, "targets": targets,
                "references": list(plan.references),
                "ensembles": {label: list(offsets) for label, offsets in plan.ensembles},
                "columns": list(columns),
                "rows": [{k: row[k] for k in columns} for row in rows]}
    json_path = atomic_write_text(out / "robustness.json",
                                  json.dumps(json_safe(document), indent=1, allow_nan=False) + "\n")
    return {"csv": csv_path, "json": json_path}


def write_figures(plan: StudyPlan, rows: list[dict], out: Path) -> list[Path]:
    """One figure per factor (``robustness_<field>.png``, dots as underscores)."""
    schemes = [label for label, _, _ in plan.schemes]
    paths = []
    for factor in plan.factors:
        lines = factor_points(rows, factor, plan.factors, schemes, plan.durations)
        figure = robustness_plots.factor_figure(factor.label or factor.field,
                                                factor.centre * factor.display_scale, lines,
                                                plan.durations)
        name = "robustness_" + factor.field.replace(".", "_") + ".png"
        paths.append(plots.save_figure(figure, out / name))
    return paths


@dataclass
class RobustnessOutcome:
    """What :func:`run_study` did and wrote."""

    sweep: sweep.SweepOutcome  # the runner's outcome (ran, skipped, counts)
    rows: list  # every distinct run (robustness.csv)
    ranking: list  # scheme summaries in ranking order (rank_schemes)
    paths: dict  # "csv", "json", "markdown" -> Path; "figures" -> [Path]


def write_outputs(plan: StudyPlan, rows: list[dict], out_dir, study_file="") -> tuple[list, dict]:
    """Rank and write every output from ``rows`` (:func:`study_rows`); returns (ranking, paths)."""
    out = Path(out_dir)
    schemes = [label for label, _, _ in plan.schemes]
    fields = [f.field for f in plan.factors]
    main = robustness_targets.attach_spread(rows, fields)  # the ensembles' members folded in
    ranking = rank_schemes(main, schemes, plan.factors, row_durations(main, plan),
                           plan.references[0])
    targets = robustness_targets.evaluate(main, plan.factors, schemes, plan.references[0],
                                          plan.reference_targets)
    paths = write_rows(plan, rows, ranking, out, study_file, targets)
    paths["figures"] = write_figures(plan, centre_rows(plan, main), out)
    paths["markdown"] = atomic_write_text(
        out / "robustness.md", markdown(plan, main, ranking, study_file, paths["figures"],
                                        targets))
    return ranking, paths


def run_study(plan: StudyPlan, out_dir, jobs: int = 1, scheduler: str | None = None,
              progress: bool = True, retry_errors: bool = False, on_start=None,
              study_file="") -> RobustnessOutcome:
    """Run the runs of ``plan`` without a file in ``out_dir/runs`` and write every output.

    ``jobs``, ``scheduler``, ``progress``, ``retry_errors``, ``on_start``: as
    :func:`stewart_fapc.studies.sweeps.runner.run_sweep`; ``study_file``: named in the outputs.
    """
    meta = {"study": study_name(study_file), "form": plan.form, "design": plan.design,
            "durations_s": list(plan.durations)}
    outcome = sweep.run_sweep(plan.sweep, out_dir, jobs=jobs, scheduler=scheduler,
                              progress=progress, retry_errors=retry_errors, meta=meta,
                              on_start=on_start)
    rows = study_rows(plan, outcome.rows, out_dir)
    ranking, paths = write_outputs(plan, rows, out_dir, study_file)
    return RobustnessOutcome(sweep=outcome, rows=rows, ranking=ranking, paths=paths)
