"""Sections of ``robustness.md`` for the issue-18 extensions: the targets, the references and
the relay schemes' ensembles (:mod:`stewart_fapc.studies.robustness.study` writes the file).

``fmt``: the tables' number format (``robustness.format_value``).
"""

from __future__ import annotations

from stewart_fapc.studies.robustness import targets as robustness_targets
from stewart_fapc.studies.robustness.spec import DURATION, REFERENCE, StudyPlan

SETTLED_PEAK = "max_settled_error_mm"  # max |e| for t >= 1 s, mm (studies.sweeps.runner.run_one)


def references_text(plan: StudyPlan) -> str:
    """The report's clause naming the references run at the centre point besides the first."""
    others = plan.references[1:]
    return (f", and the references {', '.join(f'`{r}`' for r in others)} at the centre point"
            if others else "")


def ensemble_text(plan: StudyPlan) -> str:
    """The report's sentence on the relay schemes' ensembles (empty without ensembles)."""
    if not plan.ensembles:
        return ""
    parts = [f"{label} (initial heave {', '.join(f'{o:+g}' for o in offsets)} m)"
             for label, offsets in plan.ensembles]
    return ("; each run of a relay scheme is repeated from perturbed initial poses, its "
            "numbers shown as value [min-max] over the ensemble: " + "; ".join(parts))


def reference_table(plan: StudyPlan, rows: list[dict], ranking: list[dict], fmt) -> str:
    """Per scheme and reference (at the centre point): failed, peak, settled RMS and
    max |e| after 1 s, with the ensembles' min-max."""
    centre = [row for row in rows if all(row[f.field] == f.centre for f in plan.factors)]
    lines = ["| scheme | reference | duration s | status | peak \\|e\\| mm | settled RMS mm | "
             "\\|e\\| after 1 s mm | chattering N |", "|---|---|---|---|---|---|---|---|"]
    for summary in ranking:
        for row in sorted((r for r in centre if r["scheme"] == summary["scheme"]),
                          key=lambda r: (plan.references.index(r.get(REFERENCE, plan.references[0])),
                                         r[DURATION])):
            text = lambda key: robustness_targets.spread_text(row, key, fmt)  # noqa: E731
            lines.append(f"| {row['scheme']} | {row.get(REFERENCE, plan.references[0])} | "
                         f"{row[DURATION]:g} | {row['status']} | {text('max_peak_error_mm')} | "
                         f"{text('mean_settled_rms_error_mm')} | {text(SETTLED_PEAK)} | "
                         f"{text('mean_chattering_N')} |")
    return "\n".join(lines)


def extra_sections(plan: StudyPlan, rows: list[dict], targets: dict | None, fmt) -> str:
    """The targets (summary and per point), and the centre point per reference."""
    if targets is None:
        return ""
    schemes = [label for label, _, _ in plan.schemes]
    ranking = [{"scheme": label} for label in schemes]
    t = robustness_targets
    return f"""
## Targets (issue 18), computed from the runs

Fixed in `stewart_fapc.studies.robustness.targets` (a relay scheme meets a target only with every
run of its ensemble). "ok": the scheme meets the target there; else what misses it.

{t.summary_table(targets)}

### Every point: no failed run, peak <= 5 mm, settled RMS <= 1 mm, chattering <= 150 N

{t.matrix_table(targets['points'], schemes)}

### The nominal point: peak <= 3 mm, settled RMS <= 0.5 mm

{t.matrix_table(targets['nominal'], schemes)}

### The other references: |e| <= 1 mm after the transient (t >= 1 s); a fast move (target: point): the point target

{t.matrix_table(targets['rest'], schemes)}

## The centre point per reference

{reference_table(plan, rows, ranking, fmt)}
"""


__all__ = ["ensemble_text", "extra_sections", "reference_table", "references_text"]
