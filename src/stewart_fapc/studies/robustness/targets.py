"""The robustness study's targets (issue 18), computed from its rows, and the ensembles' spread.

Targets (:data:`POINT_TARGET`, :data:`NOMINAL_TARGET`, :data:`REST_TARGET`; fixed
here, never tuned to a result):

* **every point** of the design (each factor level on its OFAT line, each
  duration, on the centre reference): at least one scheme with no failed run,
  peak |e| <= 5 mm, settled RMS |e| <= 1 mm and chattering <= 150 N;
* **the nominal point** (every factor at its centre): peak <= 3 mm and settled
  RMS <= 0.5 mm (and no failure), for at least one scheme;
* **every other reference** (a hold at rest, the 120 s hold, the braking drive
  for 60 s), at the centre of every factor: max |e| for t >= 1 s
  (``max_settled_error_mm``, after the start transient) <= 1 mm, no failure; a
  reference whose ``target`` is "point" (a fast move: the fast return to neutral) is
  held to the point target instead (the loop must track it as it tracks the sine).

A scheme with an ensemble (chaotic relay runs, ``Scheme.ensemble``) meets a
target at a point only if every member of the ensemble meets it: its numbers are
the worst over the ensemble (:func:`attach_spread` gives the min-max).
"""

from __future__ import annotations

import math

from stewart_fapc.studies.robustness.spec import DURATION, PERTURBATION, REFERENCE, SCHEME

FAILED = ("diverged", "error")
SPREAD_KEYS = ("max_peak_error_mm", "mean_settled_rms_error_mm", "mean_chattering_N",
               "max_settled_error_mm")
# (row key, limit, what) per target; a value above its limit, a missing one or a failed
# run misses the target.
POINT_TARGET = (("max_peak_error_mm", 5.0, "peak |e| <= 5 mm"),
                ("mean_settled_rms_error_mm", 1.0, "settled RMS |e| <= 1 mm"),
                ("mean_chattering_N", 150.0, "chattering <= 150 N"))
NOMINAL_TARGET = (("max_peak_error_mm", 3.0, "peak |e| <= 3 mm"),
                  ("mean_settled_rms_error_mm", 0.5, "settled RMS |e| <= 0.5 mm"))
REST_TARGET = (("max_settled_error_mm", 1.0, "|e| <= 1 mm for t >= 1 s"),)
ABBREVIATION = {"max_peak_error_mm": "peak", "mean_settled_rms_error_mm": "RMS",
                "mean_chattering_N": "chatter", "max_settled_error_mm": "e after 1 s"}


def _point_key(row: dict, fields) -> tuple:
    return (row[SCHEME], row.get(REFERENCE), row[DURATION], *(row[f] for f in fields))


def attach_spread(rows: list[dict], fields) -> list[dict]:
    """The rows without the ensemble members (perturbation 0), each with ``spread``:
    key -> [min, max] over the run and its ensemble (None without an ensemble), and
    ``ensemble_statuses``. ``fields``: the factor fields."""
    members = {}
    for row in rows:
        members.setdefault(_point_key(row, fields), []).append(row)
    out = []
    for row in rows:
        if row.get(PERTURBATION, 0.0) != 0.0:
            continue
        group = members[_point_key(row, fields)]
        row = dict(row)
        if len(group) > 1:
            spread = {}
            for key in SPREAD_KEYS:
                values = [r.get(key) for r in group if r.get(key) is not None]
                spread[key] = [min(values), max(values)] if values else None
            row["spread"] = spread
            row["ensemble_statuses"] = [r["status"] for r in group]
        else:
            row["spread"], row["ensemble_statuses"] = None, [row["status"]]
        out.append(row)
    return out


def worst(row: dict, key: str):
    """The value a target judges: the worst over the ensemble when there is one."""
    spread = row.get("spread")
    if spread is not None and spread.get(key) is not None:
        return spread[key][1]
    return row.get(key)


def misses(row: dict, target) -> list[str]:
    """Why ``row`` misses ``target`` ([] when it meets it): failed, or each value over."""
    if any(status in FAILED for status in row.get("ensemble_statuses", [row["status"]])):
        return [f"failed ({row['status']})" if row["status"] in FAILED else "an ensemble run failed"]
    if row["status"] != "ok":
        return [row["status"]]
    out = []
    for key, limit, _ in target:
        value = worst(row, key)
        if value is None or not math.isfinite(value):
            out.append(f"{ABBREVIATION[key]} n/a")
        elif value > limit:
            out.append(f"{ABBREVIATION[key]} {value:.3g}")
    return out


def point_name(row: dict, factors) -> str:
    """The factors off their centre (display units), or "nominal point"."""
    return ", ".join(f"{f.label or f.field} = {row[f.field] * f.display_scale:g}"
                     for f in factors if row[f.field] != f.centre) or "nominal point"


def evaluate(rows: list[dict], factors, schemes, centre_reference: str,
             reference_targets=()) -> dict:
    """Every target at every point: {"points", "nominal", "rest", "met"} (module docstring).

    ``rows``: :func:`attach_spread`'s. ``reference_targets``: (name, "rest" | "point") pairs
    of the other references (``StudyPlan.reference_targets``; absent: "rest"). Each entry:
    point, reference, duration, the target's text, per scheme the misses ([] = met), the
    schemes that meet it, met.
    """
    def entry(point_rows, target, kind):
        by_scheme = {row[SCHEME]: row for row in point_rows}
        per_scheme = {s: (misses(by_scheme[s], target) if s in by_scheme else ["not run"])
                      for s in schemes}
        meeting = [s for s in schemes if not per_scheme[s]]
        first = point_rows[0]
        return {"kind": kind, "point": point_name(first, factors),
                "reference": first.get(REFERENCE), "duration_s": first[DURATION],
                "target": "; ".join(text for _, _, text in target)
                + ("; no failed run" if target else ""),
                "per_scheme": per_scheme, "meeting": meeting, "met": bool(meeting)}

    fields = [f.field for f in factors]
    groups = {}
    for row in rows:
        key = (row.get(REFERENCE, centre_reference), row[DURATION],
               *(row[f] for f in fields))
        groups.setdefault(key, []).append(row)
    points, nominal, rest = [], [], []
    for key, group in groups.items():
        at_centre = all(row_value == f.centre for row_value, f in zip(key[2:], factors))
        if key[0] == centre_reference:
            points.append(entry(group, POINT_TARGET, "point"))
            if at_centre:
                nominal.append(entry(group, NOMINAL_TARGET, "nominal"))
        elif at_centre:
            target = POINT_TARGET if dict(reference_targets).get(key[0]) == "point" \
                else REST_TARGET
            rest.append(entry(group, target, "rest"))
    order = lambda e: (e["duration_s"], e["point"])  # noqa: E731
    result = {"points": sorted(points, key=order), "nominal": sorted(nominal, key=order),
              "rest": sorted(rest, key=lambda e: (e["reference"], e["duration_s"]))}
    result["met"] = {kind: all(e["met"] for e in result[kind]) if result[kind] else None
                     for kind in ("points", "nominal", "rest")}
    return result


def summary_table(targets: dict) -> str:
    """The Markdown summary: each target, met or not, over how many points."""
    texts = {"points": ("at every point: at least one scheme with no failed run, peak <= 5 mm, "
                        "settled RMS <= 1 mm, chattering <= 150 N"),
             "nominal": "at the nominal point: peak <= 3 mm and settled RMS <= 0.5 mm",
             "rest": ("every other reference (hold, 120 s hold, braking drive): \\|e\\| <= 1 mm "
                      "after the transient (t >= 1 s); a fast move (the return): the point "
                      "target")}
    lines = ["| target | met | points met | points missed (no scheme meets it) |",
             "|---|---|---|---|"]
    for kind, text in texts.items():
        entries = targets[kind]
        missed = [f"{e['point']}{_where(e)}" for e in entries if not e["met"]]
        verdict = "n/a" if targets["met"][kind] is None else \
            ("yes" if targets["met"][kind] else "no")
        lines.append(f"| {text} | {verdict} | {len(entries) - len(missed)} of {len(entries)} | "
                     f"{'; '.join(missed) or '-'} |")
    return "\n".join(lines)


def _where(entry: dict) -> str:
    reference = f", {entry['reference']}" if entry["kind"] == "rest" else ""
    return f"{reference} ({entry['duration_s']:g} s)"


def matrix_table(entries: list[dict], schemes) -> str:
    """Per point (rows) and scheme (columns): "ok" or what misses the target."""
    if not entries:
        return "(no points)"
    lines = ["| point | " + " | ".join(schemes) + " | met by |",
             "|---|" + "---|" * (len(schemes) + 1)]
    for e in entries:
        cells = ["ok" if not e["per_scheme"][s] else ", ".join(e["per_scheme"][s])
                 for s in schemes]
        lines.append(f"| {e['point']}{_where(e)} | " + " | ".join(cells)
                     + f" | {len(e['meeting'])} |")
    return "\n".join(lines)


def spread_text(row: dict, key: str, format_value) -> str:
    """``value [min-max]`` for a run with an ensemble, else the value."""
    value = format_value(row.get(key))
    spread = (row.get("spread") or {}).get(key)
    return value if spread is None else f"{value} [{format_value(spread[0])}-{format_value(spread[1])}]"


__all__ = ["ABBREVIATION", "FAILED", "NOMINAL_TARGET", "POINT_TARGET", "REST_TARGET",
           "SPREAD_KEYS", "attach_spread", "evaluate", "matrix_table", "misses", "point_name",
           "spread_text",
           "summary_table", "worst"]
