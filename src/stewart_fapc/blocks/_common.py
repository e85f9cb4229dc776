"""Helpers shared by the LeafSystems: checked inputs, contexts, initial strokes."""

from __future__ import annotations

import numpy as np

from stewart_fapc.laws._validate import per_actuator

NUM_ACTUATORS = 6


def finite_input(system, port, context, name: str | None = None) -> np.ndarray:
    """Evaluate a vector input port; ``RuntimeError`` naming the block, port, actuator and time
    if it is unconnected or non-finite (no silent NaN)."""
    name = name or port.get_name()
    if not port.HasValue(context):
        raise RuntimeError(f"{system.get_name()}: input port '{name}' is not connected")
    value = port.Eval(context)
    if not np.all(np.isfinite(value)):
        j = int(np.flatnonzero(~np.isfinite(value))[0])
        raise RuntimeError(f"{system.get_name()}: input '{name}' of actuator {j + 1} is not "
                           f"finite at t = {context.get_time():.6g} s: {value[j]}")
    return value


def check_finite_state(system, value, name: str, context) -> np.ndarray:
    """``RuntimeError`` if an updated state is non-finite (names block, state, actuator, time)."""
    value = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(value)):
        index = np.unravel_index(int(np.flatnonzero(~np.isfinite(value))[0]), value.shape)
        raise RuntimeError(f"{system.get_name()}: updated {name} of actuator {index[0] + 1} is "
                           f"not finite at t = {context.get_time():.6g} s")
    return value


def own_context(system, context):
    """``context`` if it is ``system``'s own context, else its subcontext in a root context."""
    try:
        system.ValidateContext(context)
        return context
    except (RuntimeError, ValueError):
        return system.GetMyMutableContextFromRoot(context)


def initial_stroke_vector(value, size: int = NUM_ACTUATORS) -> np.ndarray:
    """The initial measured stroke x_m(0) as (size,), m (None: zeros)."""
    if value is None:
        return np.zeros(size)
    return per_actuator(value, size, "initial measured stroke")
