"""The safety supervisor block and the pose-to-stroke reference, between cueing and controller.

::

    washout pose_offset ─► SafetySupervisor ─► PoseReference (inverse kinematics) ─► controller
    receiver telemetry_age ─┘   ▲ run_request (the runner: 1 run, 0 park)

:class:`SafetySupervisor` runs :func:`~stewart_fapc.live.supervisor_law.supervise`
once per tick (a periodic unrestricted update at t_k - ``lead``, before the
controller's t_k - 2 lead... see :mod:`stewart_fapc.live.diagram` for the order)
and keeps its :class:`~stewart_fapc.live.supervisor_law.SupervisorState` as
abstract state. :class:`PoseReference` maps the commanded pose, rate and
acceleration to the actuator references by inverse kinematics with analytic
rates (x_d = L(q) - L_home, x_d' = J q', x_d'' = J q'' + J' q';
:func:`stewart_fapc.platform.kinematics.leg_motion`), as the simulated loop's
trajectories do.
"""

from __future__ import annotations

import numpy as np

from stewart_fapc.live import supervisor_law as law
from stewart_fapc.live.kernels import PoseReferenceKernel, SupervisorKernels
from stewart_fapc.platform import kinematics
from stewart_fapc.systems import LeafSystem


# The supervisor's output ports, in the order of their discrete state groups (after the law's).
OUTPUTS = ("pose", "pose_rate", "pose_acceleration", "supervisor_mode", "cue_weight",
           "feedforward_rate", "feedforward_acceleration")


def parked_offset(geometry, margin: float) -> np.ndarray:
    """The parked pose offset from neutral (6,): pure heave down until every leg is at
    ``stroke_lower + margin`` (m); bisection on the heave, to 1e-9 m."""
    home = kinematics.home_pose(geometry)
    target = geometry.stroke_lower + float(margin)
    low, high = -(geometry.stroke_upper - geometry.stroke_lower) * 2.0, 0.0

    def stroke(w):
        return float(np.min(kinematics.strokes(home + [0, 0, w, 0, 0, 0], geometry, check=False)))

    if not stroke(low) < target < stroke(high):
        raise ValueError(f"supervisor.park_margin: no parked heave puts the legs at {target} m")
    while high - low > 1e-9:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stroke(middle) < target else (low, middle)
    return np.array([0.0, 0.0, 0.5 * (low + high), 0.0, 0.0, 0.0])


class SafetySupervisor(LeafSystem):
    """The safety supervisor (:mod:`stewart_fapc.live.supervisor_law`).

    Input ports:

    * ``pose_cue`` (6, m and rad): the cueing's pose offset from neutral;
    * ``telemetry_age`` (1, s): since the newest valid telemetry packet;
    * ``run_request`` (1): > 0.5 run, otherwise park.

    Output ports (the state after the tick's update):

    * ``pose`` (6, m and rad): the commanded absolute pose q = neutral + dq;
    * ``pose_rate`` (6, m/s and rad/s), ``pose_acceleration`` (6, m/s^2 and rad/s^2);
    * ``supervisor_mode`` (1): the mode number (``law.MODE_NAMES``);
    * ``cue_weight`` (1): the cue weight w;
    * ``feedforward_rate`` (6, m/s and rad/s), ``feedforward_acceleration`` (6, m/s^2 and
      rad/s^2): the commanded pose's rate and acceleration for the inverse-dynamics
      feedforward, analytic along the quintic blends (soft start, return, park), else the
      limiter's (:func:`~stewart_fapc.live.motion_limits.feedforward_motion`).

    ``interventions`` lists every :class:`~stewart_fapc.live.supervisor_law.Intervention`
    of the run (reset by :meth:`set_initial_state`).
    """

    __slots__ = ()

    def __init__(self, params: law.SupervisorParams, geometry, lead: float = 4e-5):
        super().__init__()
        law.check_params(params)
        self.params, self.geometry = params, geometry
        self.neutral = kinematics.home_pose(geometry)
        self.parked = parked_offset(geometry, params.park_margin)
        self.stroke_limits = (geometry.stroke_lower, geometry.stroke_upper)
        self._home_lengths = kinematics.home_lengths(geometry)
        # The law's stroke test and limiter, compiled (bit-identical here; live.kernels).
        self.kernels = SupervisorKernels(geometry, self.neutral, self._home_lengths)
        self.interventions = []
        self._last = None  # (state vector bytes, SupervisorState) of the last update
        period = float(params.period)
        self._cue = self.DeclareVectorInputPort(name="pose_cue", size=6)
        self._age = self.DeclareVectorInputPort(name="telemetry_age", size=1)
        self._run = self.DeclareVectorInputPort(name="run_request", size=1)
        # The law's state (law.STATE_SIZE), then one group per output (the tick's outputs,
        # written by the update): every output is a state output port (no Python when read).
        self._state = self.DeclareDiscreteState(self._initial())
        initial = self._initial_outputs()
        self._groups = {name: self.DeclareDiscreteState(initial[name]) for name in OUTPUTS}
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=period - lead,
                                                update=self._update)
        for name in OUTPUTS:
            self.DeclareStateOutputPort(name, self._groups[name])

    def _initial(self) -> np.ndarray:
        return law.state_to_vector(law.initial_state(self.parked))

    def _initial_outputs(self) -> dict:
        """The outputs before the first update: the parked pose, at rest, mode PARKED, w = 0."""
        state = law.initial_state(self.parked)
        return {"pose": state.pose + self.neutral, "pose_rate": state.rate.copy(),
                "pose_acceleration": np.zeros(6), "supervisor_mode": np.array([float(state.mode)]),
                "cue_weight": np.zeros(1), "feedforward_rate": np.zeros(6),
                "feedforward_acceleration": np.zeros(6)}

    def set_initial_state(self, context) -> None:
        """At rest at the parked pose (own or root context); clears ``interventions``."""
        context = self._own(context, mutable=True)
        context.SetDiscreteState(self._state, self._initial())
        self._last = None
        for name, value in self._initial_outputs().items():
            context.SetDiscreteState(self._groups[name], value)
        self.interventions.clear()

    def _own(self, context, mutable=False):
        try:
            self.ValidateContext(context)
            return context
        except (RuntimeError, ValueError):
            return (self.GetMyMutableContextFromRoot(context) if mutable
                    else self.GetMyContextFromRoot(context))

    def strokes_of(self, offset) -> np.ndarray:
        """Strokes (m) of the pose offset(s) ``offset`` (6,) or (N, 6) from neutral."""
        return (kinematics.inverse_kinematics(self.neutral + offset, self.geometry, check=False)
                - self._home_lengths)

    def _decoded(self, vector) -> law.SupervisorState:
        """``law.state_from_vector(vector)``, decoded once: the state this block's last update
        wrote is kept with its vector's bytes and reused while a context holds exactly that
        vector (the decode, a 16-field dataclass, was a sixth of the supervisor's tick)."""
        key = vector.tobytes()
        last = self._last
        if last is not None and last[0] == key:
            return last[1]
        return law.state_from_vector(vector)

    def _update(self, context, discrete_state) -> None:
        current = self._decoded(context.get_discrete_state(self._state).value())
        t = context.get_time()
        tick_time = self.params.period * round(t / self.params.period)
        new, output, events = law.supervise(
            self.params, current, tick_time, self._cue.Eval(context),
            float(self._age.Eval(context)[0]), bool(self._run.Eval(context)[0] > 0.5),
            self.parked, self.strokes_of, self.stroke_limits, kernels=self.kernels)
        self.interventions.extend(events)
        groups, put = self._groups, discrete_state.set_value
        vector = law.state_to_vector(new)
        put(self._state, vector)
        self._last = (vector.tobytes(), new)
        put(groups["pose"], new.pose + self.neutral)
        put(groups["pose_rate"], new.rate)
        put(groups["pose_acceleration"], output.acceleration)
        put(groups["supervisor_mode"], [float(new.mode)])
        put(groups["cue_weight"], [output.weight])
        put(groups["feedforward_rate"], output.feedforward_rate)
        put(groups["feedforward_acceleration"], output.feedforward_acceleration)

    def mode(self, context) -> int:
        """The current mode (own or root context)."""
        return int(round(self._own(context).get_discrete_state(self._state).value()[0]))


class PoseReference(LeafSystem):
    """Actuator references from the supervisor's pose trajectory sample.

    Inputs ``pose`` (6, m and rad), ``pose_rate`` (6), ``pose_acceleration`` (6) of
    tick k. The supervisor's trajectory is a discrete double integrator
    (q[k] = q[k-1] + h q'[k], q'[k] = q'[k-1] + h q''[k]), so q[k-1] and q[k-2]
    follow from the inputs, and the references are the exact backward differences
    of the leg lengths along it: x_d = L(q[k]) - L_home, x_d' = (L(q[k]) - L(q[k-1])) / h,
    x_d'' = (L(q[k]) - 2 L(q[k-1]) + L(q[k-2])) / h^2 (one inverse kinematics of three
    poses; they equal J q' and J q'' + J' q' to O(h)).
    Outputs ``desired_stroke`` (6, m from the home stroke), ``desired_rate`` (6, m/s),
    ``desired_acceleration`` (6, m/s^2).
    """

    __slots__ = ()

    def __init__(self, geometry, period: float):
        super().__init__()
        self.geometry, self.period = geometry, float(period)
        self.home_lengths = kinematics.home_lengths(geometry)
        self._kernel = PoseReferenceKernel(geometry, self.period, self.home_lengths)
        self._inputs = [self.DeclareVectorInputPort(name=name, size=6)
                        for name in ("pose", "pose_rate", "pose_acceleration")]
        cache = self.declare_cache("leg motion", self._calc_motion,
                                   prerequisites_of_calc={self.all_input_ports_ticket()})
        self._cache = cache
        for index, name in enumerate(("desired_stroke", "desired_rate", "desired_acceleration")):
            self.DeclareVectorOutputPort(
                name, 6, lambda context, out, index=index: out.SetFromVector(
                    self.eval_cache(self._cache, context)[index]),
                prerequisites_of_calc={self.cache_ticket(cache)})

    def _calc_motion(self, context, value) -> None:
        pose, rate, acceleration = self._inputs
        # reference_from_pose, compiled (bit-identical here: live.kernels)
        value.set_value(self._kernel(pose.Eval(context), rate.Eval(context),
                                     acceleration.Eval(context)))


def reference_from_pose(q, qd, qdd, h, geometry, home_lengths):
    """(x_d, x_d', x_d'') of :class:`PoseReference` (its docstring)."""
    q1 = q - h * qd
    q2 = q1 - h * (qd - h * qdd)
    lengths = kinematics.inverse_kinematics(np.vstack([q, q1, q2]), geometry, check=False)
    return (lengths[0] - home_lengths, (lengths[0] - lengths[1]) / h,
            (lengths[0] - 2.0 * lengths[1] + lengths[2]) / (h * h))


__all__ = ["PoseReference", "SafetySupervisor", "parked_offset", "reference_from_pose"]
