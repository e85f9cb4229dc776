"""The online payload estimate feeding the feedforward: its tables and its block.

* :func:`payload_regressor_model`: the feedforward model with the payload moved by
  ``delta`` kg (moments scaled with the mass, as the robustness study's payload factor).
* :class:`PayloadAdaptiveFeedforward`: the tables u_ff(m_n) and phi = d u_ff / d m on the
  ticks of a known reference, and the law
  (:class:`~stewart_fapc.control.laws.payload_estimate.PayloadEstimator`); the fused
  :class:`~stewart_fapc.control.blocks.digital_controller.DigitalController` takes it as
  its ``feedforward`` and keeps m^ in a discrete state of its own (output
  ``payload_estimate``, kg): u_ff(m^[k]) is used at tick k, m^[k+1] follows from u[k].
  The fused kernel is unchanged: it receives u_ff(m^[k]) as any feedforward.
* :class:`PayloadEstimatorBlock`: the same law as a LeafSystem for a diagram of blocks.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from stewart_fapc.control.blocks.feedforward import FeedforwardTable, feedforward_model
from stewart_fapc.control.laws.payload_estimate import PayloadEstimator, payload_regressor
from stewart_fapc.systems import LeafSystem

REGRESSOR_DELTA = 100.0  # kg: phi from u_ff(m_n + delta) - u_ff(m_n) (exact: u_ff affine in m)


def payload_regressor_model(scenario, delta: float = REGRESSOR_DELTA):
    """The feedforward model of ``scenario`` with its payload ``delta`` kg heavier, its
    principal moments times (m_n + delta) / m_n (none added for m_n = 0: a point mass)."""
    nominal = scenario.control.feedforward_model
    mass = float(nominal.payload_mass)
    factor = (mass + delta) / mass if mass > 0 else 1.0
    heavier = dataclasses.replace(nominal, payload_mass=mass + delta,
                                  payload_inertia=[factor * float(m)
                                                   for m in nominal.payload_inertia])
    control = dataclasses.replace(scenario.control, feedforward_model=heavier)
    return feedforward_model(dataclasses.replace(scenario, control=control))


class PayloadAdaptiveFeedforward:
    """u_ff(m^) = u_ff(m_n) + (m^ - m_n) phi on the ticks of a pose trajectory, and the law.

    Args: ``trajectory`` (a pose reference of :mod:`stewart_fapc.loop.trajectories`),
    ``period`` h (s), ``duration`` (s), ``scenario`` (its ``control.feedforward_model`` and
    ``control.payload_estimate``).
    """

    def __init__(self, trajectory, period: float, duration: float, scenario):
        params = scenario.control.payload_estimate
        nominal_mass = float(scenario.control.feedforward_model.payload_mass)
        self.nominal = FeedforwardTable(trajectory, period, duration, feedforward_model(scenario))
        heavier = FeedforwardTable(trajectory, period, duration,
                                   payload_regressor_model(scenario))
        self.regressors = payload_regressor(self.nominal.forces, heavier.forces, nominal_mass,
                                            nominal_mass + REGRESSOR_DELTA)
        self._heavier, self.period = heavier, float(period)
        scale = getattr(params, "acceleration_scale", None)
        self.law = PayloadEstimator(params.time_constant, params.mass_bounds, nominal_mass,
                                    period, acceleration_scale=scale)
        # x_d'' (m/s^2 per leg) on the same ticks, for the acceleration normalisation.
        self.accelerations = None
        if scale is not None:
            self.accelerations = np.asarray(trajectory(self.nominal.times, check=False)[2],
                                            dtype=float)
        initial = nominal_mass if params.initial_mass is None else params.initial_mass
        self.initial_payload = self.law.check_initial(initial)

    def regressor(self, t) -> np.ndarray:
        """phi at the tick nearest to t, N/kg per leg."""
        k = int(round(float(t) / self.period))
        if 0 <= k < len(self.regressors):
            return self.regressors[k]
        return payload_regressor(self.nominal(t), self._heavier(t), self.law.nominal_mass,
                                 self.law.nominal_mass + REGRESSOR_DELTA)

    def force(self, payload_mass: float, t) -> np.ndarray:
        """u_ff(m^) at the tick of t, N per leg."""
        return self.law.feedforward(payload_mass, self.nominal(t), self.regressor(t))

    def desired_acceleration(self, t):
        """x_d'' at the tick nearest to t (m/s^2 per leg); None without the normalisation."""
        if self.accelerations is None:
            return None
        k = int(round(float(t) / self.period))
        if 0 <= k < len(self.accelerations):
            return self.accelerations[k]
        _, _, acceleration = self.nominal.trajectory(float(k * self.period), check=False)
        return np.asarray(acceleration, dtype=float)

    def payload_step(self, payload_mass: float, t, control_force, feedforward_force) -> float:
        """m^[k+1], kg, from m^[k], u[k] and the u_ff(m^[k]) used at the tick of t."""
        return self.law.step(payload_mass, control_force, feedforward_force, self.regressor(t),
                             where=f"at t = {float(t):.6g} s",
                             desired_acceleration=self.desired_acceleration(t)).payload_mass


class PayloadEstimatorBlock(LeafSystem):
    """The payload estimate (control.laws.payload_estimate) as a discrete LeafSystem.

    Ports (size 6 unless noted):
        input  ``control_force``: u[k], N.
        input  ``nominal_feedforward_force``: u_ff(m_n), N.
        input  ``payload_regressor``: phi, N/kg.
        input  ``desired_acceleration``: x_d'', m/s^2 (only with the law's ``acceleration_scale``).
        output ``payload_estimate`` (1): m^[k], kg (state).
        output ``feedforward_force``: u_ff(m^[k]) = u_ff(m_n) + (m^ - m_n) phi, N.

    One update per ``period`` at t_k + ``offset``: m^ <- step(m^, u, u_ff(m^), phi).
    Args: ``law`` (a :class:`PayloadEstimator`), ``initial_mass`` kg, ``offset`` s.
    """

    __slots__ = ()

    def __init__(self, law: PayloadEstimator, initial_mass: float, offset: float = 0.0):
        super().__init__()
        self.law = law
        self._state = self.DeclareDiscreteState([law.check_initial(initial_mass)])
        self._inputs = {name: self.DeclareVectorInputPort(name=name, size=6) for name in
                        ("control_force", "nominal_feedforward_force", "payload_regressor")
                        + (("desired_acceleration",) if law.acceleration_scale is not None
                           else ())}
        self.DeclareStateOutputPort("payload_estimate", self._state)
        self.DeclareVectorOutputPort(name="feedforward_force", size=6, calc=self._calc_force,
                                     prerequisites_of_calc={self.xd_ticket(),
                                                            self.all_input_ports_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=law.period, offset_sec=offset,
                                                update=self._update)

    def _mass(self, context) -> float:
        return float(context.get_discrete_state(self._state).value()[0])

    def _force(self, context) -> np.ndarray:
        return self.law.feedforward(self._mass(context),
                                    self._inputs["nominal_feedforward_force"].Eval(context),
                                    self._inputs["payload_regressor"].Eval(context))

    def _calc_force(self, context, output) -> None:
        output.SetFromVector(self._force(context))

    def _update(self, context, discrete_state) -> None:
        try:
            result = self.law.step(self._mass(context),
                                   self._inputs["control_force"].Eval(context),
                                   self._force(context),
                                   self._inputs["payload_regressor"].Eval(context),
                                   where=f"at t = {context.get_time():.6g} s",
                                   desired_acceleration=(
                                       self._inputs["desired_acceleration"].Eval(context)
                                       if "desired_acceleration" in self._inputs else None))
        except ValueError as error:
            raise RuntimeError(f"{self.get_name()}: {error}") from error
        discrete_state.set_value(self._state, [result.payload_mass])


__all__ = ["PayloadAdaptiveFeedforward", "PayloadEstimatorBlock", "REGRESSOR_DELTA",
           "payload_regressor_model"]
