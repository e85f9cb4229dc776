"""The live closed loop: telemetry -> washout -> supervisor -> controller -> plant or rig.

::

    TelemetryReceiver ─► classical washout ─► SafetySupervisor ─► PoseReference ─► controller
     (UDP, validated)     (1 ms, discrete)    ▲ telemetry_age        (IK)           │ u[k]
                                              ▲ run_request (the runner)             ▼
    measured stroke ◄── plant engine (in process) or RigInterface (UDP) ◄── valve_command (u / K_sv)

With ``control.feedforward`` 'inverse-dynamics' a
:class:`~stewart_fapc.live.feedforward.LiveFeedforward` takes the supervisor's pose and its
analytic rate and acceleration and feeds u_ff to the controller's ``feedforward_force``
input (evaluated when the controller reads it, at t_k - 2 L; the payload estimate, if on,
steps at t_k - L/2).

The controller, the DAC gain and the plant engine are those of
:func:`stewart_fapc.loop.diagram.build_closed_loop` (the fused
:class:`~stewart_fapc.control.blocks.digital_controller.DigitalController` with its
reference inputs wired, an ideal sensor and DAC); the plant engine may be replaced
by a :class:`~stewart_fapc.live.rig.RigInterface` with the same ports, and nothing
else changes. Events of one tick, in sim time (lead L = 1e-5 s):

* t_{k-1}: the receiver reads the socket, stamping the sample t_{k-1} + L (the washout's
  step at t_{k-1}, simultaneous, still sees the sample before; its step at t_{k-1} + h/2
  sees it; it read at t_{k-1} + L, one simulator step per tick more, until December 2026);
* t_{k-1} + j h / 2 (j = 0, 1): the washout's steps (its period h / 2);
* t_k - 4 L: the supervisor; t_k - 3 L: the rig interface reads the strokes;
* t_k - 2 L: the controller; t_k - L/4: the rig interface sends the command;
* t_k: the loggers, then the plant's step with U_A[k].

The pacing runner (:mod:`stewart_fapc.live.runner`) advances one tick at a time,
to t_k - L/8, so each wall-clock tick reads the telemetry, computes and sends u[k].
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Gain

from stewart_fapc.config import schema, validation
from stewart_fapc.control.blocks.controllers import ControllerHandles, add_controller
from stewart_fapc.control.blocks.timing import DEFAULT_LEAD, add_tick_loggers
from stewart_fapc.cueing.washout import add_washout
from stewart_fapc.live.feedforward import LiveFeedforward
from stewart_fapc.live.receiver import TelemetryReceiver
from stewart_fapc.live.supervisor import PoseReference, SafetySupervisor
from stewart_fapc.live.supervisor_law import SupervisorParams
from stewart_fapc.loop.diagram import resolve_predictor_delay
from stewart_fapc.platform.engine import PlatformEngine, add_platform_engine
from stewart_fapc.platform.kinematics import NUM_LEGS

LIVE_SIGNALS = {
    "vehicle_specific_force": ("m/s^2", "specific force of the newest valid telemetry packet"),
    "vehicle_angular_rate": ("rad/s", "angular rate of the newest valid telemetry packet"),
    "telemetry_age": ("s", "time since the newest valid telemetry packet"),
    "telemetry_sequence": ("1", "sequence number of the newest valid telemetry packet"),
    "cue_pose": ("m, rad", "the washout's pose offset (before the supervisor)"),
    "desired_pose": ("m, rad", "the supervisor's commanded pose"),
    "supervisor_mode": ("1", "0 parked, 1 soft start, 2 running, 3 parking"),
    "cue_weight": ("1", "the supervisor's cue weight w"),
    "rig_status": ("1", "rig link: 0 ok, 1 holding (no strokes this tick), 2 parked"),
    "feedforward_pose_rate": ("m/s, rad/s", "the commanded pose's rate the feedforward uses"),
    "feedforward_pose_acceleration": ("m/s^2, rad/s^2",
                                      "the commanded pose's acceleration the feedforward uses"),
}
# Where the feedforward's pose rate and acceleration come from (build_live_loop).
FEEDFORWARD_DERIVATIVES = ("analytic", "limiter")


def washout_settings(scenario: schema.Scenario):
    """(WashoutParams, head_position, rotation_centre) of the scenario's washout
    reference, or the defaults when the scenario has another reference."""
    reference = scenario.reference
    if isinstance(reference, schema.WashoutReference):
        return reference.washout, reference.head_position, reference.rotation_centre
    default = schema.WashoutReference()
    return default.washout, default.head_position, default.rotation_centre


@dataclass
class LiveLoop:
    """What :func:`build_live_loop` made (the runner owns the ``Simulator``)."""

    diagram: object
    scenario: schema.Scenario
    engine: PlatformEngine | None  # None with a rig
    controller: ControllerHandles
    receiver: TelemetryReceiver
    supervisor: SafetySupervisor
    rig: object | None = None  # RigInterface
    loggers: dict = field(default_factory=dict)
    feedforward: LiveFeedforward | None = None  # with control.feedforward 'inverse-dynamics'

    @property
    def period(self) -> float:
        """The controller tick h, s."""
        return self.scenario.control.period

    def set_initial_state(self, root_context, initial_stroke=None) -> None:
        """The plant at rest at the parked pose (or the rig's strokes ``initial_stroke``),
        the supervisor parked, the controller from that measured stroke."""
        self.supervisor.set_initial_state(root_context)
        if self.feedforward is not None:
            self.feedforward.set_initial_state(
                self.feedforward.GetMyMutableContextFromRoot(root_context))
        if self.engine is not None:
            self.engine.set_pose(root_context, self.supervisor.neutral + self.supervisor.parked)
            port = self.engine.stroke
            initial_stroke = port.Eval(port.get_system().GetMyContextFromRoot(root_context))
        else:
            self.rig.set_initial_state(root_context, initial_stroke)
        self.controller.set_initial_state(root_context, initial_stroke)


def build_live_loop(scenario: schema.Scenario, telemetry, rig=None, meshcat=None,
                    supervisor: SupervisorParams | None = None,
                    washout_steps: int = 2,
                    feedforward_derivatives: str = "analytic") -> LiveLoop:
    """The live diagram (module docstring). ``telemetry``: the receiver's
    :class:`~stewart_fapc.live.endpoints.UdpEndpoint`; ``rig``: a
    :class:`~stewart_fapc.live.rig.RigInterface` to use instead of the simulated plant;
    ``meshcat``: a live view (Drake engine, no rig); ``supervisor``: its parameters
    (default :class:`SupervisorParams` at the control period); ``washout_steps``: washout
    steps per control tick (its period is h / washout_steps). With ``control.feedforward``
    'inverse-dynamics' a :class:`~stewart_fapc.live.feedforward.LiveFeedforward` feeds the
    controller u_ff on the supervisor's pose and ``feedforward_derivatives``: 'analytic'
    (its ``feedforward_rate`` and ``feedforward_acceleration``, analytic along its blends)
    or 'limiter' (its ``pose_rate`` and ``pose_acceleration``, backward differences); a
    ``control.payload_estimate`` then runs in that block; ``control.delay_compensation``
    'predictor' takes ``sensors.delay_ticks`` where its own is null, as ``simulate`` does."""
    validation.validate_scenario(scenario)
    h = scenario.control.period
    params = supervisor or SupervisorParams(period=h)
    if abs(params.period - h) > 1e-12:
        raise ValueError(f"supervisor.period: {params.period} s is not the control period {h} s")
    washout_params, head, centre = washout_settings(scenario)
    # Two washout steps per tick (not the simulation's 1 ms: each step costs Python),
    # the second of which already sees the sample the receiver read at the tick's start.
    washout_params = schema.replace(washout_params, period=h / washout_steps)
    builder = DiagramBuilder()
    add = builder.AddNamedSystem
    # The receiver reads the socket at t_{k-1}, with the washout's first step of the tick (which
    # sees the sample before, as all simultaneous updates see the pre-update context): one
    # simulator step per tick fewer than at t_{k-1} + L (0.2 ms of the tick, measured). It
    # stamps a packet t_{k-1} + L, the time it read at before (k h + L, the same double), so
    # the telemetry age and every decision on it are unchanged bit for bit.
    receiver = add("telemetry_receiver", TelemetryReceiver(telemetry, h, offset=0.0,
                                                           gravity=washout_params.gravity,
                                                           stamp_lead=DEFAULT_LEAD))
    washout = add_washout(builder, washout_params, head_position=head, rotation_centre=centre)
    guard = add("safety_supervisor", SafetySupervisor(params, scenario.geometry,
                                                      lead=4 * DEFAULT_LEAD))
    ik = add("pose_reference", PoseReference(scenario.geometry, h))
    if feedforward_derivatives not in FEEDFORWARD_DERIVATIVES:
        raise ValueError(f"feedforward_derivatives: one of {list(FEEDFORWARD_DERIVATIVES)}, got "
                         f"{feedforward_derivatives!r}")
    control = resolve_predictor_delay(scenario)
    feedforward = None
    if control.feedforward != "none":  # u_ff online, on the supervisor's motion
        feedforward = add("live_feedforward", LiveFeedforward(scenario, DEFAULT_LEAD))
        # the estimate runs in LiveFeedforward (the controller's needs a table)
        control = schema.replace(control, payload_estimate=schema.replace(
            control.payload_estimate, method="none"))
    fan_ranges = None
    if control.fan.stroke_range is None or control.fan.rate_range is None:
        # No reference known in advance: the stroke and the supervisor's heave rate bound.
        fan_ranges = ([scenario.geometry.stroke_upper] * NUM_LEGS,
                      [max(params.velocity_limit[:3])] * NUM_LEGS)
    force_limit = scenario.actuator.spool_constant * scenario.actuator.valve_limit
    handles = add_controller(builder, control, scenario.controller, scenario.compensator,
                             force_limit=force_limit, fan_ranges=fan_ranges, fused=True)
    dac = add("valve_gain", Gain(1.0 / scenario.actuator.spool_constant, NUM_LEGS))
    connect = builder.Connect
    connect(receiver.GetOutputPort("specific_force"), washout.GetInputPort("specific_force"))
    connect(receiver.GetOutputPort("angular_rate"), washout.GetInputPort("angular_rate"))
    connect(washout.GetOutputPort("pose_offset"), guard.GetInputPort("pose_cue"))
    connect(receiver.GetOutputPort("telemetry_age"), guard.GetInputPort("telemetry_age"))
    builder.ExportInput(guard.GetInputPort("run_request"), "run_request")
    for name in ("pose", "pose_rate", "pose_acceleration"):
        connect(guard.GetOutputPort(name), ik.GetInputPort(name))
    connect(ik.GetOutputPort("desired_stroke"), handles.desired_stroke)
    connect(ik.GetOutputPort("desired_rate"), handles.desired_rate)
    connect(ik.GetOutputPort("desired_acceleration"), handles.desired_acceleration)
    ff_ports = {}
    if feedforward is not None:
        rate, acceleration = (("feedforward_rate", "feedforward_acceleration")
                              if feedforward_derivatives == "analytic"
                              else ("pose_rate", "pose_acceleration"))
        for source, sink in (("pose", "pose"), (rate, "pose_rate"),
                             (acceleration, "pose_acceleration")):
            connect(guard.GetOutputPort(source), feedforward.GetInputPort(sink))
        connect(feedforward.GetOutputPort("feedforward_force"),
                handles.smc.GetInputPort("feedforward_force"))
        ff_ports = {"feedforward_pose_rate": guard.GetOutputPort(rate),
                    "feedforward_pose_acceleration": guard.GetOutputPort(acceleration)}
        if feedforward.law is not None:
            connect(handles.command, feedforward.GetInputPort("control_force"))
            ff_ports["payload_estimate"] = feedforward.GetOutputPort("payload_estimate")
    connect(handles.command, dac.get_input_port())
    engine = None
    if rig is None:
        engine = add_platform_engine(builder, scenario, h)
        stroke, valve_input = engine.stroke, engine.input_port
    else:
        add("rig_interface", rig)
        stroke, valve_input = rig.GetOutputPort("stroke"), rig.GetInputPort("valve_command")
    connect(stroke, handles.measured_stroke)
    connect(dac.get_output_port(), valve_input)

    ports = {"measured_stroke": stroke, "valve_command": dac.get_output_port(),
             "vehicle_specific_force": receiver.GetOutputPort("specific_force"),
             "vehicle_angular_rate": receiver.GetOutputPort("angular_rate"),
             "telemetry_age": receiver.GetOutputPort("telemetry_age"),
             "telemetry_sequence": receiver.GetOutputPort("telemetry_sequence"),
             "cue_pose": washout.GetOutputPort("pose_offset"),
             "desired_pose": guard.GetOutputPort("pose"),
             "supervisor_mode": guard.GetOutputPort("supervisor_mode"),
             "cue_weight": guard.GetOutputPort("cue_weight")}
    for name in ("desired_stroke", "desired_rate", "desired_acceleration"):
        ports[name] = ik.GetOutputPort(name)
    ports.update(ff_ports)
    if rig is not None:
        ports["rig_status"] = rig.GetOutputPort("rig_status")
    if engine is not None:
        ports.update({"true_stroke": engine.stroke, "true_rate": engine.stroke_rate,
                      "plant_state": engine.plant_state,
                      "stroke_acceleration": engine.stroke_acceleration, **engine.hydraulics})
    if meshcat is not None:
        if engine is None or engine.scene_graph is None:
            raise ValueError("meshcat: a live view needs the in-process Drake engine "
                             "(--engine drake, no --rig)")
        from pydrake.geometry import MeshcatVisualizer

        MeshcatVisualizer.AddToBuilder(builder, engine.scene_graph, meshcat)
    loggers = add_tick_loggers(builder, {**ports, **handles.logged}, h)
    diagram = builder.Build()
    diagram.set_name(f"stewart_fapc_live[{scenario.controller}, {handles.compensator}, "
                     f"{'rig' if rig is not None else engine.name}]")
    return LiveLoop(diagram=diagram, scenario=scenario, engine=engine, controller=handles,
                    receiver=receiver, supervisor=guard, rig=rig, loggers=loggers,
                    feedforward=feedforward)


__all__ = ["FEEDFORWARD_DERIVATIVES", "LIVE_SIGNALS", "LiveLoop", "build_live_loop", "washout_settings"]
