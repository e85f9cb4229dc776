"""The compiled per-tick parts of the diagram-free twin (:mod:`stewart_fapc.loop.twin`).

:func:`linear_period` advances MuJoCo over one control period under the held valve
command, as ``MujocoPlatform._advance`` does for
Eq. 5 (``ctrl = U_A``, ``mj_step`` n - 1 times, the stroke rates recorded, one more
``mj_step``), and writes the tick's stroke, stroke rate and stroke acceleration
((v_n - v_{n-1}) / dt) into the twin's log row; :func:`write_outputs` writes them after
the servo valve's compiled period
(:class:`~stewart_fapc.platform.mujoco_servo.MujocoServoPeriod`). ``mj_step`` is the C
function the Python binding calls (``platform.mujoco_servo.mj_step``,
a Numba external function), so the numbers are the diagram's bit for bit; every other
operation is one IEEE operation per element, as in the engine's numpy code.

:func:`sensor_sample` is :meth:`~stewart_fapc.loop.sensors.StrokeSensor.measure` on the
tick's precomputed noise row (``x + n_k``, then ``step * rint(x / step)``, numpy's
``round`` to 0 decimals) and :func:`dac` is
:meth:`~stewart_fapc.loop.sensors.ValveDriver.convert` (``quantise(u / K_sv)``, the
gain a product by the stored 1 / K_sv, as Drake's ``Gain``).

Where ``mj_step`` is not reachable from compiled code (no MuJoCo library next to the
``mujoco`` package), ``COMPILED`` is False and :func:`linear_period_python` runs the
same steps through the binding.
"""

from __future__ import annotations

import mujoco
import numpy as np

from stewart_fapc.loop.simulation import SimulationError
from stewart_fapc.platform.actuators.servo_valve_kernel import compiled
from stewart_fapc.platform.kinematics import NUM_LEGS
from stewart_fapc.platform.mujoco_servo import mj_step

COMPILED = mj_step is not None


def _linear_steps(model, data, steps, command, ctrl, qvel, slide_v, rate_before):
    """``steps`` MuJoCo steps under ``command`` (V), the slides' rates before the last step
    into ``rate_before`` (``MujocoPlatform._advance``'s two ``mj_step`` calls)."""
    for i in range(command.shape[0]):
        ctrl[i] = command[i]
    for _ in range(steps - 1):
        mj_step(model, data)
    for i in range(slide_v.shape[0]):
        rate_before[i] = qvel[slide_v[i]]
    mj_step(model, data)


LINEAR_STEPS = compiled(_linear_steps) if COMPILED else None


def _linear_period(model, data, steps, command, qpos, qvel, ctrl, slide_q, slide_v, dt, row,
                   stroke_at, rate_at, acceleration_at):
    """``steps`` MuJoCo steps under ``command`` (V); the tick's outputs into ``row``."""
    rate_before = np.empty(command.shape[0])
    LINEAR_STEPS(model, data, steps, command, ctrl, qvel, slide_v, rate_before)
    write_outputs(qpos, qvel, slide_q, slide_v, rate_before, dt, row, stroke_at, rate_at,
                  acceleration_at)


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


@compiled
def pairwise_sum(a, start, n):
    """``np.add.reduce(a[start:start + n])`` of a contiguous float64 array, bit for bit: numpy's
    pairwise summation (``DOUBLE_pairwise_sum`` of numpy's ``loops_utils.h.src``: a plain
    loop below 8 elements, 8 accumulators up to 128, halves above) added to the reduction's
    identity 0.0 (tests/loop/test_twin_parts.py compares it with numpy's)."""
    return 0.0 + _pairwise(a, start, n)


@compiled
def _pairwise(a, start, n):
    if n < 8:
        total = 0.0
        for i in range(n):
            total += a[start + i]
        return total
    if n <= 128:
        r0, r1, r2, r3 = a[start], a[start + 1], a[start + 2], a[start + 3]
        r4, r5, r6, r7 = a[start + 4], a[start + 5], a[start + 6], a[start + 7]
        i = 8
        while i < n - n % 8:
            j = start + i
            r0 += a[j]
            r1 += a[j + 1]
            r2 += a[j + 2]
            r3 += a[j + 3]
            r4 += a[j + 4]
            r5 += a[j + 5]
            r6 += a[j + 6]
            r7 += a[j + 7]
            i += 8
        total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            total += a[start + i]
            i += 1
        return total
    half = n // 2
    half -= half % 8
    return _pairwise(a, start, half) + _pairwise(a, start + half, n - half)


def run_python(scenario, h, ticks, reference, kernel, platform, table, rows, state, noise,
               samples, servo_state, wired, gain, dac_step, name) -> None:
    """Ticks 0 .. N of :mod:`stewart_fapc.loop.twin` as a Python loop of the compiled parts
    above and ``TickKernel.step`` (the fallback of :func:`stewart_fapc.loop.twin_tick.run`, the
    same numbers); row 0's plant columns and the tick-0 sample (``samples[0]``) are there."""
    n = NUM_LEGS
    at = {key: value[0] for key, value in rows.items()}
    held_at = at["desired_stroke"] - kernel.held_slices["desired_stroke"][0]
    plant_at, nx = at["plant_state"], platform.num_positions + platform.num_velocities
    resolution = float(scenario.sensors.stroke_resolution)
    delay, servo = int(scenario.sensors.delay_ticks), platform.servo_period
    row = table[0]
    measured = row[at["true_stroke"]:at["true_stroke"] + n].copy() if wired else samples[0]
    next_state, force, held_values = kernel.step(state, measured.copy(),
                                                 *reference(0.0), 0, None)
    state = np.array(next_state)
    valve = np.empty(n)
    dac(force, gain, dac_step, valve)
    _log(row, at, held_at, held_values, force, valve, measured, wired, servo, servo_state)
    step = linear_period if COMPILED else linear_period_python
    s_at, r_at, a_at = at["true_stroke"], at["true_rate"], at["stroke_acceleration"]
    state_map, data = platform.state_map, platform.data
    limit = mujoco.mjMAXVAL
    reduce = np.add.reduce
    for k in range(1, ticks + 1):
        row = table[k]
        if servo is None:
            step(platform, valve, row, s_at, r_at, a_at)
        else:
            servo_state, rate_before = servo.advance(servo_state, valve,
                                                     platform.steps_per_period)
            write_outputs(data.qpos, data.qvel, *platform.slide_addresses, rate_before,
                          platform.time_step, row, s_at, r_at, a_at)
        plant = row[plant_at:plant_at + nx]
        state_map.to_plant_state(data.qpos, data.qvel, plant)
        total = float(reduce(plant))
        if not abs(total) < limit:
            raise SimulationError(
                f"{name} failed at t = {(k - 1) * h:.4f} s: MujocoPlatform: MuJoCo "
                f"diverged (NaN or huge qpos/qvel) in the period from t = {(k - 1) * h:.6g} s; "
                f"inputs {valve}")
        stroke = row[s_at:s_at + n]
        if wired:
            measured = stroke
        else:
            sensor_sample(stroke, noise[k], resolution, samples[k])
            measured = samples[max(k - delay, 0)]
        try:
            next_state, force, held_values = kernel.step(state, measured, *reference(k * h), k,
                                                         None)
        except ValueError as error:
            raise SimulationError(f"{name} failed at t = {k * h:.4f} s: "
                                  f"controller_digital_controller: {error}") from error
        state[:] = next_state
        dac(force, gain, dac_step, valve)
        _log(row, at, held_at, held_values, force, valve, measured, wired, servo, servo_state)


def _log(row, at, held_at, held_values, force, valve, measured, wired, servo, servo_state):
    n = NUM_LEGS
    row[held_at:held_at + held_values.shape[0]] = held_values
    row[at["control_force"]:at["control_force"] + n] = force
    row[at["valve_command"]:at["valve_command"] + n] = valve
    if not wired:
        row[at["measured_stroke"]:at["measured_stroke"] + n] = measured
    if servo is not None:
        row[at["spool_position"]:at["spool_position"] + n] = servo_state[0:n]
        row[at["chamber_pressures"]:at["chamber_pressures"] + 2 * n] = servo_state[2 * n:4 * n]
        row[at["valve_flags"]:at["valve_flags"] + 2 * n] = servo_state[4 * n:6 * n]


__all__ = ["COMPILED", "LINEAR_STEPS", "dac", "linear_period", "linear_period_python",
           "pairwise_sum", "run_python", "sensor_sample", "write_outputs"]
