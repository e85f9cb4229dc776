"""The MPC without preview (live use), its prediction and weights tuned on training drives
that are not the comparison's drives.

Without preview the MPC knows only the vehicle's present sample. Held constant over the
3 s horizon (the issue's definition), a present acceleration or yaw rate is predicted to
last: the MPC then plans for a sustained cue that would leave the workspace (a slalom's
yaw rate held for 3 s turns the cabin by 0.6 rad, ten times the box) and gives up cues it
could have rendered. Two principled changes, tuned with the project's optimiser:

- the prediction decays to rest, u(t + tau) = u(t) exp(-tau / T_d)
  (``MpcParams.prediction_decay`` = T_d, :func:`stewart_fapc.cueing.mpc.held_prediction`);
- the weights that price the motion (pose, rate, terminal return to neutral) and the
  angular-rate channel against the specific force are scaled.

Search (:func:`suggest`): T_d (log, 0.2-20 s; 20 s is nearly held), scales of the pose and
rate weights (log, 0.1-10), the terminal weight (log, 10-2000) and the angular-rate weight
scale (log, 0.3-3). Objective: :func:`stewart_fapc.cueing.washout_tuning.objective` (the
open-loop sensed-error objective plus the box penalty) summed over :func:`training_drives`:
a city stop-and-go generated with another seed (:data:`TRAINING_SEED`, three cycles) and a
lateral weave (:func:`weave`: 2 m/s^2, 3.6 s period, at 12 m/s). Neither is one of the four
evaluation drives (braking, lane change, slalom, the shipped city drive, seed 2026), whose
cells are never used to tune. Seeded TPE, trial 0 the defaults (held prediction). The
result ships as :data:`LIVE` (``benchmarks/mpc_live_tuning.py`` reproduces it).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from stewart_fapc.config import schema
from stewart_fapc.cueing import drives, washout_tuning
from stewart_fapc.cueing.vehicle import VehicleMotion

TRAINING_SEED = 7
TRAINING_CYCLES = 3
# The shipped result of ``benchmarks/mpc_live_tuning.py`` (trial values of :func:`suggest`).
# 24 seeded TPE trials (seed 0), re-run with the whitened programs (cueing.mpc_programs):
# training objective 17.714 against 19.125 for the defaults with the held prediction
# (docs/benchmarks/mpc_live_tuning.json). The earlier run with the unwhitened programs gave
# decay 1.115 s, pose 0.608, rate 0.205, terminal 21.04, omega 2.225 (objective 17.986).
LIVE = {"decay": 0.6694635539118384, "pose": 0.4658486556483156, "rate": 0.15299340714534757,
        "terminal": 20.76431927099264, "omega": 2.7125587241233964}


def weave(gravity: float = 9.81, amplitude: float = 2.0, period: float = 3.6, speed: float = 12.0,
          periods: int = 3) -> VehicleMotion:
    """A lateral weave: a_y = amplitude sin(2 pi (t - 1) / period) for ``periods`` periods
    from t = 1 s, 2 s at rest after; constant speed, so omega_z = a_y / speed."""
    t = np.arange(0.0, 1.0 + periods * period + 2.0 + 1e-9, 0.01)
    active = (t > 1.0) & (t < 1.0 + periods * period)
    a_y = np.where(active, amplitude * np.sin(2 * math.pi * (t - 1.0) / period), 0.0)
    f = np.zeros((len(t), 3))
    f[:, 1], f[:, 2] = a_y, gravity
    w = np.zeros_like(f)
    w[:, 2] = a_y / speed
    return VehicleMotion(t, f, w, "weave")


def training_drives() -> dict[str, VehicleMotion]:
    """The training drives (module docstring), none of them an evaluation drive."""
    return {f"city-seed-{TRAINING_SEED}": drives.city_stop_and_go(seed=TRAINING_SEED,
                                                                   cycles=TRAINING_CYCLES),
            "weave": weave()}


def suggest(trial, base: schema.MpcParams) -> schema.MpcParams:
    """MPC parameters (no preview) for an Optuna ``trial`` (module docstring)."""
    p = copy.deepcopy(base)
    p.preview = False
    p.prediction_decay = trial.suggest_float("decay", 0.2, 20.0, log=True)
    return suggest_weights(trial, base, p)


def suggest_weights(trial, base: schema.MpcParams, p: schema.MpcParams) -> schema.MpcParams:
    """``p`` with the weights of an Optuna ``trial``: factors (log-uniform) on ``base``'s pose,
    rate and angular-rate weights and the terminal weight (module docstring); the search
    space the no-preview and the preview tunings (``mpc_preview``) share."""
    pose, rate = trial.suggest_float("pose", 0.1, 10.0, log=True), trial.suggest_float("rate", 0.1, 10.0, log=True)
    p.pose_weight = [pose * w for w in base.pose_weight]
    p.rate_weight = [rate * w for w in base.rate_weight]
    p.terminal_weight = trial.suggest_float("terminal", 10.0, 2000.0, log=True)
    omega = trial.suggest_float("omega", 0.3, 3.0, log=True)
    p.angular_rate_weight = [omega * w for w in base.angular_rate_weight]
    return p


@dataclass
class LiveTuning:
    """The tuned no-preview parameters' trial values, objective, the defaults' objective."""

    values: dict
    value: float
    default_value: float
    trials: int

    def params(self, base: schema.MpcParams | None = None) -> schema.MpcParams:
        """The MPC parameters of this tuning: ``base`` (default ``MpcParams()``) with the
        tuned prediction decay (s) and weight scales applied, as :func:`suggest` maps them."""
        import optuna

        return suggest(optuna.trial.FixedTrial(self.values), base or schema.MpcParams())


def live_params(base: schema.MpcParams | None = None) -> schema.MpcParams:
    """The tuned no-preview MPC parameters (:data:`LIVE`) on ``base`` (default MpcParams)."""
    return LiveTuning(dict(LIVE), math.nan, math.nan, 0).params(base)


def tune(trials: int, seed: int = 0, train: dict[str, VehicleMotion] | None = None,
         geometry: schema.Geometry | None = None) -> LiveTuning:
    """Seeded TPE over :func:`suggest` on ``train`` (default :func:`training_drives`)."""
    import optuna

    from stewart_fapc.config import loader

    if int(trials) < 1:
        raise ValueError(f"trials: must be >= 1, got {trials}")
    geometry = geometry or loader.load_scenario().geometry
    train = train or training_drives()
    base = schema.WashoutReference(cueing="mpc")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial({"decay": 20.0, "pose": 1.0, "rate": 1.0, "terminal": base.mpc.terminal_weight,
                         "omega": 1.0})

    def run(trial):
        candidate = copy.deepcopy(base)
        candidate.mpc = suggest(trial, base.mpc)
        value, _ = washout_tuning.objective(candidate, train, geometry)
        return value if math.isfinite(value) else 1e9

    study.optimize(run, n_trials=int(trials))
    return LiveTuning(dict(study.best_params), float(study.best_value), float(study.trials[0].value),
                      len(study.trials))
