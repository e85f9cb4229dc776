"""The actual perturbation of the nominal model, from the true plant (note §1.2).

Psi = M_n xddot + C_n xdot - u, with u = K_sv sat(U_A) the force the valve
command asks for (Eq. 11). Evaluated per plant step: the block samples the
true stroke rate and the applied command at every plant step (period
``time_step``, offset 0, the plant's own step times) and outputs, over the
last step [t_{n-1}, t_n]:

    Psi_n = M_n (v_n - v_{n-1}) / dt + C_n v_n - u_{n-1},

where u_{n-1} is the command the plant used on that step. (The plant's SAP
step is implicit in velocity, so v_n is the end-of-step rate.) Compensator
estimates Psi_hat are judged against this signal.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from stewart_fapc.config import NUM_LEGS


class ActualPerturbation(LeafSystem):
    """Inputs ``stroke_rate`` (6, m/s, true), ``valve_command`` (6, V);
    output ``perturbation`` (6, N). State: previous rate and applied force."""

    def __init__(self, nominal_mass, nominal_damping, spool_constant: float, valve_limit: float,
                 time_step: float):
        super().__init__()
        self._mass = np.asarray(nominal_mass, float)
        self._damping = np.asarray(nominal_damping, float)
        self._ksv = float(spool_constant)
        self._limit = float(valve_limit)
        self._dt = float(time_step)
        self._rate_port = self.DeclareVectorInputPort(name="stroke_rate", size=NUM_LEGS)
        self._valve_port = self.DeclareVectorInputPort(name="valve_command", size=NUM_LEGS)
        # State: [v_{n-1} (6), u_{n-1} (6)].
        self._state = self.DeclareDiscreteState(2 * NUM_LEGS)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._dt, offset_sec=0.0, update=self._update)
        self.DeclareVectorOutputPort(
            name="perturbation", size=NUM_LEGS, calc=self._calc,
            prerequisites_of_calc={self.xd_ticket(),
                                   self.input_port_ticket(self._rate_port.get_index())})

    def applied_force(self, valve_command: np.ndarray) -> np.ndarray:
        return self._ksv * np.clip(valve_command, -self._limit, self._limit)

    def set_initial_state(self, context, stroke_rate=None, valve_command=None) -> None:
        """v_{-1} and u_{-1}: the initial rate (default rest) and command (default 0)."""
        rate = np.zeros(NUM_LEGS) if stroke_rate is None else np.asarray(stroke_rate, float)
        force = (np.zeros(NUM_LEGS) if valve_command is None
                 else self.applied_force(np.asarray(valve_command, float)))
        context.SetDiscreteState(self._state, np.concatenate([rate, force]))

    def _update(self, context, discrete_state) -> None:
        u = self.applied_force(self._valve_port.Eval(context))
        discrete_state.set_value(self._state, np.concatenate([self._rate_port.Eval(context), u]))

    def _calc(self, context, output: BasicVector) -> None:
        state = context.get_discrete_state(self._state).get_value()
        v_prev, u_prev = state[:NUM_LEGS], state[NUM_LEGS:]
        v = self._rate_port.Eval(context)
        output.SetFromVector(self._mass * (v - v_prev) / self._dt + self._damping * v - u_prev)
