"""The closed loop of a scenario without Drake's Simulator: a plain loop of ticks, bit-identical.

:func:`simulate_twin` runs what :func:`stewart_fapc.loop.simulation.simulate` runs for a
scenario of the supported set (:func:`unsupported`): the MuJoCo plant
(:class:`~stewart_fapc.platform.mujoco_engine.MujocoPlatform`, Eq. 5 or the servo valve),
the fused digital controller's compiled tick
(:class:`~stewart_fapc.control.laws.tick_kernel.TickKernel`, the TickController of
:class:`~stewart_fapc.control.blocks.digital_controller.DigitalController`) on the
reference's :class:`~stewart_fapc.loop.trajectories.TickTable`, the LVDT and the DAC of
:mod:`stewart_fapc.loop.sensors` (noise, quantisation, delay), and logs the signals the
diagram's loggers record, in the same one-table layout, so the post-processing of
:mod:`stewart_fapc.loop.simulation` (:func:`~stewart_fapc.loop.simulation.derived_signals`,
:func:`~stewart_fapc.loop.simulation.finish_run`) is the diagram's own: the same
:class:`~stewart_fapc.loop.results.SimulationResult`, signal for signal (tested with
``np.array_equal`` and ``==`` on the figures; only the wall time differs).

Event order of tick k (t_k = k h; the diagram's, :mod:`stewart_fapc.loop.diagram`, note
§12 of the design notes: sample at t_k - 3 lead, tick at t_k - 2 lead, DAC at
t_k - lead / 2, plant update at t_k), as this loop runs it:

1. the plant's update of t_{k-1} (under U_A[k-1]) has left x(t_k) (MuJoCo steps only at
   the ticks, so x is constant on [t_{k-1}, t_k) and every sample below reads x(t_k));
2. t_k - 3 lead: the LVDT samples x(t_k) with the noise of tick k and quantises it;
   with a delay of d ticks the controller sees the sample of tick max(k - d, 0);
3. t_k - 2 lead: the controller's tick k from x_m and the tick-k reference row;
4. t_k - lead / 2: the DAC converts u[k] to U_A[k];
5. t_k: the loggers record row k (before the plant's update of t_k); then the plant
   advances h / dt MuJoCo steps under U_A[k].

Tick 0 is the diagram's initialisation (``ClosedLoop.set_initial_state``): the plant at
rest at the reference's pose (plus ``initial_stroke_offset``), the sensor's tick-0 sample,
the controller's states from it and its tick 0, the DAC holding U_A[0]. Run k = 0 .. N,
N h <= duration (the diagram's last publish). No Python runs per MuJoCo step; a run without
the FAN is one compiled call, a run with it one compiled call per tick and numpy's ``power``
of the bells between them (:mod:`stewart_fapc.loop.twin_tick`; where ``mj_step`` cannot be
called from compiled code, the Python loop of compiled parts of
:mod:`stewart_fapc.loop.twin_parts`, the same numbers).

The MuJoCo plant (with its Drake kinematics plant for the post-processing) is kept per thread
for the next run of the same plant model (each thread its own: its MjData is scratch). The
wall time of a result is the loop's
(build and post-processing excluded, as ``simulate``'s).
"""

from __future__ import annotations

import copy
import threading
import time
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from stewart_fapc.config import schema, validation
from stewart_fapc.config.schema import Scenario, plant_time_step
from stewart_fapc.control.blocks._common import initial_stroke_vector
from stewart_fapc.control.laws.tick import TickController, check_combination
from stewart_fapc.control.laws.tick_kernel import TickKernel
from stewart_fapc.loop import twin_parts, twin_tick
from stewart_fapc.loop.diagram import SIGNALS, controller_inputs, offset_pose
from stewart_fapc.loop.results import Signal, SimulationResult
from stewart_fapc.loop.sensors import unit_noise
from stewart_fapc.loop.simulation import derived_signals, finish_run
from stewart_fapc.platform.kinematics import NUM_LEGS
from stewart_fapc.platform.mujoco_engine import MujocoPlatform

CONTROLLERS = ("observer-smc", "conventional-smc")  # the fused tick kernel's, without baselines
LOOPS = ("compiled", "python")  # simulate_twin's loops (the same numbers)
_OFF = (("feedforward", "none"), ("delay_compensation", "none"))


class TwinUnsupported(ValueError):
    """The scenario needs something the twin does not model (the message names the field)."""


def unsupported(scenario: Scenario) -> str | None:
    """Why the twin cannot run ``scenario`` (naming the field), or None when it can.

    Supported: ``plant.engine`` 'mujoco' (Eq. 5 or the servo valve, any integrator and
    step), the observer SMC (every compensator) or the conventional SMC as the fused
    controller, a motion-cue reference, the sensors' noise, resolution, delay and DAC
    resolution, ``initial_stroke_offset``. Not: the Drake engine, the ADRC / ARC baselines,
    CSV or washout references, issue 18's feedforward, delay compensation and payload
    estimate (the live parts and options such as ``stop_on_divergence`` or a custom
    compensator System are not in :func:`simulate_twin`'s arguments at all)."""
    if scenario.plant.engine != "mujoco":
        return f"twin: plant.engine {scenario.plant.engine!r} is not supported (MuJoCo only)"
    if scenario.controller not in CONTROLLERS:
        return (f"twin: controller {scenario.controller!r} is not supported (one of "
                f"{list(CONTROLLERS)})")
    if not isinstance(scenario.compensator, str):
        return "twin: compensator must be a name, not a System"
    if not isinstance(scenario.reference, schema.MotionCueReference):
        return (f"twin: reference {type(scenario.reference).__name__} is not supported "
                "(MotionCueReference only)")
    control = scenario.control
    for name, off in _OFF:
        if getattr(control, name, off) != off:
            return (f"twin: control.{name} {getattr(control, name)!r} is not supported "
                    f"({off!r} only)")
    method = getattr(getattr(control, "payload_estimate", None), "method", "none")
    if method != "none":
        return f"twin: control.payload_estimate.method {method!r} is not supported ('none' only)"
    return None


def supports(scenario: Scenario) -> bool:
    """Whether :func:`simulate_twin` runs ``scenario`` (:func:`unsupported` says why not)."""
    return unsupported(scenario) is None


@dataclass
class TwinLoop:
    """What the shared post-processing reads of a loop (as of a ``ClosedLoop``)."""

    scenario: Scenario
    trajectory: object
    platform: object  # the StewartPlatform for poses and gaps of logged states
    controller: object  # .compensator (name), .smc.controller (the TickController)
    engine: object  # .name, .time_step


def _layout(signal_sizes: dict) -> tuple[dict, int]:
    """name -> (start, stop) in the one log table, as ``add_tick_loggers`` lays the diagram's
    out (ports in the diagram's order, each port once: a wired sensor's measured stroke is
    the plant's stroke, the held signals are one port)."""
    rows, total = {}, 0
    for name, (port, size, start, stop) in signal_sizes.items():
        if port not in rows:
            rows[port] = total
            total += size
        rows[name] = (rows[port] + start, rows[port] + stop)
    return {name: value for name, value in rows.items() if name in signal_sizes}, total


def simulate_twin(scenario: Scenario, duration: float | None = None,
                  loop: str = "compiled") -> SimulationResult:
    """``simulate(scenario, duration)`` without Drake's Simulator (module docstring): the same
    result for a supported scenario, :class:`TwinUnsupported` naming the field otherwise.
    ``loop``: "compiled" (one compiled call per run, or per tick with the FAN,
    :mod:`~stewart_fapc.loop.twin_tick`;
    the Python loop where ``mj_step`` is not reachable from compiled code) or "python" (the
    Python loop of :mod:`~stewart_fapc.loop.twin_parts`; the same numbers)."""
    if loop not in LOOPS:
        raise ValueError(f"loop: unknown value {loop!r}; choose one of {list(LOOPS)}")
    reason = unsupported(scenario)
    if reason is not None:
        raise TwinUnsupported(reason)
    scenario = copy.deepcopy(scenario)
    if duration is not None:
        scenario.duration = float(duration)
    validation.validate_scenario(scenario)
    trajectory, control, reference, _, fan_ranges, force_limit = controller_inputs(scenario)
    h = control.period
    check_combination(scenario.controller, scenario.compensator)
    tick = TickController(control, scenario.controller, scenario.compensator, force_limit,
                          fan_ranges)
    kernel = TickKernel(tick, hold_reference=True)
    platform = _platform(scenario, h)
    parts = TwinLoop(scenario, trajectory, platform.kinematics,
                     SimpleNamespace(compensator=scenario.compensator,
                                     smc=SimpleNamespace(controller=tick)),
                     SimpleNamespace(name="mujoco", time_step=plant_time_step(scenario)))
    start = time.perf_counter()
    table, rows, ticks = _run(scenario, h, reference, kernel, platform, trajectory, loop)
    wall = time.perf_counter() - start
    times = h * np.arange(ticks + 1)
    signals = {}
    for name, (begin, end) in rows.items():
        unit, description = SIGNALS.get(name, ("", ""))
        signals[name] = Signal(times=times.copy(), values=table[:, begin:end], unit=unit,
                               description=description)
    signals.update(derived_signals(parts, signals))
    return finish_run(parts, signals, wall, float(times[-1]), None)


_CACHE = threading.local()  # per thread: the MujocoPlatforms of the last few plant models
_CACHE_SIZE = 4


def _platform(scenario, h) -> MujocoPlatform:
    """The MuJoCo plant of ``scenario`` (valve actuation), reused from an earlier run of the
    same plant model in this thread: everything it is built from (geometry, inertia,
    actuator, plant, period) is the key, and
    :meth:`~stewart_fapc.platform.mujoco_engine.MujocoPlatform.reset_data` resets the
    whole MjData (``mj_resetData``) and sets every coordinate of its kinematics context, so a
    reused plant runs as a new one (the MJCF and the Drake kinematics plant cost about a
    tenth of a run)."""
    key = repr((scenario.geometry, scenario.inertia, scenario.actuator, scenario.plant, float(h)))
    cache = getattr(_CACHE, "platforms", None)
    if cache is None:
        cache = _CACHE.platforms = {}
    platform = cache.pop(key, None)
    if platform is None:
        platform = MujocoPlatform(scenario, h, validate=False)
        while len(cache) >= _CACHE_SIZE:
            cache.pop(next(iter(cache)))
    cache[key] = platform  # the most recent last
    return platform


def _tick_count(duration: float, h: float) -> int:
    """The last tick N with N h <= duration (the diagram's last logger publish)."""
    n = int(round(duration / h))
    while n * h > duration:
        n -= 1
    while (n + 1) * h <= duration:
        n += 1
    return n


def _run(scenario, h, reference, kernel, platform, trajectory, loop="compiled"):
    """The loop of ticks (module docstring); returns (table, rows, N). ``loop``: "compiled"
    (:mod:`~stewart_fapc.loop.twin_tick`, where it is available) or "python" (a Python loop
    of compiled parts, :mod:`~stewart_fapc.loop.twin_parts`: the same numbers)."""
    sensors, actuator = scenario.sensors, scenario.actuator
    n = NUM_LEGS
    wired = sensors.stroke_noise == 0 and sensors.stroke_resolution == 0 \
        and sensors.delay_ticks == 0
    servo = platform.servo_period
    sizes = {"true_stroke": ("stroke", n, 0, n), "true_rate": ("rate", n, 0, n),
             "measured_stroke": ("stroke" if wired else "lvdt", n, 0, n),
             "valve_command": ("valve", n, 0, n),
             "plant_state": ("plant", platform.num_positions + platform.num_velocities, 0,
                             platform.num_positions + platform.num_velocities),
             "stroke_acceleration": ("acceleration", n, 0, n)}
    if servo is not None:  # MujocoPlatform's hydraulic ports, slices of the valve state
        sizes.update({"chamber_pressures": ("pressures", 2 * n, 0, 2 * n),
                      "spool_position": ("spool", n, 0, n),
                      "valve_flags": ("flags", 2 * n, 0, 2 * n)})
    held_size = max((stop for _, stop in kernel.held_slices.values()), default=1)
    held = {name: ("held", held_size, begin, stop)
            for name, (begin, stop) in kernel.held_slices.items()}
    for name in ("desired_stroke", "desired_rate", "desired_acceleration"):
        sizes[name] = held[name]
    sizes["control_force"] = ("force", n, 0, n)
    sizes.update(held)
    rows, total = _layout(sizes)
    ticks = _tick_count(scenario.duration, h)
    table = np.empty((ticks + 1, total))
    at = {name: rows[name][0] for name in rows}
    held_at = at["desired_stroke"] - kernel.held_slices["desired_stroke"][0]
    # Tick 0: ClosedLoop.set_initial_state.
    pose, _, _ = trajectory.pose(0.0)
    offset = np.asarray(scenario.initial_stroke_offset, dtype=float)
    if np.any(offset != 0.0):
        pose = offset_pose(pose, offset, scenario.geometry)
    groups = platform.reset_data(pose)
    plant_at, nx = at["plant_state"], platform.num_positions + platform.num_velocities
    row = table[0]
    row[plant_at:plant_at + nx] = groups[0]
    row[at["true_stroke"]:at["true_stroke"] + n] = groups[1]
    row[at["true_rate"]:at["true_rate"] + n] = groups[2]
    row[at["stroke_acceleration"]:at["stroke_acceleration"] + n] = groups[3]
    servo_state = groups[5]
    noise_scale, resolution = float(sensors.stroke_noise), float(sensors.stroke_resolution)
    noise = np.zeros((ticks + 1, n))
    if noise_scale > 0:
        seed = int(sensors.seed)
        for k in range(ticks + 1):
            noise[k] = noise_scale * unit_noise(seed, k)
    delay = int(sensors.delay_ticks)
    samples = np.empty((ticks + 1, n))
    stroke = groups[1]
    if wired:
        measured = stroke
    else:
        twin_parts.sensor_sample(stroke, noise[0], resolution, samples[0])
        measured = samples[0]
    kernel.controller.reset(initial_stroke_vector(measured, n))
    state = kernel.controller.get_state()
    state.setflags(write=False)
    gain, dac_step = 1.0 / float(actuator.spool_constant), float(sensors.dac_resolution)
    if loop == "compiled" and twin_tick.AVAILABLE and (servo is None or servo.loop == "compiled"):
        twin_tick.run(scenario, h, ticks, reference, kernel, platform, table, rows, state, noise,
                      samples, servo_state, wired, gain, dac_step, _name(scenario))
        return table, rows, ticks
    twin_parts.run_python(scenario, h, ticks, reference, kernel, platform, table, rows, state,
                          noise, samples, servo_state, wired, gain, dac_step, _name(scenario))
    return table, rows, ticks


def _name(scenario) -> str:
    return (f"simulation (twin) of stewart_fapc[{scenario.controller}, {scenario.compensator}, "
            "mujoco]")


__all__ = ["CONTROLLERS", "TwinLoop", "TwinUnsupported", "simulate_twin", "supports",
           "unsupported"]
