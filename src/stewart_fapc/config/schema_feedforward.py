"""Schema part: the model-based feedforward and the delay predictor (issue 18, items 1 and 3).

Controller-side numbers only (the controller's NOMINAL model, never the true plant).
Imports nothing of the package (the schema layer, tests/test_layout.py).
"""

import dataclasses
from dataclasses import dataclass
from typing import Optional

# control.feedforward: "none" (the default, the paper's controllers) or "inverse-dynamics".
FEEDFORWARDS = ("none", "inverse-dynamics")
# control.delay_compensation: "none" (the default) or "predictor" (Smith-type, nominal model).
DELAY_COMPENSATIONS = ("none", "predictor")


@dataclass
class FeedforwardModel:
    """The payload the inverse-dynamics feedforward assumes, and a factor on its whole model.

    The frame, the legs and the geometry are the platform's design data (the scenario's
    ``inertia`` and ``geometry``); the payload is the uncertain part, so the controller
    keeps its own nominal value here (the paper's 500 kg cockpit).
    """

    payload_mass: float = 500.0  # nominal payload, kg
    payload_com_height: float = 0.45  # its CoM above the {P} origin, m
    # Its principal moments about its CoM (axes of {P}), kg m^2.
    payload_inertia: list[float] = dataclasses.field(default_factory=lambda: [110.0, 110.0, 140.0])
    # Factor on every mass, inertia and the viscous C_A of the feedforward model, -
    # (the robustness study's nominal_scale multiplies it, as it does M_n and C_n).
    scale: float = 1.0


@dataclass
class PredictorParams:
    """The Smith-type predictor's assumed measurement delay."""

    # Known measurement delay d, whole control ticks; None: the scenario's
    # sensors.delay_ticks (which includes the robustness study's extra_delay_ticks).
    delay_ticks: Optional[int] = None
    # Time constant of the first-order low-pass on Psi^ in the model's drive u + Psi^_f, s
    # (0: Psi^ unfiltered). The RPC part of Psi^ switches every tick (the observer's
    # g2); unfiltered it makes the prediction err by ~1 cm (benchmarks/feedforward_predictor.py).
    drive_time_constant: float = 0.1


# control.payload_estimate.method: "none" (the default) or "gradient" (issue 18, item 1's
# option: control.laws.payload_estimate; needs control.feedforward 'inverse-dynamics').
PAYLOAD_ESTIMATES = ("none", "gradient")


@dataclass
class PayloadEstimateParams:
    """A slow, bounded online estimate of the payload mass the feedforward assumes."""

    method: str = "none"  # one of PAYLOAD_ESTIMATES
    # tau, s: the estimate's time constant (normalised gradient, h / tau per tick), >= h.
    time_constant: float = 2.0
    # [m_min, m_max], kg: the projection set. Wider than a 0-1000 kg payload range: an
    # error of the model's own masses (nominal_scale) is seen as payload too.
    mass_bounds: list[float] = dataclasses.field(default_factory=lambda: [0.0, 2500.0])
    # m^(0), kg; None: feedforward_model.payload_mass.
    initial_mass: Optional[float] = None
    # a_n, m/s^2: normalise the update by 1 + (max_i |x_d,i''| / a_n)^2, so that fast moves
    # (whose transient residual is not payload) hardly move the estimate; None: off.
    acceleration_scale: Optional[float] = None
