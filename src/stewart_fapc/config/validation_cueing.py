"""Validation of the predictive cueing's configuration (schema.MpcParams, VestibularParams):
errors name the field (``reference.mpc.horizon`` ...)."""

from __future__ import annotations

import numpy as np

from stewart_fapc.config.checks import _array, _positive
from stewart_fapc.config.schema import ConfigError
from stewart_fapc.config.schema_cueing import STROKE_CONSTRAINTS, MpcParams, VestibularParams

MAX_STEPS = 400  # horizon / period: beyond this the QP is too big to solve at the cueing rate


def validate_vestibular(v: VestibularParams, prefix: str = "reference.vestibular") -> None:
    """Check the vestibular models' gains, time constants (s) and thresholds; raises ``ConfigError``
    naming the field.
    """
    for name in ("otolith_gain", "otolith_lead", "otolith_long", "otolith_short", "canal_long",
                 "canal_short", "canal_adaptation"):
        _positive(getattr(v, name), f"{prefix}.{name}")
    for name in ("specific_force_threshold", "angular_rate_threshold"):
        values = _array(getattr(v, name), (3,), f"{prefix}.{name}")
        if np.any(values <= 0):
            raise ConfigError(f"{prefix}.{name}: must be > 0 per axis, got {values.tolist()}")


def validate_mpc(m: MpcParams, prefix: str = "reference.mpc") -> None:
    """Check the MPC cueing settings (periods and horizon in s, limits, weights); raises
    ``ConfigError`` naming the field.
    """
    period = _positive(m.period, f"{prefix}.period")
    horizon = _positive(m.horizon, f"{prefix}.horizon")
    steps = horizon / period
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 2:
        raise ConfigError(f"{prefix}.horizon: must be a whole number (>= 2) of periods "
                          f"({period} s), got {horizon} s")
    if round(steps) > MAX_STEPS:
        raise ConfigError(f"{prefix}.horizon: at most {MAX_STEPS} periods, got {round(steps)}")
    output = _positive(m.output_period, f"{prefix}.output_period")
    ratio = period / output
    if output > period or abs(ratio - round(ratio)) > 1e-6:
        raise ConfigError(f"{prefix}.output_period: must divide the period {period} s, got {output} s")
    if not isinstance(m.preview, bool):
        raise ConfigError(f"{prefix}.preview: expected true or false, got {m.preview!r}")
    box = _array(m.workspace_box, (6,), f"{prefix}.workspace_box")
    if np.any(box <= 0):
        raise ConfigError(f"{prefix}.workspace_box: must be > 0 per DOF, got {box.tolist()}")
    for name in ("tilt_rate_limit", "tilt_angle_limit", "fallback_frequency"):
        _positive(getattr(m, name), f"{prefix}.{name}")
    _positive(m.terminal_weight, f"{prefix}.terminal_weight", allow_zero=True)
    _positive(m.prediction_decay, f"{prefix}.prediction_decay", allow_zero=True)
    for name, size in (("specific_force_weight", 3), ("angular_rate_weight", 3), ("pose_weight", 6),
                       ("rate_weight", 6), ("acceleration_weight", 6), ("input_weight", 6)):
        values = _array(getattr(m, name), (size,), f"{prefix}.{name}")
        if np.any(values < 0):
            raise ConfigError(f"{prefix}.{name}: must be >= 0, got {values.tolist()}")
    if np.all(np.asarray(m.input_weight, float) == 0):
        raise ConfigError(f"{prefix}.input_weight: at least one must be > 0 (a strictly convex QP)")
    if m.stroke_constraint not in STROKE_CONSTRAINTS:
        raise ConfigError(f"{prefix}.stroke_constraint: unknown value {m.stroke_constraint!r}; choose one "
                          f"of {list(STROKE_CONSTRAINTS)}")
    limit = _positive(m.stroke_use_limit, f"{prefix}.stroke_use_limit")
    if limit > 1.0:
        raise ConfigError(f"{prefix}.stroke_use_limit: must be in (0, 1], got {limit}")
