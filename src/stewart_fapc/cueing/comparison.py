"""The cueing comparison through the closed loop: classical (default), classical (tuned),
MPC (no preview, held), MPC (no preview), MPC (preview), MPC (preview, tuned) on each drive
(:data:`ROWS`), and its markdown tables.

Each row's reference runs through the scenario's closed loop (default preset, the chosen
engine) for the drive's length; the metrics are the closed loop's ``metrics["cueing"]``
(sensed signals of the plant's true motion through the vestibular model,
:func:`stewart_fapc.cueing.vestibular.sensed_metrics`), the true strokes' use, the MPC
box's use of the true pose, the MPC's solve times and the tracking error.
"""

from __future__ import annotations

import copy

import numpy as np

from stewart_fapc.config import loader, schema
from stewart_fapc.cueing import drives, evaluation, mpc_tuning

ROWS = ("classical (default)", "classical (tuned)", "MPC (no preview, held)", "MPC (no preview)",
        "MPC (preview)", "MPC (preview, tuned)")
# "MPC (no preview, held)": the live mode, the present sample held over the horizon,
# default weights; "MPC (no preview)": its prediction and weights tuned on training drives
# that are not these drives (stewart_fapc.cueing.mpc_tuning.LIVE); "MPC (preview)": the default
# weights and box; "MPC (preview, tuned)": the weights tuned as the washout was and the box fitted
# to the tuned washout's stroke use on the drive (stewart_fapc.cueing.mpc_preview).


def reference_for(row: str, drive: str, tuned: schema.WashoutParams | None,
                  preview_mpc: schema.MpcParams | None = None) -> schema.WashoutReference:
    """The WashoutReference of a table row on a drive (:data:`ROWS`, :data:`drives.DRIVES`);
    ``preview_mpc``: the MPC parameters of "MPC (preview, tuned)" on this drive
    (:func:`stewart_fapc.cueing.mpc_preview.preview_params` with the drive's box factor)."""
    reference = schema.WashoutReference(vehicle=drives.drive_source(drive))
    if row == "MPC (preview, tuned)":
        if preview_mpc is None:
            raise ValueError("MPC (preview, tuned): needs its MPC parameters (preview_mpc)")
        reference.cueing = "mpc"
        reference.mpc = copy.deepcopy(preview_mpc)
    elif row == "classical (tuned)":
        if tuned is None:
            raise ValueError("classical (tuned): needs the tuned washout parameters")
        reference.washout = copy.deepcopy(tuned)
    elif row == "MPC (no preview)":
        reference.cueing = "mpc"
        reference.mpc = mpc_tuning.live_params()
    elif row.startswith("MPC") and row in ROWS:
        reference.cueing = "mpc"
        reference.mpc.preview = row == "MPC (preview)"
    elif row != "classical (default)":
        raise ValueError(f"row: unknown {row!r}; choose one of {list(ROWS)}")
    return reference


def run_row(row: str, drive: str, tuned=None, engine: str = "mujoco", duration: float | None = None,
            scenario: schema.Scenario | None = None, preview_mpc: schema.MpcParams | None = None) -> dict:
    """Simulate one row on one drive through the closed loop; its figures (JSON-safe)."""
    from stewart_fapc import simulate

    s = copy.deepcopy(scenario or loader.load_scenario())
    s.reference = reference_for(row, drive, tuned, preview_mpc)
    s.plant.engine = engine
    s.duration = float(duration if duration is not None else drives.drive(drive).end_time)
    result = simulate(s)
    cueing = result.metrics["cueing"]
    sensed = cueing["sensed"]
    out = {"row": row, "drive": drive, "engine": engine, "duration_s": s.duration,
           "sensed_rms_specific_force_m_s2": sensed["specific_force_m_s2"]["rms_error"],
           "sensed_rms_angular_rate_deg_s": sensed["angular_rate_deg_s"]["rms_error"],
           "sensed_rms_specific_force_total_m_s2": sensed["specific_force_m_s2"]["rms_error_total"],
           "sensed_rms_angular_rate_total_deg_s": sensed["angular_rate_deg_s"]["rms_error_total"],
           "correlation_specific_force": sensed["specific_force_m_s2"]["correlation"],
           "correlation_angular_rate": sensed["angular_rate_deg_s"]["correlation"],
           "false_cue_time_s": (sensed["specific_force_m_s2"]["false_cue_time_total_s"]
                                + sensed["angular_rate_deg_s"]["false_cue_time_total_s"]),
           "objective": sensed["objective"],
           "stroke_use": cueing["workspace_use"],
           "box_use": evaluation.box_use(result["platform_pose"] - result["platform_pose"][0],
                                         s.reference.mpc.workspace_box),
           "tracking_rms_mm": result.metrics["mean_rms_error_mm"],
           "tracking_peak_mm": result.metrics["max_peak_error_mm"],
           "mpc": cueing.get("mpc")}
    return out


def _fmt(value, digits=3):
    return "-" if value is None or (isinstance(value, float) and not np.isfinite(value)) else f"{value:.{digits}g}"


def markdown_table(rows: list[dict]) -> str:
    """The comparison table (one block per drive), from :func:`run_row` outputs."""
    lines = []
    for drive in dict.fromkeys(r["drive"] for r in rows):
        lines += [f"### {drive}", "",
                  "| cueing | sensed f RMS x / y / z (m/s²) | sensed ω RMS x / y / z (°/s) | "
                  "corr. f x / y | corr. ω z | false cues (s) | stroke use | box use | "
                  "solve median / p99 (ms) | tracking RMS / peak (mm) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r["drive"] == drive):
            f, w = r["sensed_rms_specific_force_m_s2"], r["sensed_rms_angular_rate_deg_s"]
            cf, cw = r["correlation_specific_force"], r["correlation_angular_rate"]
            mpc = r.get("mpc") or {}
            solve = (f"{_fmt(mpc.get('solve_time_median_ms'))} / {_fmt(mpc.get('solve_time_p99_ms'))}"
                     if mpc else "-")
            lines.append(
                f"| {r['row']} | {_fmt(f['x'])} / {_fmt(f['y'])} / {_fmt(f['z'])} | "
                f"{_fmt(w['x'])} / {_fmt(w['y'])} / {_fmt(w['z'])} | {_fmt(cf['x'], 2)} / {_fmt(cf['y'], 2)} | "
                f"{_fmt(cw['z'], 2)} | {_fmt(r['false_cue_time_s'])} | {_fmt(r['stroke_use'])} | "
                f"{_fmt(r['box_use'])} | {solve} | {_fmt(r['tracking_rms_mm'])} / {_fmt(r['tracking_peak_mm'])} |")
        lines.append("")
    return "\n".join(lines)


def _change(new, old):
    return (new - old) / old if old else float("nan")


def targets_markdown(rows: list[dict], preview: str = "MPC (preview)") -> str:
    """Issue 20's targets per drive, against the tuned classical washout: the change of the
    sensed-error RMS (specific force and angular rate, totals over the axes) with and without
    preview, and for the preview MPC (the row ``preview``) the stroke use, false-cue time and
    stroke violations."""
    lines = [f"### Targets (against the classical washout, tuned; with preview: {preview})", "",
             "Change of the sensed-error RMS (negative: lower). Targets: MPC with preview <= -30 % "
             "on both, equal or smaller stroke use, no stroke violation (stroke use < 1), fewer "
             "false cues; without preview <= -10 %.", "",
             "| drive | preview: f | preview: ω | no preview: f | no preview: ω | stroke use MPC / tuned | "
             "false cues MPC / tuned (s) | stroke use < 1 |",
             "|---|---|---|---|---|---|---|---|"]
    by = {(r["drive"], r["row"]): r for r in rows}
    for drive in dict.fromkeys(r["drive"] for r in rows):
        tuned, pre, nop = (by.get((drive, row)) for row in ("classical (tuned)", preview,
                                                            "MPC (no preview)"))
        if tuned is None or pre is None or nop is None:
            continue
        f_key, w_key = "sensed_rms_specific_force_total_m_s2", "sensed_rms_angular_rate_total_deg_s"
        cells = [f"{100 * _change(r[k], tuned[k]):+.1f} %" for r in (pre, nop) for k in (f_key, w_key)]
        lines.append(f"| {drive} | " + " | ".join(cells) +
                     f" | {pre['stroke_use']:.3f} / {tuned['stroke_use']:.3f} | "
                     f"{pre['false_cue_time_s']:.2f} / {tuned['false_cue_time_s']:.2f} | "
                     f"{'yes' if pre['stroke_use'] < 1 and nop['stroke_use'] < 1 else 'NO'} |")
    return "\n".join(lines) + "\n"


def _against_tuned_washout(rows: list[dict], first: str, second: str):
    """Per drive with all three rows: (drive, the tuned washout's row, ``first``'s,
    ``second``'s, the four cells: their sensed-error RMS changes f, ω against the washout)."""
    by = {(r["drive"], r["row"]): r for r in rows}
    f_key, w_key = "sensed_rms_specific_force_total_m_s2", "sensed_rms_angular_rate_total_deg_s"
    for drive in dict.fromkeys(r["drive"] for r in rows):
        base, one, two = (by.get((drive, row)) for row in ("classical (tuned)", first, second))
        if base is None or one is None or two is None:
            continue
        yield drive, base, one, two, [f"{100 * _change(r[k], base[k]):+.1f} %"
                                      for r in (one, two) for k in (f_key, w_key)]


def no_preview_markdown(rows: list[dict]) -> str:
    """Without preview, held prediction and default weights against the tuned prediction and
    weights (:mod:`stewart_fapc.cueing.mpc_tuning`): the change of the sensed-error RMS
    against the tuned classical washout, and the stroke use."""
    lines = ["### Without preview: held against tuned prediction", "",
             "Change of the sensed-error RMS against the classical washout (tuned); target <= -10 %.",
             "", "| drive | held: f | held: ω | tuned: f | tuned: ω | stroke use held / tuned / washout |",
             "|---|---|---|---|---|---|"]
    for drive, base, held, live, cells in _against_tuned_washout(
            rows, "MPC (no preview, held)", "MPC (no preview)"):
        lines.append(f"| {drive} | " + " | ".join(cells) + f" | {held['stroke_use']:.3f} / "
                     f"{live['stroke_use']:.3f} / {base['stroke_use']:.3f} |")
    return "\n".join(lines) + "\n"


def preview_markdown(rows: list[dict]) -> str:
    """With preview, the default weights and box against the tuned weights and fitted box
    (:mod:`stewart_fapc.cueing.mpc_preview`): the change of the sensed-error RMS against the
    tuned classical washout, the stroke use and the false-cue time."""
    lines = ["### With preview: default against tuned weights and fitted box", "",
             "Change of the sensed-error RMS against the classical washout (tuned); target <= -30 %.",
             "", "| drive | default: f | default: ω | tuned: f | tuned: ω | stroke use default / tuned / "
             "washout | false cues default / tuned / washout (s) |", "|---|---|---|---|---|---|---|"]
    for drive, base, default, tuned, cells in _against_tuned_washout(
            rows, "MPC (preview)", "MPC (preview, tuned)"):
        lines.append(f"| {drive} | " + " | ".join(cells) + f" | {default['stroke_use']:.3f} / "
                     f"{tuned['stroke_use']:.3f} / {base['stroke_use']:.3f} | {default['false_cue_time_s']:.2f} / "
                     f"{tuned['false_cue_time_s']:.2f} / {base['false_cue_time_s']:.2f} |")
    return "\n".join(lines) + "\n"
