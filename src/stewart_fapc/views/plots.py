"""Figures of closed-loop runs (matplotlib, Agg): the paper's Figs. 11-28 analogues.

Every function takes :class:`stewart_fapc.loop.results.SimulationResult` objects
and returns a matplotlib Figure; :func:`save_figure` writes a PNG atomically.
"""

from __future__ import annotations

import io
import weakref
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stewart_fapc.files import atomic_write_bytes
from stewart_fapc.loop.results import SimulationResult

LEG_LABELS = [f"actuator {j + 1}" for j in range(6)]
POSE_LABELS = ["surge u (mm)", "sway v (mm)", "heave w (mm)", "roll α (deg)", "pitch β (deg)",
               "yaw γ (deg)"]
# The titles' height in axes coordinates: matplotlib's default (1.0, then axes.titlepad above),
# given explicitly, so that no draw re-measures the axes' y tick labels to lift a title over
# an offset text (which no title here reaches: they are centred, the offset text is left).
TITLE_Y = 1.0


# Figures placed by fixed_layout: saved as they are (one draw), not cropped to a tight bbox.
_FIXED = weakref.WeakSet()


def save_figure(figure, path) -> Path:
    """Write ``figure`` as a PNG (110 dpi) atomically to ``path``, close it, and return the path.

    A figure laid out by :func:`fixed_layout` is drawn once, as it is; any other is cropped
    to its tight bounding box (``bbox_inches="tight"``: matplotlib draws it twice). zlib level
    1: the same pixels (PNG is lossless), encoded in about half the time of the default 6,
    in files about 7 % larger."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110, pil_kwargs={"compress_level": 1},
                   bbox_inches=None if figure in _FIXED else "tight")
    plt.close(figure)
    return atomic_write_bytes(Path(path), buffer.getvalue())


def fixed_layout(figure, left=0.95, right=0.2, top=0.35, bottom=0.55, hspace=0.55, wspace=0.0):
    """Place ``figure``'s grid of axes at fixed margins and gaps (inches), and save it without
    a tight bbox (:func:`save_figure`): no layout pass at draw time (``tight_layout`` and
    ``bbox_inches="tight"`` each measure every text of the figure once more).

    ``left``: room for the y tick labels (up to 6 characters at 10 pt) and the y label;
    ``top``: for a title; ``bottom``: for the x tick labels and the x label; ``hspace`` and
    ``wspace``: between rows (a title and tick labels) and columns. Returns the figure."""
    width, height = figure.get_size_inches()
    rows, columns = figure.axes[0].get_subplotspec().get_gridspec().get_geometry()
    axes_height = (height - top - bottom - (rows - 1) * hspace) / rows
    axes_width = (width - left - right - (columns - 1) * wspace) / columns
    figure.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                           top=1 - top / height, hspace=hspace / axes_height,
                           wspace=wspace / axes_width)
    _FIXED.add(figure)
    return figure


def label(result: SimulationResult) -> str:
    """A run's legend label: its controller and compensator."""
    s = result.scenario
    if s.controller == "conventional-smc":
        return "conventional SMC"
    if s.controller in ("adrc", "arc"):
        return s.controller.upper()
    return f"observer SMC + {s.compensator}" if s.compensator != "none" else "observer SMC"


def _per_actuator(ax, t, values, scale=1.0, title="", ylabel="", legend=True):
    for j in range(values.shape[1]):
        ax.plot(t, scale * values[:, j], lw=0.9, label=LEG_LABELS[j])
    ax.set_title(title, fontsize=10, y=TITLE_Y)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=7, ncol=3, loc="upper right")


def reference_figure(result: SimulationResult):
    """Figs. 11-12 analogue: the platform motion cue and the actuator references."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    pose = result["desired_pose"]
    t = result.times("desired_pose")
    home = pose[0]
    for k in range(6):
        scale = 1e3 if k < 3 else 180 / np.pi
        axes[0].plot(t, scale * (pose[:, k] - home[k]), lw=0.9, label=POSE_LABELS[k])
    axes[0].set_title("reference motion cue (displacement from home)", fontsize=10,
                      y=TITLE_Y)
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].grid(alpha=0.3)
    _per_actuator(axes[1], result.times("desired_stroke"), result["desired_stroke"], 1e3,
                  "actuator references x_d (stroke from mid-stroke)", "mm")
    axes[1].set_xlabel("time (s)")
    return fixed_layout(fig)


def error_figure(result: SimulationResult, title: str | None = None):
    """Position and velocity tracking errors per actuator (Figs. 13-16, 19, 22, 26)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    name = title or label(result)
    _per_actuator(axes[0], result.times("tracking_error"), result["tracking_error"], 1e3,
                  f"{name}: position error e = x - x_d", "mm")
    _per_actuator(axes[1], result.times("rate_error"), result["rate_error"], 1e3,
                  f"{name}: velocity error", "mm/s", legend=False)
    axes[1].set_xlabel("time (s)")
    return fixed_layout(fig)


def estimate_error_figure(result: SimulationResult):
    """Figs. 17-18 / 24 analogue: observer estimation errors x~1 = x^1 - x, x~2 = x^2 - x'."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    eps_o = result.scenario.control.observer.eps_o
    t = result.times("stroke_estimate_error")
    _per_actuator(axes[0], t, result["stroke_estimate_error"], 1e3,
                  f"{label(result)}: estimated position error x~1", "mm")
    for sign in (-1, 1):
        axes[0].axhline(sign * eps_o * 1e3, color="k", ls="--", lw=0.7)
    _per_actuator(axes[1], t, result["rate_estimate_error"], 1e3,
                  "estimated velocity error x~2", "mm/s", legend=False)
    axes[1].set_xlabel("time (s)")
    return fixed_layout(fig)


def perturbation_figure(result: SimulationResult):
    """Figs. 20 / 25 analogue: the compensated perturbation Psi_hat per actuator."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    _per_actuator(ax, result.times("perturbation_estimate"), result["perturbation_estimate"], 1.0,
                  f"{label(result)}: compensated perturbation Ψ^", "N")
    ax.set_xlabel("time (s)")
    return fixed_layout(fig)


def perturbation_comparison_figure(results: list[SimulationResult], actuator: int = 0):
    """Fig. 21 analogue: Psi_hat against the actual Psi on one actuator."""
    fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.8 * len(results)), sharex=True,
                             squeeze=False)
    for ax, result in zip(axes[:, 0], results):
        t = result.times("actual_perturbation")
        ax.plot(t, result["actual_perturbation"][:, actuator], "k", lw=1.0, label="actual Ψ")
        ax.plot(result.times("perturbation_estimate"),
                result["perturbation_estimate"][:, actuator], "r", lw=0.9, label="estimate Ψ^")
        ax.set_title(f"{label(result)}: actuator {actuator + 1}", fontsize=10, y=TITLE_Y)
        ax.set_ylabel("N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    return fixed_layout(fig)


def control_figure(results: list[SimulationResult], actuator: int = 0):
    """Fig. 28 analogue: the control input of one actuator for several controllers."""
    fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.6 * len(results)), sharex=True,
                             squeeze=False)
    for ax, result in zip(axes[:, 0], results):
        ax.plot(result.times("control_force"), 1e-3 * result["control_force"][:, actuator], lw=0.8)
        ax.set_title(f"{label(result)}: control force u, actuator {actuator + 1}", fontsize=10,
                     y=TITLE_Y)
        ax.set_ylabel("kN")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    return fixed_layout(fig)


def ablation_figure(rows: list[dict]):
    """Bar charts of the ablation table: settled RMS error and chattering per variant."""
    names = [f"{r['controller']}\n{r['compensator']}\n({r['preset']})" for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.5))
    for ax, key, unit in zip(axes, ("max_peak_error_mm", "mean_settled_rms_error_mm", "mean_chattering_N"),
                             ("mm", "mm", "N")):
        values = np.array([np.nan if r.get(key) is None else r[key] for r in rows], float)
        ax.bar(range(len(rows)), np.nan_to_num(values), color="tab:blue")
        ax.set_xticks(range(len(rows)), names, fontsize=6, rotation=90)
        ax.set_title(key + (" (n/a: run shorter than 1 s)" if np.all(np.isnan(values)) else ""),
                     fontsize=9, y=TITLE_Y)
        ax.set_ylabel(unit)
        if np.all(np.isfinite(values)) and np.all(values > 0):
            ax.set_yscale("log")  # the variants span decades
        ax.grid(alpha=0.3, axis="y")
    # bottom: the rotated three-line variant names at 6 pt; left, wspace: log tick labels (2×10³).
    return fixed_layout(fig, left=0.95, right=0.15, top=0.3, bottom=0.95, wspace=1.05)
