"""The inverse-dynamics feedforward of the live loop, fed by the supervisor's commanded motion.

::

    SafetySupervisor pose, feedforward_rate, feedforward_acceleration ─► LiveFeedforward
        ─► feedforward_force ─► DigitalController (its input port of that name)
    DigitalController control_force ─► LiveFeedforward (with the payload estimate only)

In ``simulate`` the feedforward is a table over the reference known in advance
(:class:`~stewart_fapc.control.blocks.feedforward.FeedforwardTable`); live, the reference
is the supervisor's, one tick at a time, so :class:`LiveFeedforward` evaluates u_ff =
:func:`~stewart_fapc.control.laws.feedforward.inverse_dynamics_forces` of the nominal
model (:func:`~stewart_fapc.control.blocks.feedforward.feedforward_model`; evaluated by its
compiled one-pose twin :class:`~stewart_fapc.control.laws.feedforward_kernel.OnePoseInverseDynamics`,
equal to rounding and 12x cheaper, so a tick stays inside its period) on the
supervisor's commanded pose and its rate and acceleration at tick k (Dasgupta &
Mruthyunjaya 1998; Tsai 2000; the law's docstring). The rate and acceleration are the
analytic derivatives of the supervisor's quintic blends where it has them (the return to
neutral, the soft start, the park) and the limiter's backward differences on the live
cue (:func:`~stewart_fapc.live.motion_limits.feedforward_motion`).

With ``control.payload_estimate`` on, the block also keeps the payload estimate m^
(:class:`~stewart_fapc.control.laws.payload_estimate.PayloadEstimator`, Ioannou & Sun
1996 Eq. 4.3.35 with projection) as its discrete state: u_ff(m^) = u_ff(m_n) + (m^ - m_n)
phi with phi = (u_ff(m_n + delta) - u_ff(m_n)) / delta (exact: u_ff is affine in m), and
after the controller's tick (at t_k - ``lead`` / 2) m^[k+1] from u[k] and the u_ff(m^[k])
it used, as :class:`~stewart_fapc.control.blocks.payload_estimate.PayloadAdaptiveFeedforward`
does in the fused controller of a simulation.
"""

from __future__ import annotations

import numpy as np

from stewart_fapc.control.blocks.feedforward import feedforward_model
from stewart_fapc.control.blocks.payload_estimate import REGRESSOR_DELTA, payload_regressor_model
from stewart_fapc.control.laws.feedforward_kernel import OnePoseInverseDynamics
from stewart_fapc.platform import kinematics
from stewart_fapc.control.laws.payload_estimate import PayloadEstimator, payload_regressor
from stewart_fapc.systems import LeafSystem

MOTION_INPUTS = ("pose", "pose_rate", "pose_acceleration")


class LiveFeedforward(LeafSystem):
    """u_ff of the nominal model on the supervisor's commanded motion (module docstring).

    Input ports: ``pose`` (6, m and rad, absolute, Bryant), ``pose_rate`` (6, m/s and
    rad/s), ``pose_acceleration`` (6, m/s^2 and rad/s^2); with the payload estimate also
    ``control_force`` (6, N: the controller's held u[k]).

    Output ports: ``feedforward_force`` (6, N per leg, positive pushing the leg longer);
    with the payload estimate ``payload_estimate`` (1, kg: m^, the state).

    Args: ``scenario`` (its ``control.feedforward_model``, ``control.payload_estimate``,
    geometry and inertia), ``lead`` (s: the estimate updates at t_k - lead / 2).
    """

    __slots__ = ()

    def __init__(self, scenario, lead: float):
        super().__init__()
        control = scenario.control
        self.model = feedforward_model(scenario)
        self._forces = OnePoseInverseDynamics(self.model)  # compiled: ~0.1 ms, not 1.3 ms a tick
        self.law = None
        period = float(control.period)
        self._inputs = [self.DeclareVectorInputPort(name=name, size=6) for name in MOTION_INPUTS]
        motion = {self.input_port_ticket(port.get_index()) for port in self._inputs}
        if control.payload_estimate.method != "none":
            params = control.payload_estimate
            self.heavier = payload_regressor_model(scenario)
            self._heavier_forces = OnePoseInverseDynamics(self.heavier)
            nominal = float(control.feedforward_model.payload_mass)
            self.law = PayloadEstimator(params.time_constant, params.mass_bounds, nominal, period,
                                        acceleration_scale=params.acceleration_scale)
            self.geometry = scenario.geometry
            initial = nominal if params.initial_mass is None else params.initial_mass
            self.initial_payload = self.law.check_initial(initial)
            self._force_input = self.DeclareVectorInputPort(name="control_force", size=6)
            self._mass = self.DeclareDiscreteState([self.initial_payload])
            self.DeclareStateOutputPort("payload_estimate", self._mass)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period,
                                                    offset_sec=period - 0.5 * lead,
                                                    update=self._update)
        if self.law is None:  # u_ff straight from the motion: one Python callback per tick
            self.DeclareVectorOutputPort(name="feedforward_force", size=6,
                                         calc=self._calc_nominal_force,
                                         prerequisites_of_calc=motion)
            return
        self._cache = self.declare_cache("nominal u_ff and regressor", self._calc_nominal,
                                         prerequisites_of_calc=motion)
        self.DeclareVectorOutputPort(name="feedforward_force", size=6, calc=self._calc_force,
                                     prerequisites_of_calc={self.cache_ticket(self._cache),
                                                            self.xd_ticket()})

    def _calc_nominal_force(self, context, output) -> None:
        output.SetFromVector(self._at_time(context, self._motion_forces))

    def _calc_nominal(self, context, value) -> None:
        value.set_value(self._at_time(context, self._nominal_and_regressor))

    def _at_time(self, context, function):
        """``function(context)``, its ValueError re-raised naming this block and the time."""
        try:
            return function(context)
        except ValueError as error:
            raise RuntimeError(f"{self.get_name()} at t = {context.get_time():.6g} s: "
                               f"{error}") from error

    def _motion_forces(self, context) -> np.ndarray:
        """u_ff of the nominal model for the motion inputs (6, N)."""
        q, qd, qdd = (port.Eval(context) for port in self._inputs)
        return self._forces(q, qd, qdd)

    def _nominal_and_regressor(self, context) -> tuple:
        """(u_ff, the payload regressor, x_d'' per leg or None), the payload estimate's inputs."""
        q, qd, qdd = (port.Eval(context) for port in self._inputs)
        force = self._forces(q, qd, qdd)
        regressor = payload_regressor(force, self._heavier_forces(q, qd, qdd),
                                      self.law.nominal_mass, self.law.nominal_mass + REGRESSOR_DELTA)
        legs = None
        if self.law.acceleration_scale is not None:  # x_d'' per leg, for m_s^2
            legs = kinematics.leg_motion(q, qd, qdd, self.geometry, check=False)[2]
        return force, regressor, legs

    def payload(self, context) -> float:
        """m^ in ``context`` (this system's), kg."""
        return float(context.get_discrete_state(self._mass).value()[0])

    def _force(self, context) -> np.ndarray:
        force, regressor, _ = self.eval_cache(self._cache, context)
        return self.law.feedforward(self.payload(context), force, regressor)

    def _calc_force(self, context, output) -> None:
        output.SetFromVector(self._force(context))

    def set_initial_state(self, context) -> None:
        """m^ = its initial value (``payload_estimate.initial_mass``) in this system's context."""
        if self.law is not None:
            context.SetDiscreteState(self._mass, [self.initial_payload])

    def _update(self, context, discrete_state) -> None:
        _, regressor, legs = self.eval_cache(self._cache, context)
        try:
            step = self.law.step(self.payload(context), self._force_input.Eval(context),
                                 self._force(context), regressor,
                                 where=f"at t = {context.get_time():.6g} s",
                                 desired_acceleration=legs)
        except ValueError as error:
            raise RuntimeError(f"{self.get_name()}: {error}") from error
        discrete_state.set_value(self._mass, [step.payload_mass])


__all__ = ["LiveFeedforward", "MOTION_INPUTS"]
