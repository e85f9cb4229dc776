"""A slow, bounded online estimate of the payload mass feeding the feedforward (pure numpy).

The inverse-dynamics feedforward (:mod:`stewart_fapc.control.laws.feedforward`) is affine in the payload mass m
when the payload's CoM height and its moments per kg are fixed (the robustness study's
payload factor scales the moments with the mass): every term of the platform's
Newton-Euler wrench is linear in the masses and moments of its bodies, so

    u_ff(m) = u_ff(m_n) + (m - m_n) phi,    phi = d u_ff / d m  (N/kg per leg)

with phi the regressor of one kilogram of payload mapped to the legs through J^-T
(gravity and the payload's inertial and Coriolis loads along the reference). The
payload enters the legs' dynamics linearly: the classical load identification of
Atkeson, An & Hollerbach (1986), Int. J. Robot. Res. 5(3), Eq. 1-6, one parameter here.

The estimate (one scalar m^ for all legs) follows the part of the controller's own
correction r = u[k] - u_ff(m^[k]) (N, per leg: what the feedback and the adaptive terms
add to the feedforward; zero when the feedforward is exact) that lies along phi, by the
normalised gradient with parameter projection (Ioannou & Sun 1996, Robust Adaptive
Control, Eq. 4.3.35 normalised gradient, §4.10.3 projection; discretised by one
forward-Euler step per tick)::

    m^[k+1] = clip(m^[k] + (h / tau) phi^T r / (phi^T phi), m_min, m_max)

If r = (m - m^) phi exactly, the error shrinks by (1 - h / tau) per tick: tau (s) is the
estimate's time constant, chosen slow against the loop (seconds) so that the fast
feedback keeps the tracking and the estimate only moves the mean load into the
feedforward. The clip is the projection onto [m_min, m_max] (the estimate never leaves
it, whatever r is); r of a saturated or diverging loop cannot push it past the bounds.
Any gravity error of the nominal model (e.g. every mass of the model scaled) lies
largely along phi too, so m^ then converges to the payload *as seen by the model*,
which is why the bounds reach past the physical payload range.

**Acceleration normalisation** (``acceleration_scale`` a_n, m/s^2; None: off, the law
above bit for bit). r is also the feedback's answer to the loop's own transient (its
tracking lag, the delay, the ringing), a modelling error that is not along the payload
and grows with the reference's acceleration: on a 0.39 s return to neutral (5.4 m/s^2
per leg) it moved m^ from 500 to 579 kg with the true payload at 500 kg
(docs/payload_estimate.md). Normalising the update by m_s^2 = 1 + n_s^2, n_s =
max_i |x_d,i''| / a_n, bounds the modelling error's effect on the estimate (the
normalising signal of the robust adaptive laws, Ioannou & Sun 1996, ch. 8)::

    m^[k+1] = clip(m^[k] + (h / tau) phi^T r / (phi^T phi (1 + (max_i |x_d,i''| / a_n)^2)),
                   m_min, m_max)

so the estimate learns at its full rate where the reference is quasi-static (there phi is
the payload's weight, whose error persists) and hardly at all during fast moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_fapc.control.laws._validate import positive_scalar, require_finite

PAYLOAD_ESTIMATES = ("none", "gradient")


@dataclass(frozen=True)
class PayloadEstimateStep:
    """One tick of the estimate."""

    payload_mass: float  # m^[k+1], kg
    correction: float  # phi^T r / phi^T phi, kg (the payload error the tick sees)
    clipped: bool  # the projection was active


class PayloadEstimator:
    """The normalised-gradient payload estimate with projection (module docstring).

    Args:
        time_constant: tau, s (h / tau <= 1).
        mass_bounds: (m_min, m_max), kg, 0 <= m_min <= m_max, finite.
        nominal_mass: m_n, the payload of the feedforward's table, kg.
        period: h, s.
        regressor_floor: phi^T phi below this (N/kg)^2 holds the estimate (no direction).
        acceleration_scale: a_n, m/s^2, of the acceleration normalisation (module
            docstring); None: none (the plain normalised gradient).
    """

    def __init__(self, time_constant, mass_bounds, nominal_mass, period,
                 regressor_floor: float = 1e-9, acceleration_scale: float | None = None):
        self.period = positive_scalar(period, "period")
        self.time_constant = positive_scalar(time_constant, "payload_estimate.time_constant")
        if self.period > self.time_constant:
            raise ValueError(f"payload_estimate.time_constant: must be >= the control period "
                             f"h = {self.period} s (h / tau <= 1), got {self.time_constant} s")
        bounds = np.asarray(mass_bounds, dtype=float)
        if bounds.shape != (2,) or not np.all(np.isfinite(bounds)) or not (
                0.0 <= bounds[0] <= bounds[1]):
            raise ValueError(f"payload_estimate.mass_bounds: need [m_min, m_max] kg with "
                             f"0 <= m_min <= m_max, finite; got {list(np.ravel(mass_bounds))}")
        self.lower, self.upper = float(bounds[0]), float(bounds[1])
        self.nominal_mass = positive_scalar(nominal_mass, "feedforward_model.payload_mass",
                                            allow_zero=True)
        self.gain = self.period / self.time_constant
        self.floor = positive_scalar(regressor_floor, "regressor_floor")
        self.acceleration_scale = None if acceleration_scale is None else positive_scalar(
            acceleration_scale, "payload_estimate.acceleration_scale")

    def normalisation(self, desired_acceleration=None, where: str = "") -> float:
        """m_s^2 = 1 + (max_i |x_d,i''| / a_n)^2 (1 without the normalisation), from the
        legs' desired accelerations x_d'' (m/s^2)."""
        if self.acceleration_scale is None:
            return 1.0
        if desired_acceleration is None:
            raise ValueError("payload estimate: acceleration_scale is set, so each step needs "
                             "the desired acceleration")
        n_s = float(np.max(np.abs(require_finite(desired_acceleration,
                                                 "payload estimate: desired acceleration",
                                                 where)))
                    ) / self.acceleration_scale
        return 1.0 + n_s * n_s

    def check_initial(self, mass: float) -> float:
        """The initial estimate m^[0], kg, inside the bounds (else ``ValueError``)."""
        mass = positive_scalar(mass, "payload_estimate.initial_mass", allow_zero=True)
        if not self.lower <= mass <= self.upper:
            raise ValueError(f"payload_estimate.initial_mass: {mass} kg is outside "
                             f"mass_bounds [{self.lower}, {self.upper}] kg")
        return mass

    def feedforward(self, payload_mass: float, nominal_force, regressor) -> np.ndarray:
        """u_ff(m^) = u_ff(m_n) + (m^ - m_n) phi, N per leg."""
        return (np.asarray(nominal_force, dtype=float)
                + (float(payload_mass) - self.nominal_mass) * np.asarray(regressor, dtype=float))

    def step(self, payload_mass: float, control_force, feedforward_force, regressor,
             where: str = "", desired_acceleration=None) -> PayloadEstimateStep:
        """m^[k+1] from m^[k] (kg), u[k] and u_ff(m^[k]) (N per leg), phi[k] (N/kg per leg);
        ``desired_acceleration`` x_d''[k] (m/s^2 per leg) with ``acceleration_scale``."""
        u = require_finite(control_force, "payload estimate: control force", where)
        ff = require_finite(feedforward_force, "payload estimate: feedforward force", where)
        phi = require_finite(regressor, "payload estimate: regressor", where)
        if not u.shape == ff.shape == phi.shape:
            raise ValueError(f"payload estimate: control, feedforward and regressor shapes "
                             f"differ: {u.shape}, {ff.shape}, {phi.shape}")
        norm = float(phi @ phi)
        correction = float(phi @ (u - ff)) / norm if norm > self.floor else 0.0
        if self.acceleration_scale is not None:
            correction = correction / self.normalisation(desired_acceleration, where)
        raw = float(payload_mass) + self.gain * correction
        mass = min(max(raw, self.lower), self.upper)
        return PayloadEstimateStep(mass, correction, mass != raw)


def payload_regressor(force_at_nominal, force_at_other, nominal_mass: float,
                      other_mass: float) -> np.ndarray:
    """phi = (u_ff(m_1) - u_ff(m_n)) / (m_1 - m_n), N/kg: exact, u_ff being affine in m."""
    if not np.isfinite(other_mass - nominal_mass) or other_mass == nominal_mass:
        raise ValueError(f"payload regressor: the two payload masses must differ, got "
                         f"{nominal_mass} and {other_mass} kg")
    return ((np.asarray(force_at_other, dtype=float) - np.asarray(force_at_nominal, dtype=float))
            / (float(other_mass) - float(nominal_mass)))


__all__ = ["PAYLOAD_ESTIMATES", "PayloadEstimateStep", "PayloadEstimator", "payload_regressor"]
