"""Simulate a scenario's closed loop and collect named signals and metrics.

>>> from stewart_fapc import load_scenario
>>> from stewart_fapc import simulate
>>> result = simulate(load_scenario(), duration=2.0)      # doctest: +SKIP
>>> result["tracking_error"].shape, result.metrics["max_peak_error_mm"]  # doctest: +SKIP

Derived signals (computed from the logged ones, on the tick grid; the plant-step
quantities from the logged plant states, so nothing of them runs in the loop):
``actual_perturbation`` Psi (:mod:`stewart_fapc.loop.perturbation`),
``actuator_force`` (Eq. 5 at the ticks), ``constraint_gap``, ``platform_pose``,
``measured_pose`` (forward kinematics of x_m),
``tracking_error`` = true_stroke - desired_stroke (m), ``rate_error``
= true_rate - desired_rate (m/s), ``measured_rate`` (backward difference of
the measured strokes, m/s), ``stroke_estimate_error`` x~1 = x^1 - x
(m), ``rate_estimate_error`` x~2 = x^2 - x' (m/s; the true rate is known in
simulation), ``perturbation_estimate_error`` Psi - Psi^ (N), and
``desired_pose`` (the reference pose at the ticks). With a washout reference,
also ``vehicle_specific_force``, ``vehicle_angular_rate``,
``perceived_specific_force`` and ``perceived_angular_rate``
(:func:`stewart_fapc.cueing.perception.cueing_signals`) and
``metrics["cueing"]`` (:func:`~stewart_fapc.cueing.perception.cueing_metrics`).
"""

from __future__ import annotations

import copy
import math
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from stewart_fapc.config import schema
from stewart_fapc.cueing import perception, vestibular
from stewart_fapc.loop import metrics, perturbation
from stewart_fapc.loop.diagram import SIGNALS, ClosedLoop, build_closed_loop
from stewart_fapc.loop.results import Signal, SimulationResult
from stewart_fapc.platform import kinematics
from stewart_fapc.platform.actuators import hydraulics
from stewart_fapc.platform.actuators.servo_valve import ServoValveLaw


class SimulationError(RuntimeError):
    """The simulation failed (diverged, non-finite signal)."""


def run_closed_loop(loop: ClosedLoop, duration: float, return_context: bool = False,
                    initial_pose=None):
    """Simulate a built loop from its initial state; returns (signals, wall time)
    and, with ``return_context``, the simulator's root context as a third item.

    ``signals`` holds the logged signals and those derived from them
    (:func:`derived_signals`). ``initial_pose``: the platform's pose at rest at t = 0
    (default: the reference's, ``ClosedLoop.set_initial_state``)."""
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    loop.set_initial_state(context, initial_pose)
    simulator.Initialize()
    start = time.perf_counter()
    try:
        simulator.AdvanceTo(duration)
    except RuntimeError as error:
        raise SimulationError(f"simulation of {loop.diagram.get_name()} failed at "
                              f"t = {context.get_time():.4f} s: {error}") from error
    wall = time.perf_counter() - start
    signals = {}
    for name, logger in loop.loggers.items():
        log = logger.FindLog(context)
        unit, description = SIGNALS.get(name, ("", ""))
        signals[name] = Signal(times=np.asarray(log.sample_times()), values=np.asarray(log.data()).T,
                               unit=unit, description=description)
    signals.update(derived_signals(loop, signals))
    if return_context:
        return signals, wall, simulator.get_context()
    return signals, wall


def derived_signals(loop: ClosedLoop, signals: dict) -> dict:
    """Signals computed after the run from the logged ones (module docstring)."""
    out = {}
    t = signals["true_stroke"].times
    scenario = loop.scenario

    def add(name, values, unit=None, description=None):
        default_unit, default_description = SIGNALS.get(name, ("", ""))
        out[name] = Signal(times=t, values=values, unit=unit or default_unit,
                           description=description or default_description)

    add("tracking_error", signals["true_stroke"].values - signals["desired_stroke"].values, "m",
        "e = x - x_d")
    add("rate_error", signals["true_rate"].values - signals["desired_rate"].values, "m/s",
        "e' = x' - x_d'")
    xm = signals["measured_stroke"].values
    h = scenario.control.period
    add("measured_rate", np.vstack([np.zeros((1, xm.shape[1])), np.diff(xm, axis=0) / h]), "m/s",
        "backward difference (x_m[k] - x_m[k-1]) / h, the rate the controllers use (note §14.5)")
    if "stroke_estimate" in signals:
        add("stroke_estimate_error", signals["stroke_estimate"].values - signals["true_stroke"].values,
            "m", "x~1 = x^1 - x")
        add("rate_estimate_error", signals["rate_estimate"].values - signals["true_rate"].values,
            "m/s", "x~2 = x^2 - x'")
    # Plant-step quantities, from the logged states (the plant's order [q; v]).
    platform = loop.platform
    states = signals["plant_state"].values
    actuator, nominal = scenario.actuator, scenario.control.nominal
    valve = signals["valve_command"].values
    add("actual_perturbation", perturbation.actual_perturbation(
        signals["stroke_acceleration"].values, signals["true_rate"].values, valve, nominal.mass,
        nominal.damping, actuator.spool_constant, actuator.valve_limit))
    if "chamber_pressures" in signals:  # the servo valve: its chambers' force
        g = scenario.geometry
        law = ServoValveLaw(actuator, g.stroke_lower, g.stroke_upper)
        pressures = signals["chamber_pressures"].values.reshape(len(t), -1, 2)
        add("actuator_force", law.force(pressures, signals["true_rate"].values), "N",
            "prismatic force A_a P_A - A_b P_B - friction (servo valve)")
    else:
        add("actuator_force", hydraulics.actuator_force(valve, signals["true_rate"].values, actuator))
    add("constraint_gap", platform.constraint_gap_from_state(states))
    if "perturbation_estimate" in signals:
        add("perturbation_estimate_error",
            out["actual_perturbation"].values - signals["perturbation_estimate"].values, "N",
            "Psi - Psi^")
    q, _, _ = loop.trajectory.pose(t)
    add("desired_pose", q, "m, rad", "reference pose")
    poses = platform.platform_poses_from_states(states)
    add("platform_pose", poses, "m, rad", "true pose [u v w alpha beta gamma] of the plant")
    geometry = scenario.geometry
    lengths = kinematics.home_lengths(geometry) + xm
    # Unchecked: a noisy sample near a limit (or a diverged run) may read past the stroke.
    add("measured_pose", kinematics.forward_kinematics_batch(lengths, geometry, initial_guess=poses,
                                                             check=False),
        "m, rad", "pose by forward kinematics of the measured strokes x_m")
    if isinstance(loop.scenario.reference, schema.WashoutReference):
        # The platform body's free velocities in the plant state: [omega_W; v_WP].
        start = loop.platform.num_positions + loop.platform.platform_body.floating_velocities_start_in_v()
        v = signals["plant_state"].values[:, start:start + 6]
        for name, signal in perception.cueing_signals(loop.trajectory.vehicle, loop.scenario.reference, t,
                                                      poses, v[:, :3], v[:, 3:],
                                                      loop.scenario.plant.gravity).items():
            add(name, *signal)
    return out


def _until_first_non_finite(signals: dict) -> dict:
    """The signals cut before the first tick where any of them is not finite."""
    end = min((int(np.argmax(~np.all(np.isfinite(s.values), axis=1)))
               for s in signals.values() if not np.all(np.isfinite(s.values))), default=None)
    if end is None:
        return signals
    return {name: Signal(times=s.times[:end], values=s.values[:end], unit=s.unit,
                         description=s.description) for name, s in signals.items()}


def simulate(scenario: schema.Scenario, duration: float | None = None,
             meshcat=None, compensator=None, stop_on_divergence: bool = False,
             initial_pose_offset=None) -> SimulationResult:
    """Build, initialise and simulate the scenario's closed loop for ``duration`` s
    (default ``scenario.duration``); returns a :class:`SimulationResult`.

    ``meshcat``: a ``pydrake.geometry.Meshcat`` to draw the platform in (start
    a recording on it first to animate the run afterwards).
    ``compensator``: a user's compensator System (common compensator ports)
    instead of ``scenario.compensator``, see :func:`build_closed_loop`;
    ``metrics["compensator"]`` then names it.
    ``stop_on_divergence``: stop at the tick where the loop diverges
    (:mod:`stewart_fapc.loop.divergence`: a tracking error past half the stroke
    range, or a non-finite signal) and return a result with ``status``
    ``"diverged"`` and ``divergence`` (time, leg, reason); its signals end at
    the last tick simulated before it (and before any non-finite value), its
    metrics are those of these ticks (NaN with fewer than two).
    ``initial_pose_offset`` (6: m, rad; default none): start at rest at the reference's
    initial pose plus this offset (an ensemble of chaotic runs perturbs it by ~1e-9 m).
    """
    scenario = copy.deepcopy(scenario)
    if duration is not None:
        scenario.duration = float(duration)
    loop = build_closed_loop(scenario, meshcat=meshcat, compensator=compensator,
                             stop_on_divergence=stop_on_divergence)
    initial_pose = None
    if initial_pose_offset is not None:
        initial_pose = (np.asarray(loop.trajectory.pose(0.0)[0], dtype=float)
                        + np.asarray(initial_pose_offset, dtype=float))
    signals, wall, context = run_closed_loop(loop, scenario.duration, return_context=True,
                                             initial_pose=initial_pose)
    divergence = None
    if stop_on_divergence and context.get_time() < scenario.duration - 1e-9:
        # Only the monitor stops a run early; it finds what it stopped for in the context.
        divergence = loop.systems["divergence_monitor"].divergence(context)
        if divergence is None:
            raise SimulationError(f"simulation of {loop.diagram.get_name()} stopped early at "
                                  f"t = {context.get_time():.4f} s without a divergence")
        signals = _until_first_non_finite(signals)
    return finish_run(loop, signals, wall, context.get_time(), divergence)


def finish_run(loop, signals: dict, wall: float, end_time: float,
               divergence=None) -> SimulationResult:
    """The :class:`SimulationResult` of a run from its signals (logged and derived): the
    finite check, the metrics and the run's facts. Shared by :func:`simulate` and the
    diagram-free twin (:mod:`stewart_fapc.loop.twin`); ``loop``: a :class:`~stewart_fapc.loop.diagram.ClosedLoop`, or
    an object with the attributes read here (``scenario``, ``trajectory``,
    ``controller.compensator``, ``controller.smc.controller``, ``engine.name``,
    ``engine.time_step``). ``wall``: s of wall-clock time; ``end_time``: the simulated time
    reached, s."""
    scenario = loop.scenario
    for name, signal in signals.items():
        if not np.isfinite(signal.values).all():
            row, col = np.argwhere(~np.isfinite(signal.values))[0]
            raise SimulationError(f"signal {name!r} component {col + 1} is not finite at "
                                  f"t = {signal.times[row]:.4f} s")
    t = signals["tracking_error"].times
    has_estimate = (scenario.controller == "observer-smc" and loop.controller.compensator != "none"
                    or scenario.controller == "adrc")  # the ESO's Psi^
    if len(t) >= 2:
        result_metrics = metrics.compute_metrics(
            t, signals["tracking_error"].values, signals["control_force"].values,
            signals["actual_perturbation"].values if has_estimate else None,
            signals["perturbation_estimate"].values if has_estimate else None)
    else:  # diverged at the first tick: nothing to measure
        result_metrics = {"per_actuator": {key: [math.nan] * kinematics.NUM_LEGS
                                           for key in metrics.PER_ACTUATOR_KEYS},
                          **{key: math.nan for key in metrics.SUMMARY_KEYS}}
    result_metrics["real_time_factor"] = end_time / wall
    result_metrics["controller"] = scenario.controller
    result_metrics["compensator"] = loop.controller.compensator
    result_metrics["preset"] = scenario.preset
    result_metrics["duration_s"] = scenario.duration
    result_metrics["engine"] = loop.engine.name
    result_metrics["plant_time_step_s"] = loop.engine.time_step
    control = scenario.control  # issue 18's options, only where they are on
    if control.feedforward != "none":
        result_metrics["feedforward"] = control.feedforward
    if control.delay_compensation != "none":
        result_metrics["delay_compensation"] = control.delay_compensation
        result_metrics["predictor_delay_ticks"] = loop.controller.smc.controller.predictor.delay_ticks
    if getattr(control, "payload_estimate", None) is not None and \
            control.payload_estimate.method != "none" and "payload_estimate" in signals:
        result_metrics["payload_estimate"] = control.payload_estimate.method
        result_metrics["final_payload_estimate_kg"] = float(
            signals["payload_estimate"].values[-1, 0])
    if loop.trajectory.warnings:  # the run's log: e.g. a vehicle CSV held past its end
        result_metrics["warnings"] = list(loop.trajectory.warnings)
    if divergence is not None:
        result_metrics["status"] = "diverged"
        result_metrics["divergence"] = divergence.as_dict()
    if "perceived_specific_force" in signals:
        result_metrics["cueing"] = perception.cueing_metrics(
            t, *(signals[name].values for name in ("vehicle_specific_force", "vehicle_angular_rate",
                                                    "perceived_specific_force", "perceived_angular_rate",
                                                    "true_stroke")),
            scenario.geometry, scenario.reference.washout.gravity)
        if "platform_sensed_specific_force" in signals:
            result_metrics["cueing"]["sensed"] = vestibular.sensed_metrics(
                t, *(signals[name].values for name in (
                    "vehicle_sensed_specific_force", "vehicle_sensed_angular_rate",
                    "platform_sensed_specific_force", "platform_sensed_angular_rate")),
                scenario.reference.vestibular)
        cueing_stats = getattr(loop.trajectory, "cueing_stats", None)  # the MPC's solves
        if cueing_stats is not None:
            result_metrics["cueing"]["mpc"] = cueing_stats()
    return SimulationResult(scenario=scenario, signals=signals, metrics=result_metrics,
                            wall_time=wall, tick_period=scenario.control.period,
                            status="diverged" if divergence is not None else "ok",
                            divergence=divergence)
