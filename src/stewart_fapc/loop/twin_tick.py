"""The twin's ticks in compiled calls (:mod:`stewart_fapc.loop.twin`), bit-identical.

Per tick k >= 1 the twin calls ``ADVANCE`` (the plant's period from t_{k-1} under
U_A[k-1], as ``MujocoPlatform._advance``; the
tick's outputs and the Drake-order plant state of
:meth:`~stewart_fapc.platform.mujoco_engine.MujocoStateMap.to_plant_state` into log row k;
the LVDT's sample of tick k (:meth:`~stewart_fapc.loop.sensors.StrokeSensor.measure`);
the FAN bells' first part from the controller state), then numpy's ``power`` for the
bells, then ``control`` (the bells' last part, the fused controller's tick, the DAC,
the log row). Design note §12's order: sample, tick, DAC, log, plant step. ``TICKS`` runs
a span of ticks as compiled-to-compiled calls of ``control``, ``ADVANCE`` and the
divergence check (the sum numpy computes, :func:`~stewart_fapc.loop.twin_parts.pairwise_sum`):
the whole run in one call from Python when the kernel has no FAN, else one call per tick
with numpy's ``power`` between the calls.

Every operation is the one of the diagram's code, in its order: ``mj_step``,
``mju_rotVecQuat`` (the C functions the Python binding calls, as Numba external
functions), the servo valve's compiled period
(:mod:`stewart_fapc.platform.mujoco_servo`), the tick kernel's own compiled tick functions
on its own buffers (:mod:`stewart_fapc.control.laws.tick_kernel`), and one IEEE
operation per element where the diagram calls numpy (``x / X`` and the clip of the
bells, ``rint`` for ``np.round``). The bells' ``power`` stays numpy's, on the kernel's
own arrays, as in ``TickKernel._bells`` (numpy's ``power`` may be a SIMD routine whose last
bit differs from the C library's ``pow`` that compiled code calls).

``AVAILABLE`` is False where ``mj_step`` is not reachable from compiled code; the
twin then runs its Python loop (:mod:`stewart_fapc.loop.twin_parts`).
"""

from __future__ import annotations

import sys

import mujoco
import numpy as np

from stewart_fapc.control.laws.tick_kernel import _conventional_tick, _observer_tick
from stewart_fapc.control.laws.tick_kernel_parts import _FAN as _FAN_FLAG
from stewart_fapc.control.laws.tick_kernel_parts import _OK
from stewart_fapc.control.laws.tick_kernel_parts import _XH as _XH_FLAG
from stewart_fapc.loop.simulation import SimulationError
from stewart_fapc.loop.twin_parts import (LINEAR_STEPS, dac, pairwise_sum, sensor_sample,
                                          write_outputs)
from stewart_fapc.platform.kinematics import NUM_LEGS
from stewart_fapc.platform.actuators.servo_valve_kernel import compiled
from stewart_fapc.platform.mujoco_servo import _PERIOD, mj_step

AVAILABLE = mj_step is not None and _PERIOD is not None
OK = _OK
DIVERGED = -1  # TICKS' code of a diverged plant period (the kernel's statuses are >= 0)
# Offsets in the log row (``at``), in this order.
AT = ("true_stroke", "true_rate", "stroke_acceleration", "plant_state", "measured_stroke",
      "valve_command", "control_force", "held", "spool_position", "chamber_pressures",
      "valve_flags")
(_STROKE, _RATE, _ACCELERATION, _PLANT, _MEASURED, _VALVE, _FORCE, _HELD, _SPOOL,
 _PRESSURES, _FLAGS) = range(len(AT))
# ``config``: integers of the run, in this order.
CONFIG = ("steps", "servo", "wired", "delay", "fan", "conventional", "num_positions",
          "quaternion", "angular", "xh")
_STEPS, _SERVO, _WIRED, _DELAY, _FAN, _CONVENTIONAL, _NQ, _QUATERNION, _ANGULAR, _XH = range(
    len(CONFIG))

if AVAILABLE:
    from numba import types

    # (mujoco_servo has made the MuJoCo library's symbols visible to Numba's linker.)
    mju_rotVecQuat = types.ExternalFunction(  # noqa: N816 (MuJoCo's name)
        "mju_rotVecQuat", types.void(types.intp, types.intp, types.intp))


def _advance(k, model, data, config, at, valve, table, qpos, qvel, ctrl, slide_q, slide_v,
             q_perm, v_perm, dt, omega, rate_before, servo_state, servo_out, servo_c,
             servo_gain, servo_ff, noise, resolution, samples, measured, state, ratios, ranges,
             centres, widths, memberships):
    """Plant period k - 1 -> row k, the LVDT's sample k, the bells' part before ``power``."""
    n = valve.shape[0]
    row = table[k]
    steps = config[_STEPS]
    if config[_SERVO]:
        _PERIOD(model, data, steps, servo_state, valve, servo_gain, servo_ff, slide_q, slide_v,
                qpos, qvel, ctrl, servo_c, servo_out, rate_before)
        for i in range(servo_state.shape[0]):
            servo_state[i] = servo_out[i]
        for i in range(n):  # MujocoPlatform's hydraulic ports: slices of the valve state
            row[at[_SPOOL] + i] = servo_state[i]
        for i in range(2 * n):
            row[at[_PRESSURES] + i] = servo_state[2 * n + i]
            row[at[_FLAGS] + i] = servo_state[4 * n + i]
    else:
        LINEAR_STEPS(model, data, steps, valve, ctrl, qvel, slide_v, rate_before)
    write_outputs(qpos, qvel, slide_q, slide_v, rate_before, dt, row, at[_STROKE], at[_RATE],
                  at[_ACCELERATION])
    plant, nq = at[_PLANT], config[_NQ]
    for i in range(nq):
        row[plant + i] = qpos[q_perm[i]]
    for i in range(v_perm.shape[0]):
        row[plant + nq + i] = qvel[v_perm[i]]
    angular = plant + config[_ANGULAR]  # omega_W = R_WP omega_P, MuJoCo's own function
    # (config[angular]: where omega starts in [q; v])
    mju_rotVecQuat(omega.ctypes.data, row[angular:].ctypes.data,
                   qpos[config[_QUATERNION]:].ctypes.data)
    for i in range(3):
        row[angular + i] = omega[i]
    sense(k, config, at, table, noise, resolution, samples, measured, state, ratios, ranges,
          centres, widths, memberships)


@compiled
def sense(k, config, at, table, noise, resolution, samples, measured, state, ratios, ranges,
          centres, widths, memberships):
    """The LVDT's sample of tick k (delayed by ``config[delay]`` ticks; a wire when ideal) and,
    with the FAN, the bells before ``power``: |(clip(x^ / X) - c) / a| (TickKernel._bells)."""
    n = measured.shape[0]
    row = table[k]
    if config[_WIRED]:
        for i in range(n):
            measured[i] = row[at[_STROKE] + i]
    else:
        sensor_sample(row[at[_STROKE]:at[_STROKE] + n], noise[k], resolution, samples[k])
        j = max(k - config[_DELAY], 0)
        for i in range(n):
            measured[i] = samples[j, i]
            row[at[_MEASURED] + i] = measured[i]
    if config[_FAN]:
        start = config[_XH]
        for a in range(2):
            for i in range(n):
                r = state[start + a * n + i] / ranges[a, i]
                if r < -1.0:
                    r = -1.0
                if r > 1.0:
                    r = 1.0
                ratios[a, i] = r
                for m in range(memberships.shape[2]):
                    memberships[a, i, m] = abs((r - centres[a, i, m]) / widths[a, i, m])


ADVANCE = compiled(_advance) if AVAILABLE else None


@compiled
def control(k, config, at, table, state, measured, xd, vd, ad, memberships, scalars,
            per_actuator, flags, slots, next_state, force, held, feedforward, estimate, gain,
            dac_step, valve):
    """The bells after ``power`` (1 / (1 + m)), the controller's tick k (the kernel's own
    compiled tick), the DAC (ValveDriver.convert), row k's controller columns. Returns the
    kernel's status (``OK``, else the caller raises as ``TickKernel.step``)."""
    n = measured.shape[0]
    if config[_FAN]:
        for a in range(memberships.shape[0]):
            for i in range(memberships.shape[1]):
                for m in range(memberships.shape[2]):
                    memberships[a, i, m] = 1.0 / (1.0 + memberships[a, i, m])
    if config[_CONVENTIONAL]:
        status = _conventional_tick(state, measured, xd[k], vd[k], ad[k], scalars, per_actuator,
                                    flags, slots, next_state, force, held, feedforward, estimate)
    else:
        status = _observer_tick(state, measured, xd[k], vd[k], ad[k], memberships, scalars,
                                per_actuator, flags, slots, next_state, force, held,
                                feedforward, estimate)
    if status != OK:
        return status
    for i in range(state.shape[0]):
        state[i] = next_state[i]
    row = table[k]
    dac(force, gain, dac_step, valve)
    for i in range(n):
        row[at[_FORCE] + i] = force[i]
        row[at[_VALVE] + i] = valve[i]
    for i in range(held.shape[0]):
        row[at[_HELD] + i] = held[i]
    return OK


def _ticks(first, stop, last, plant_at, nx, limit, model, data, config, at, valve, table, qpos,
           qvel, ctrl, slide_q, slide_v, q_perm, v_perm, dt, omega, rate_before, servo_state,
           servo_out, servo_c, servo_gain, servo_ff, noise, resolution, samples, measured, state,
           ratios, ranges, centres, widths, memberships, xd, vd, ad, scalars, per_actuator,
           flags, slots, next_state, force, held, feedforward, estimate, gain, dac_step):
    """Ticks ``first`` .. ``stop - 1``, each: ``control`` (tick k), then, for k < ``last``,
    ``ADVANCE`` (plant period k -> row k + 1, the LVDT's sample k + 1, the bells' first part)
    and the divergence check of row k + 1's plant state (``MujocoPlatform._advance``'s
    ``abs(np.add.reduce(x)) < mjMAXVAL``, the same sum: ``pairwise_sum``). Returns
    ``(code, k)``: (``OK``, stop), else the kernel's status and its tick, or ``DIVERGED``
    and the tick whose period diverged (k + 1)."""
    for k in range(first, stop):
        status = control(k, config, at, table, state, measured, xd, vd, ad, memberships,
                         scalars, per_actuator, flags, slots, next_state, force, held,
                         feedforward, estimate, gain, dac_step, valve)
        if status != OK:
            return status, k
        if k < last:
            ADVANCE(k + 1, model, data, config, at, valve, table, qpos, qvel, ctrl, slide_q,
                    slide_v, q_perm, v_perm, dt, omega, rate_before, servo_state, servo_out,
                    servo_c, servo_gain, servo_ff, noise, resolution, samples, measured, state,
                    ratios, ranges, centres, widths, memberships)
            if not abs(pairwise_sum(table[k + 1], plant_at, nx)) < limit:
                return DIVERGED, k + 1
    return OK, stop


TICKS = compiled(_ticks) if AVAILABLE else None


def _read_only(array):
    view = array.view()
    view.flags.writeable = False
    return view


def run(scenario, h, ticks, reference, kernel, platform, table, rows, state, noise, samples,
        servo_state, wired, gain, dac_step, name) -> None:
    """Ticks 0 .. N of :mod:`stewart_fapc.loop.twin` in one compiled call (``TICKS``), or
    one per tick with the FAN's bells (module docstring); row 0's plant columns are already
    in ``table``. ``name``: the run's name for
    errors (:class:`~stewart_fapc.loop.simulation.SimulationError` naming the time)."""
    n, tick = NUM_LEGS, sys.modules[__name__]
    fan, conventional = bool(kernel._flags[_FAN_FLAG]), kernel.conventional
    state_map, data, servo = platform.state_map, platform.data, platform.servo_period
    held_at = rows["desired_stroke"][0] - kernel.held_slices["desired_stroke"][0]
    at = np.array([rows[key][0] if key in rows else held_at if key == "held" else -1
                   for key in tick.AT], dtype=np.int64)
    config = np.array([platform.steps_per_period, servo is not None, wired,
                       int(scenario.sensors.delay_ticks), fan, conventional,
                       platform.num_positions, state_map._quaternion.start,
                       state_map._drake_angular.start,
                       kernel._flags[_XH_FLAG]], dtype=np.int64)
    memberships = kernel._memberships
    if fan:
        ranges, ratios, centres, widths, exponent, _ = kernel._bell
        ranges = np.array(np.broadcast_to(ranges, (2, n)), dtype=float)  # writable, as below
    else:
        ranges, ratios = np.ones((2, n)), np.zeros((2, n))
        centres, widths = np.zeros(memberships.shape), np.ones(memberships.shape)
    slide_q, slide_v = (np.ascontiguousarray(a, dtype=np.int64) for a in platform.slide_addresses)
    if servo is not None:
        servo_c, servo_gain, servo_ff = servo.constants, servo.gain, servo.feedforward
    else:
        servo_c, servo_gain, servo_ff = np.zeros(1), np.empty(0), np.zeros(n)
    servo_state = np.array(servo_state, dtype=float)
    servo_out, rate_before, omega = np.empty(servo_state.shape[0]), np.empty(n), np.empty(3)
    # Read-only views, as a reproduction's shared tick table is: one compiled signature for
    # every run (Numba types a read-only array apart), FAN or not, in a test or a study.
    xd, vd, ad = (_read_only(rows) for rows in reference.rows)
    measured, valve = np.empty(n), np.empty(n)
    state = np.array(state, dtype=float)
    resolution = float(scenario.sensors.stroke_resolution)
    model, address = platform.model._address, data._address
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    q_perm = np.ascontiguousarray(state_map._q_perm, dtype=np.int64)
    v_perm = np.ascontiguousarray(state_map._v_perm, dtype=np.int64)
    buffers = (kernel._scalars, kernel._per_actuator, kernel._flags, kernel._slots, kernel._state,
               kernel._force, kernel._held, kernel._feedforward, kernel._estimate)
    plant_at, nx = rows["plant_state"][0], platform.num_positions + platform.num_velocities
    if servo is not None:  # row 0's hydraulic signals: the valve at rest (later rows: ADVANCE)
        row = table[0]
        row[at[tick._SPOOL]:at[tick._SPOOL] + n] = servo_state[0:n]
        row[at[tick._PRESSURES]:at[tick._PRESSURES] + 2 * n] = servo_state[2 * n:4 * n]
        row[at[tick._FLAGS]:at[tick._FLAGS] + 2 * n] = servo_state[4 * n:6 * n]
    tick.sense(0, config, at, table, noise, resolution, samples, measured, state, ratios,
               ranges, centres, widths, memberships)
    arguments = (ticks, plant_at, nx, mujoco.mjMAXVAL, model, address, config, at, valve, table,
                 qpos, qvel, ctrl, slide_q, slide_v, q_perm, v_perm, platform.time_step, omega,
                 rate_before, servo_state, servo_out, servo_c, servo_gain, servo_ff, noise,
                 resolution, samples, measured, state, ratios, ranges, centres, widths,
                 memberships, xd, vd, ad, *buffers, gain, dac_step)
    if fan:  # numpy's power between a tick's two halves: one compiled call per tick
        power, code = np.power, OK
        for k in range(ticks + 1):
            power(memberships, exponent, out=memberships)
            code, failed = tick.TICKS(k, k + 1, *arguments)
            if code != OK:
                break
    else:  # the whole run in one compiled call
        code, failed = tick.TICKS(0, ticks + 1, *arguments)
    k = failed
    if code == DIVERGED:
        raise SimulationError(
            f"{name} failed at t = {(k - 1) * h:.4f} s: MujocoPlatform: "
            f"MuJoCo diverged (NaN or huge qpos/qvel) in the period from t = "
            f"{(k - 1) * h:.6g} s; inputs {valve}")
    if code != OK:
        try:
            kernel._raise(code, measured, xd[k], vd[k], ad[k], k, kernel._feedforward)
        except ValueError as error:
            raise SimulationError(f"{name} failed at t = {k * h:.4f} s: "
                                  f"controller_digital_controller: {error}") from error


__all__ = ["ADVANCE", "AT", "AVAILABLE", "CONFIG", "DIVERGED", "OK", "TICKS", "control", "run",
           "sense"]
