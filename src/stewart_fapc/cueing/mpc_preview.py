"""The MPC with preview tuned as the classical washout was, inside the washout's stroke use.

Two steps, both on the comparison's drives (the tuned washout was tuned on them too):

- **Weights** (:func:`tune`): the same optimiser, budget and objective as the tuned washout
  (:mod:`stewart_fapc.cueing.washout_tuning`: seeded TPE, trial 0 the defaults, the open-loop
  sensed-error objective summed over the drives plus ``BOX_PENALTY`` x (box use - 1)), plus
  the mirror of the washout's penalty for leaving the MPC's box: ``BOX_PENALTY`` x (stroke use
  / the tuned washout's stroke use on that drive - 1) where the MPC uses more stroke
  (issue 20: "equal or smaller peak workspace use"). Search (:func:`suggest`, as
  :func:`stewart_fapc.cueing.mpc_tuning.suggest` without the prediction decay): scales of the
  pose and rate weights (log, 0.1-10), the terminal weight (log, 10-2000), the angular-rate
  weight scale (log, 0.3-3). The result ships as :data:`PREVIEW`
  (``benchmarks/mpc_preview_tuning.py`` reproduces it).
- **Workspace** (:func:`fit_box_scale`): the largest common factor c in [0, 1] on the MPC's
  workspace box (so on its tilt angle limit too) for which the MPC's poses on a drive use no
  more stroke than the tuned washout's poses on it (both open loop: the poses the closed loop
  is asked to follow). Bisection, as :func:`stewart_fapc.cueing.workspace.largest_fitting_scale`
  fits a washout into the strokes; the factor returned has been run and fits (or is 0, no
  motion, when no factor tried fits). The limit is the washout's, per drive: a constraint on the MPC, not a
  fit of its cues. A smaller box is assumed never to need more stroke (checked only at the
  factors tried).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

from stewart_fapc.config import schema
from stewart_fapc.cueing import algorithms, mpc_tuning, washout_tuning
from stewart_fapc.cueing.vehicle import VehicleMotion
from stewart_fapc.cueing.workspace import pose_stroke_use

# The shipped result of ``benchmarks/mpc_preview_tuning.py`` (trial values of :func:`suggest`).
# 20 seeded TPE trials (seed 0, the washout's budget) on the four drives: objective
# 34.252 against 58.558 for the default weights, both with the stroke
# penalty (docs/benchmarks/mpc_preview_tuning.json).
PREVIEW = {"pose": 8.085169769296702, "rate": 0.2962940632894206, "terminal": 1008.6450914765196,
           "omega": 0.3958298001425412}
BOX_PENALTY = washout_tuning.BOX_PENALTY


def suggest(trial, base: schema.MpcParams) -> schema.MpcParams:
    """MPC parameters (preview) for an Optuna ``trial`` (module docstring)."""
    p = copy.deepcopy(base)
    p.preview = True
    return mpc_tuning.suggest_weights(trial, base, p)


def preview_params(values: dict | None = None, box_scale: float = 1.0,
                   base: schema.MpcParams | None = None) -> schema.MpcParams:
    """The preview MPC parameters of trial ``values`` (default :data:`PREVIEW`) on ``base``
    (default ``MpcParams()``), its workspace box (m, rad) times ``box_scale`` (-, in (0, 1])."""
    import optuna

    if not 0.0 < float(box_scale) <= 1.0:
        raise ValueError(f"box_scale: must be in (0, 1], got {box_scale}")
    p = suggest(optuna.trial.FixedTrial(dict(values or PREVIEW)), base or schema.MpcParams())
    p.workspace_box = [float(box_scale) * b for b in p.workspace_box]
    return p


def washout_stroke_use(washout: schema.WashoutParams, drives: dict[str, VehicleMotion],
                       geometry: schema.Geometry) -> dict[str, float]:
    """Per drive, the stroke use (-) of the poses of the classical ``washout`` (with the MPC's
    tilt limits, :func:`washout_tuning.with_mpc_limits`), open loop: the MPC's limits."""
    reference = washout_tuning.with_mpc_limits(schema.WashoutReference())
    reference.washout = copy.deepcopy(washout)
    out = {}
    for name, vehicle in drives.items():
        poses = algorithms.cueing_response(reference, vehicle, vehicle.end_time, geometry).pose_offset
        out[name] = pose_stroke_use(poses, geometry)
    return out


def _mpc_stroke_use(params: schema.MpcParams, vehicle: VehicleMotion, geometry: schema.Geometry) -> float:
    reference = schema.WashoutReference(cueing="mpc", mpc=params)
    poses = algorithms.cueing_response(reference, vehicle, vehicle.end_time, geometry).pose_offset
    return pose_stroke_use(poses, geometry)


def fit_box_scale(params: schema.MpcParams, vehicle: VehicleMotion, geometry: schema.Geometry,
                  stroke_limit: float, tolerance: float = 0.01) -> tuple[float, float]:
    """(c, its stroke use): the largest box factor c in [0, 1] (to ``tolerance``) whose MPC
    poses on ``vehicle`` use at most ``stroke_limit`` (-) of the stroke (module docstring)."""
    if not 0.0 < float(stroke_limit) <= 1.0:
        raise ValueError(f"stroke_limit: must be in (0, 1], got {stroke_limit}")
    if not 0.0 < float(tolerance) < 1.0:
        raise ValueError(f"tolerance: must be in (0, 1), got {tolerance}")

    def use(scale):
        p = copy.deepcopy(params)
        p.workspace_box = [scale * b for b in params.workspace_box]
        return _mpc_stroke_use(p, vehicle, geometry)

    full = use(1.0)
    if full <= stroke_limit:
        return 1.0, full
    low, low_use, high = 0.0, 0.0, 1.0
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        used = use(middle)
        if used <= stroke_limit:
            low, low_use = middle, used
        else:
            high = middle
    return low, low_use


def objective(params: schema.MpcParams, drives: dict[str, VehicleMotion], geometry: schema.Geometry,
              stroke_limits: dict[str, float]) -> tuple[float, dict]:
    """(penalised objective, per-drive open-loop metrics) of the MPC ``params`` (module
    docstring): the washout's objective plus the stroke penalty against ``stroke_limits``."""
    reference = schema.WashoutReference(cueing="mpc", mpc=params)
    total, per_drive = washout_tuning.objective(reference, drives, geometry)
    for name, metrics in per_drive.items():
        total += BOX_PENALTY * max(0.0, metrics["stroke_use"] / stroke_limits[name] - 1.0)
    return total, per_drive


@dataclass
class PreviewTuning:
    """The tuned preview weights' trial values, their objective and that of the defaults."""

    values: dict
    value: float
    default_value: float
    trials: int


def tune(trials: int, drives: dict[str, VehicleMotion], geometry: schema.Geometry,
         stroke_limits: dict[str, float], seed: int = 0,
         base: schema.MpcParams | None = None) -> PreviewTuning:
    """Seeded TPE over :func:`suggest` on ``base`` (default ``MpcParams()``; trial 0 its
    weights) on :func:`objective`."""
    import optuna

    if int(trials) < 1:
        raise ValueError(f"trials: must be >= 1, got {trials}")
    missing = set(drives) - set(stroke_limits)
    if missing:
        raise ValueError(f"stroke_limits: no limit for the drives {sorted(missing)}")
    base = base or schema.MpcParams()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial({"pose": 1.0, "rate": 1.0, "terminal": base.terminal_weight, "omega": 1.0})

    def run(trial):
        value, _ = objective(suggest(trial, base), drives, geometry, stroke_limits)
        return value if math.isfinite(value) else 1e9

    study.optimize(run, n_trials=int(trials))
    return PreviewTuning(dict(study.best_params), float(study.best_value), float(study.trials[0].value),
                         len(study.trials))


def box_scales(values: dict, drives: dict[str, VehicleMotion], geometry: schema.Geometry,
               stroke_limits: dict[str, float], tolerance: float = 0.01,
               base: schema.MpcParams | None = None) -> dict[str, dict]:
    """Per drive, :func:`fit_box_scale` of the preview MPC of ``values`` (on ``base``): its
    factor, stroke use and the limit (JSON-safe)."""
    params = preview_params(values, base=base)
    out = {}
    for name, vehicle in drives.items():
        scale, use = fit_box_scale(params, vehicle, geometry, stroke_limits[name], tolerance)
        out[name] = {"box_scale": scale, "stroke_use": use, "stroke_limit": float(stroke_limits[name])}
    return out

