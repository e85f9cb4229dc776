"""The compiled per-tick parts of the diagram-free twin (:mod:`stewart_fapc.loop.twin`).

:func:`linear_period` advances MuJoCo over one control period under the held valve
command, as :meth:`~stewart_fapc.platform.mujoco_engine.MujocoPlatform._advance` does for
Eq. 5 (``ctrl = U_A``, ``mj_step`` n - 1 times, the stroke rates recorded, one more
``mj_step``), and writes the tick's stroke, stroke rate and stroke acceleration
((v_n - v_{n-1}) / dt) into the twin's log row; :func:`servo_outputs` writes them after
the servo valve's compiled period
(:class:`~stewart_fapc.platform.mujoco_servo.MujocoServoPeriod`). ``mj_step`` is the C
function the Python binding calls (:data:`~stewart_fapc.platform.mujoco_servo.mj_step`,
a Numba external function), so the numbers are the diagram's bit for bit; every other
operation is one IEEE operation per element, as in the engine's numpy code.

:func:`sensor_sample` is :meth:`~stewart_fapc.loop.sensors.StrokeSensor.measure` on the
tick's precomputed noise row (``x + n_k``, then ``step * rint(x / step)``, numpy's
``round`` to 0 decimals) and :func:`dac` is
:meth:`~stewart_fapc.loop.sensors.ValveDriver.convert` (``quantise(u / K_sv)``, the
gain a product by the stored 1 / K_sv, as Drake's ``Gain``).

Where ``mj_step`` is not reachable from compiled code (no MuJoCo library next to the
``mujoco`` package), :data:`COMPILED` is False and :func:`linear_period_python` runs the
same steps through the binding.
"""

from __future__ import annotations

import mujoco
import numpy as np

from stewart_fapc.platform.actuators.servo_valve_kernel import compiled
from stewart_fapc.platform.mujoco_servo import mj_step

COMPILED = mj_step is not None


def _linear_period(model, data, steps, command, qpos, qvel, ctrl, slide_q, slide_v, dt, row,
                   stroke_at, rate_at, acceleration_at):
    """``steps`` MuJoCo steps under ``command`` (V); the tick's outputs into ``row``."""
    n = command.shape[0]
    for i in range(n):
        ctrl[i] = command[i]
    for _ in range(steps - 1):
        mj_step(model, data)
    rate_before = np.empty(n)
    for i in range(n):
        rate_before[i] = qvel[slide_v[i]]
    mj_step(model, data)
    for i in range(n):
        row[stroke_at + i] = qpos[slide_q[i]]
        rate = qvel[slide_v[i]]
        row[rate_at + i] = rate
        row[acceleration_at + i] = (rate - rate_before[i]) / dt


_LINEAR = compiled(_linear_period) if COMPILED else None


def linear_period(platform, command, row, stroke_at, rate_at, acceleration_at) -> None:
    """One period of the Eq.-5 MuJoCo plant under ``command`` (6, V) from the MjData's state;
    stroke, rate and acceleration into ``row`` at the given offsets."""
    data = platform.data
    slide_q, slide_v = platform.slide_addresses
    _LINEAR(platform.model._address, data._address, platform.steps_per_period, command,
            data.qpos, data.qvel, data.ctrl, slide_q, slide_v, platform.time_step, row,
            stroke_at, rate_at, acceleration_at)


def linear_period_python(platform, command, row, stroke_at, rate_at, acceleration_at) -> None:
    """:func:`linear_period` through the Python binding (where ``mj_step`` is not compiled)."""
    model, data = platform.model, platform.data
    slide_q, slide_v = platform.slide_addresses
    data.ctrl[:] = command
    if platform.steps_per_period > 1:
        mujoco.mj_step(model, data, platform.steps_per_period - 1)
    rate_before = data.qvel[slide_v]
    mujoco.mj_step(model, data, 1)
    write_outputs(data.qpos, data.qvel, slide_q, slide_v, rate_before, platform.time_step, row,
                  stroke_at, rate_at, acceleration_at)


@compiled
def write_outputs(qpos, qvel, slide_q, slide_v, rate_before, dt, row, stroke_at, rate_at,
                  acceleration_at):
    """Stroke, rate and (rate - rate_before) / dt of the six slides into ``row``."""
    for i in range(slide_q.shape[0]):
        row[stroke_at + i] = qpos[slide_q[i]]
        rate = qvel[slide_v[i]]
        row[rate_at + i] = rate
        row[acceleration_at + i] = (rate - rate_before[i]) / dt


@compiled
def sensor_sample(stroke, noise, resolution, out):
    """``quantise(stroke + noise, resolution)`` (StrokeSensor.measure) into ``out``."""
    for i in range(stroke.shape[0]):
        x = stroke[i] + noise[i]
        out[i] = x if resolution <= 0.0 else resolution * np.rint(x / resolution)


@compiled
def dac(force, gain, resolution, out):
    """``quantise(gain * force, resolution)`` (ValveDriver.convert; Gain: resolution 0)."""
    for i in range(force.shape[0]):
        x = gain * force[i]
        out[i] = x if resolution <= 0.0 else resolution * np.rint(x / resolution)


__all__ = ["COMPILED", "dac", "linear_period", "linear_period_python", "sensor_sample",
           "write_outputs"]
