"""The closed loop of the paper's Fig. 10 on either plant engine, with loggers.

::

    reference (tick table) ──► controller (observer SMC + compensator, or conventional SMC)
         ▲                           │ u[k] (N)
         │                           ▼
    StrokeSensor (LVDT, 10 ms)  ValveDriver (DAC: U_A = u / K_sv, held) ──► valve_command
         ▲                                                                      │
         └──── stroke ◄── plant engine (Drake MultibodyPlant from the SDF, or MuJoCo):
                          K_sv sat(U_A) - C_A x' - friction on each prismatic joint

The controller is the fused :class:`~stewart_fapc.control.blocks.digital_controller.
DigitalController` by default (one Python event per tick) or the chain of observer,
compensator and SMC blocks (``fused=False``, or a compensator System of your own);
both run the same per-tick algorithm (tested equal). Swapping the controller or
the compensator is one scenario field (``controller``, ``compensator``); the
plant engine is ``plant.engine`` (:mod:`stewart_fapc.platform.engine`).

Timing within a tick (h = 10 ms, lead L = 1e-5 s, plant step dt | h):

* t_k - 3L: the StrokeSensor samples x(t_k) (the plant's state is constant
  between its steps) and holds x_m(t_k) for the tick.
* t_k - 2.5L: with ``stop_on_divergence``, the DivergenceMonitor checks x(t_k), x_d,
  x' and x_m and stops the run there if it has diverged (:mod:`stewart_fapc.loop.divergence`).
* t_k - 2L: the fused controller runs tick k from x_m(t_k) and holds its outputs
  (the chain instead is algebraic, and its CommandHold samples u[k] at t_k - L).
* t_k - L/2: the DAC samples u[k] and holds U_A[k].
* t_k: the loggers record (before any update of t_k), then the plant steps with
  U_A[k] (Drake runs the discrete MultibodyPlant's step before the other
  discrete updates of t_k; the MuJoCo engine advances h / dt steps at once).

With the fused controller, an ideal sensor is a wire from the plant's stroke and
an ideal DAC a C++ gain on the held u[k] (``wire_ideal``): the plant does not
step between t_k - 3L and t_k, so the numbers are the same as with the
sample-and-hold blocks (tested), with two Python events per tick fewer.

Nothing in Python runs at the plant step on the Drake engine (the Coulomb
friction block excepted, when it is not zero): the command is quantised and held
at the tick, the plant reads it through C++ primitives, and every logger reads
a state output port. Quantities that need plant-step data are computed after
the run from the logged states (:mod:`stewart_fapc.loop.simulation`): the
actual perturbation Psi, the constraint gaps, the true and measured poses and
the actuator force. :data:`SIGNALS` lists every signal with its unit.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Gain, LogVectorOutput

from stewart_fapc.config import validation
from stewart_fapc.config.schema import Scenario, plant_time_step
from stewart_fapc.control.blocks.controllers import ControllerHandles, add_controller
from stewart_fapc.control.blocks.feedforward import FeedforwardTable, feedforward_model
from stewart_fapc.control.blocks.timing import DEFAULT_LEAD, add_tick_loggers
from stewart_fapc.control.laws.fuzzy import fan_ranges_from_reference
from stewart_fapc.loop import trajectories
from stewart_fapc.loop.divergence import add_divergence_monitor, default_error_limit
from stewart_fapc.loop.sensors import StrokeSensor, ValveDriver
from stewart_fapc.platform.engine import PlatformEngine, add_platform_engine
from stewart_fapc.platform import kinematics
from stewart_fapc.platform.kinematics import NUM_LEGS
from stewart_fapc.platform.plant import StewartPlatform

# name: (unit, description). Every signal of a SimulationResult: logged at the ticks
# (LOGGED) or derived from the logged ones after the run (loop.simulation).
SIGNALS = {
    "desired_stroke": ("m", "reference x_d"),
    "desired_rate": ("m/s", "reference x_d'"),
    "desired_acceleration": ("m/s^2", "reference x_d''"),
    "true_stroke": ("m", "stroke x of the plant"),
    "true_rate": ("m/s", "stroke rate x' of the plant"),
    "measured_stroke": ("m", "LVDT stroke x_m (noise, quantisation)"),
    "stroke_estimate": ("m", "observer x^1"),
    "rate_estimate": ("m/s", "observer x^2"),
    "estimate_error": ("m", "x^1 - x_m (what the observer sees)"),
    "sliding_surface": ("m/s", "s^ (observer SMC) or s (conventional SMC)"),
    "nominal_control": ("N", "mu, Eq. 30"),
    "observer_drive": ("N", "mu_eff = u_sat + Psi^, drives the observer"),
    "perturbation_estimate": ("N", "Psi^ of the whole compensator"),
    "fapc_estimate": ("N", "Psi^ of the FAPC part"),
    "rpc_estimate": ("N", "Psi^ of the RPC part"),
    "tdc_estimate": ("N", "Psi^ of the TDC"),
    "weights": ("N", "FAN weights theta (6 x 9, row-major per actuator)"),
    "control_force": ("N", "u = mu - Psi^, saturated"),
    "valve_command": ("V", "U_A after the DAC (held)"),
    "actuator_force": ("N", "prismatic force K_sv sat(U_A) - C_A x' - friction"),
    "actual_perturbation": ("N", "Psi = M_n x'' + C_n x' - u over the last plant step"),
    "platform_pose": ("m, rad", "true pose [u v w alpha beta gamma]"),
    "measured_pose": ("m, rad", "pose by forward kinematics of x_m"),
    "constraint_gap": ("m", "ball-constraint gap per leg"),
    "plant_state": ("SI", "plant state [q; v] (MultibodyPlant order)"),
    "stroke_acceleration": ("m/s^2", "stroke acceleration over the last plant step"),
    "chamber_pressures": ("Pa", "servo valve: [P_A, P_B] per leg (6 x 2, leg-major)"),
    "spool_position": ("1", "servo valve: normalised spool position x_v"),
    "valve_flags": ("1", "servo valve: last step's clamp per chamber (-1 cavitation, +1 relief)"),
    "feedforward_force": ("N", "u_ff, inverse dynamics of the nominal model on the reference"),
    "feedforward_estimate": ("N", "Psi^_ff = M_n x_d'' + C_n x_d' - u_ff, part of Psi^"),
    "predicted_stroke": ("m", "Smith prediction x_m + x_n[k] - x_n[k-d] (the law's stroke)"),
    "payload_estimate": ("kg", "m^, the online payload estimate the feedforward uses"),
}


@dataclass
class ClosedLoop:
    """What :func:`build_closed_loop` made. The caller owns the ``Simulator``."""

    diagram: object
    scenario: Scenario
    engine: PlatformEngine
    controller: ControllerHandles
    trajectory: trajectories.PoseTrajectory
    loggers: dict[str, object] = field(default_factory=dict)  # name -> SignalLogger (FindLog)
    systems: dict[str, object] = field(default_factory=dict)

    @property
    def platform(self) -> StewartPlatform:
        """The Drake plant handle for kinematic queries (poses, gaps) on logged states."""
        return self.engine.platform

    def set_initial_state(self, root_context, pose=None) -> None:
        """Platform at rest at ``pose`` (default: the reference at t = 0, home), the
        sensor's tick-0 sample, every controller state from that measured stroke
        (note §14.16), and the DAC holding the tick-0 command."""
        if pose is None:
            pose, _, _ = self.trajectory.pose(0.0)
        offset = np.asarray(self.scenario.initial_stroke_offset, dtype=float)
        if np.any(offset != 0.0):  # the pose of the offset strokes (sensitivity ensembles)
            pose = offset_pose(pose, offset, self.scenario.geometry)
        self.engine.set_pose(root_context, pose)
        # The plant's own strokes (equal to the kinematics to ~1e-9 m; the controller's
        # high gains would turn that difference into a first-tick kick of ~1e-4 N).
        stroke_port = self.engine.stroke
        stroke = stroke_port.Eval(stroke_port.get_system().GetMyContextFromRoot(root_context))
        sensor = self.systems.get("stroke_sensor")  # None: an ideal sensor, wired
        measured = stroke
        if sensor is not None:
            sensor.set_initial_state(sensor.GetMyMutableContextFromRoot(root_context), stroke)
            measured = sensor.measure(stroke, 0)
        self.controller.set_initial_state(root_context, measured)
        # u[0]: the fused controller ran tick 0 in set_initial_state; the chain is
        # algebraic in its (now set) states. Hold it where the hardware holds it.
        smc = self.controller.smc
        u0 = smc.GetOutputPort("control_force").Eval(smc.GetMyContextFromRoot(root_context))
        hold = self.controller.hold
        if hold is not None:
            hold.GetMyMutableContextFromRoot(root_context).SetDiscreteState(u0)
        dac = self.systems.get("valve_driver")  # None: an ideal DAC, a gain on the held u[k]
        if dac is not None:
            dac.set_initial_state(dac.GetMyMutableContextFromRoot(root_context), u0)


def offset_pose(pose, offset, geometry) -> np.ndarray:
    """The pose whose strokes are those of ``pose`` plus ``offset`` (6, m): forward
    kinematics (note §2.4) from ``pose``, converged far below the offset (1e-14 m), so an
    offset of 1e-12 m still moves the platform."""
    lengths = kinematics.inverse_kinematics(pose, geometry) + np.asarray(offset, dtype=float)
    return kinematics.forward_kinematics(lengths, geometry, initial_guess=pose, tolerance=1e-14)


def build_closed_loop(scenario: Scenario, duration: float | None = None,
                      log_plant_rate: bool = False, meshcat=None,
                      compensator=None, fused: bool | None = None,
                      stop_on_divergence: bool = False, wire_ideal: bool = True) -> ClosedLoop:
    """Build the closed-loop diagram of ``scenario`` (validated first).

    ``duration`` (default ``scenario.duration``): the reference is checked against
    the stroke limits over it before anything is built; a reference that leaves
    them raises :class:`~stewart_fapc.platform.kinematics.KinematicsError` naming
    the time and the leg.
    ``fused``: the controller as one ``DigitalController`` (the default) or as the
    chain of observer, compensator and SMC blocks (False; the default when
    ``compensator`` is a System).
    ``compensator``: a user's compensator System with the common compensator
    ports, used instead of ``scenario.compensator`` (see
    :func:`~stewart_fapc.control.blocks.controllers.add_controller`; a new instance
    per diagram; needs the chain).
    ``log_plant_rate`` adds a Drake logger of the true stroke rates at every
    plant step, ``ClosedLoop.systems["plant_rate_logger"]`` (for checking the
    actual perturbation independently).
    ``meshcat`` (a ``pydrake.geometry.Meshcat``) adds a live ``MeshcatVisualizer`` of
    the platform's illustration geometry (Drake engine; either engine's run can be
    replayed afterwards with :func:`stewart_fapc.views.animation.replay`).
    ``stop_on_divergence`` adds a ``DivergenceMonitor``
    (:mod:`stewart_fapc.loop.divergence`, ``systems["divergence_monitor"]``) that
    stops the simulation at the tick where the loop diverges.
    ``wire_ideal`` (default True): with the fused controller, an ideal sensor (no noise,
    quantisation or delay) is a wire from the plant's stroke and an ideal DAC (no
    quantisation) a C++ gain 1 / K_sv on the held u[k], instead of the sample-and-hold
    blocks: the same numbers (the plant does not step between their samples and the
    controller's), two Python events per tick fewer. False keeps the blocks.
    """
    validation.validate_scenario(scenario)
    return _build(scenario, duration, log_plant_rate, meshcat, compensator, fused,
                  stop_on_divergence, wire_ideal)


def resolve_predictor_delay(scenario: Scenario):
    """``scenario.control`` with ``predictor.delay_ticks`` None replaced by the scenario's
    ``sensors.delay_ticks`` (the total: a study's extra_delay_ticks are added there)."""
    control = scenario.control
    if control.delay_compensation == "none" or control.predictor.delay_ticks is not None:
        return control
    return replace(control, predictor=replace(control.predictor,
                                              delay_ticks=int(scenario.sensors.delay_ticks)))


def controller_inputs(scenario: Scenario, duration: float | None = None) -> tuple:
    """What the closed loop's controller is built from (shared with :mod:`stewart_fapc.loop.twin`):
    ``(trajectory, control, reference, feedforward, fan_ranges, force_limit)``, the reference
    trajectory checked against the stroke limits over ``duration`` (default the scenario's), the
    control parameters (:func:`resolve_predictor_delay`), its TickTable, the feedforward table
    (None when off), the FAN ranges from the reference (None where the preset sets them) and
    the force limit K_sv U_max (N)."""
    duration = scenario.duration if duration is None else float(duration)
    step = plant_time_step(scenario)
    trajectory = trajectories.make_reference(scenario)
    trajectories.validate_reference(trajectory, duration, step=min(step, 1e-3))
    control = resolve_predictor_delay(scenario)
    h = control.period
    reference = trajectories.tick_table(trajectory, h, duration)
    feedforward = None
    if control.feedforward != "none":  # issue 18: u_ff of the nominal model, per tick
        feedforward = FeedforwardTable(trajectory, h, duration, feedforward_model(scenario))
        if control.payload_estimate.method != "none":  # u_ff(m^), m^ estimated online
            from stewart_fapc.control.blocks.payload_estimate import PayloadAdaptiveFeedforward

            feedforward = PayloadAdaptiveFeedforward(trajectory, h, duration, scenario)
    # FAN normalisation from the reference only where the preset leaves it open (note §14.6).
    fan_ranges = (fan_ranges_from_reference(reference, duration, h)
                  if control.fan.stroke_range is None or control.fan.rate_range is None else None)
    force_limit = scenario.actuator.spool_constant * scenario.actuator.valve_limit
    return trajectory, control, reference, feedforward, fan_ranges, force_limit


def _build(scenario, duration, log_plant_rate, meshcat, compensator, fused,
           stop_on_divergence=False, wire_ideal=True) -> ClosedLoop:
    step = plant_time_step(scenario)
    trajectory, control, reference, feedforward, fan_ranges, force_limit = controller_inputs(
        scenario, duration)
    h = control.period
    if fused is None:
        fused = compensator is None or isinstance(compensator, str)

    builder = DiagramBuilder()
    engine = add_platform_engine(builder, scenario, h)
    handles = add_controller(builder, control, scenario.controller,
                             scenario.compensator if compensator is None else compensator,
                             force_limit=force_limit, fan_ranges=fan_ranges,
                             reference=reference, fused=fused,
                             feedforward=feedforward)
    # The LVDT samples first (t_k - 3 lead), before the fused controller (t_k - 2 lead),
    # the chain's command hold (t_k - lead) and the DAC (t_k - lead / 2). Ideal ones are
    # wires where that changes nothing: the fused controller holds u[k] itself, and the
    # plant does not step in [t_k - 3 lead, t_k) (MuJoCo steps at t_k only).
    sensors, systems = scenario.sensors, {}
    wire = wire_ideal and handles.hold is None and (engine.name == "mujoco"
                                                    or step > 3 * DEFAULT_LEAD)
    if wire and sensors.stroke_noise == 0 and sensors.stroke_resolution == 0 \
            and sensors.delay_ticks == 0:
        measured_port = engine.stroke
    else:
        lvdt = systems["stroke_sensor"] = builder.AddNamedSystem(
            "stroke_sensor", StrokeSensor(sensors, h, lead=3 * DEFAULT_LEAD))
        builder.Connect(engine.stroke, lvdt.GetInputPort("true_stroke"))
        measured_port = lvdt.GetOutputPort("measured_stroke")
    if wire and sensors.dac_resolution == 0:
        dac = builder.AddNamedSystem("valve_gain",
                                     Gain(1.0 / scenario.actuator.spool_constant, NUM_LEGS))
        builder.Connect(handles.command, dac.get_input_port())
        valve_port = dac.get_output_port()
    else:
        dac = systems["valve_driver"] = builder.AddNamedSystem("valve_driver", ValveDriver(
            scenario.actuator.spool_constant, sensors.dac_resolution, period=h,
            lead=DEFAULT_LEAD / 2))
        builder.Connect(handles.command, dac.GetInputPort("control_force"))
        valve_port = dac.GetOutputPort("valve_command")
    builder.Connect(measured_port, handles.measured_stroke)
    builder.Connect(valve_port, engine.input_port)

    ports = {
        "true_stroke": engine.stroke,
        "true_rate": engine.stroke_rate,
        "measured_stroke": measured_port,
        "valve_command": valve_port,
        "plant_state": engine.plant_state,
        "stroke_acceleration": engine.stroke_acceleration,
        **engine.hydraulics,  # the servo valve's pressures, spool and clamp flags
    }
    for name in ("desired_stroke", "desired_rate", "desired_acceleration"):
        ports[name] = handles.reference_source.GetOutputPort(name)
    logged = {**ports, **handles.logged}  # the fused controller's slices of its held signals
    if stop_on_divergence:
        # Checks at t_k - 2.5 lead: after the LVDT's sample, before any controller reads it.
        systems["divergence_monitor"] = add_divergence_monitor(
            builder, ports, h, default_error_limit(scenario.geometry), lead=2.5 * DEFAULT_LEAD)
    if log_plant_rate:
        systems["plant_rate_logger"] = LogVectorOutput(engine.stroke_rate, builder, step)
    if meshcat is not None:
        if engine.scene_graph is None:
            raise ValueError(f"meshcat: a live view needs the Drake engine (plant.engine is "
                             f"{engine.name!r}); replay the run with views.animation.replay")
        from pydrake.geometry import MeshcatVisualizer

        MeshcatVisualizer.AddToBuilder(builder, engine.scene_graph, meshcat)
    loggers = add_tick_loggers(builder, logged, h)
    diagram = builder.Build()
    diagram.set_name(f"stewart_fapc[{scenario.controller}, {handles.compensator}, "
                     f"{engine.name}]")
    return ClosedLoop(diagram=diagram, scenario=scenario, engine=engine, controller=handles,
                      trajectory=trajectory, loggers=loggers,
                      systems=systems)
