"""Configuration schema of motion cueing: the classical washout reference.

Part of the schema layer (:mod:`stewart_fapc.config.schema` imports it): typed
dataclasses only, importing nothing of the package.
"""

import math
from dataclasses import dataclass, field

# --------------------------------------------------------------------------
# Motion cueing: the classical washout (stewart_fapc.cueing)
# --------------------------------------------------------------------------

# Built-in vehicle manoeuvres (stewart_fapc.cueing.vehicle): a WashoutReference's
# ``vehicle`` is one of these names or a CSV path.
MANOEUVRES = ("braking", "lane-change", "slalom")
# Centre of the washout's rotations (WashoutReference.rotation_centre).
ROTATION_CENTRES = ("head", "platform")
# Columns of a vehicle-motion CSV: s, m/s^2 (specific force), rad/s (angular rate).
VEHICLE_COLUMNS = ("time", "f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z")
# Cueing algorithms of a WashoutReference (its ``cueing``): the classical washout or the
# model-predictive cueing (stewart_fapc.cueing.mpc).
CUEING_ALGORITHMS = ("classical", "mpc")


@dataclass
class VestibularParams:
    """Vestibular perception model (stewart_fapc.cueing.vestibular), per axis of the head.

    Otolith (Young & Meiry 1968 in the form of Telban & Cardullo 2005, NASA/CR-2005-213747):
    f_hat / f = K (tau_a s + 1) / ((tau_L s + 1)(tau_s s + 1)); semicircular canal with
    adaptation (Telban & Cardullo 2005): w_hat / w = tau_L tau_a s^2 /
    ((tau_a s + 1)(tau_L s + 1)(tau_s s + 1)). Thresholds: Reid & Nahon 1985.
    """

    # Otolith gain K (DC gain), -; lead tau_a, long and short time constants, s.
    otolith_gain: float = 0.4
    otolith_lead: float = 13.2
    otolith_long: float = 5.33
    otolith_short: float = 0.66
    # Canal long (cupula), short and adaptation time constants, s.
    canal_long: float = 5.73
    canal_short: float = 0.005
    canal_adaptation: float = 80.0
    # Perception thresholds of the sensed specific force [x, y, z], m/s^2 ...
    specific_force_threshold: list[float] = field(default_factory=lambda: [0.17, 0.17, 0.28])
    # ... and of the sensed angular rate [roll, pitch, yaw], rad/s (3.0, 3.6, 2.6 deg/s).
    angular_rate_threshold: list[float] = field(
        default_factory=lambda: [math.radians(3.0), math.radians(3.6), math.radians(2.6)])


@dataclass
class MpcParams:
    """Model-predictive motion cueing (stewart_fapc.cueing.mpc): a linear MPC on the vestibular
    model plus the platform's small-angle motion, solved by OSQP through Drake."""

    # MPC step (the cueing rate), s, and horizon, s (a whole number of steps).
    period: float = 0.05
    horizon: float = 3.0
    # True: the vehicle motion over the horizon is known (a recorded drive); False: predicted
    # from the present sample: held constant (prediction_decay 0) or decaying to rest.
    preview: bool = True
    # Without preview: time constant, s, of the predicted return to rest of the vehicle's
    # present f - g e_z and omega, u(t + tau) = u(t) exp(-tau / prediction_decay); 0: held.
    prediction_decay: float = 0.0
    # Box on the platform pose offset from home, [u v w] m and [alpha beta gamma] rad:
    # |offset_i| <= box_i, all at once (a conservative box: its 3^6 corner and edge-centre
    # poses use at most 0.973 of the default geometry's stroke, cueing.mpc.check_box).
    workspace_box: list[float] = field(
        default_factory=lambda: [0.07, 0.07, 0.04, math.radians(9.0), math.radians(9.0),
                                 math.radians(6.0)])
    # Tilt (roll, pitch) rate limit, rad/s (the 3 deg/s threshold), and angle limit, rad.
    tilt_rate_limit: float = math.radians(3.0)
    tilt_angle_limit: float = math.radians(9.0)
    # Weights on the sensed errors (per axis, divided by the threshold squared).
    specific_force_weight: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    angular_rate_weight: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    # Weights on the pose offset [u v w alpha beta gamma] (1/m^2, 1/rad^2), its rate
    # (s^2/m^2, s^2/rad^2), its acceleration (s^4/m^2, s^4/rad^2) and its jerk (the MPC's
    # inputs, held over each step, so the pose reference is C2: s^6/m^2, s^6/rad^2).
    pose_weight: list[float] = field(default_factory=lambda: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0])
    rate_weight: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    acceleration_weight: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1, 1.0, 1.0, 1.0])
    input_weight: list[float] = field(default_factory=lambda: [1.0] * 6)
    # Terminal weight on the pose, its rate and acceleration at the end of the horizon
    # (return to neutral).
    terminal_weight: float = 200.0
    # Fallback after a failed solve: critically damped return to neutral at this frequency, rad/s.
    fallback_frequency: float = 1.0
    # Sample period of the pose reference handed to the closed loop, s.
    output_period: float = 0.01
    # The workspace constraint (cueing.mpc_strokes): "box" (workspace_box, four decoupled
    # programs) or "jacobian" (the six strokes through the leg Jacobian at the present pose,
    # re-linearised every MPC step, one coupled program; workspace_box is then not applied,
    # the tilt angles keep tilt_angle_limit). With "jacobian", the linearised strokes are
    # kept within stroke_use_limit x the stroke limits (-, in (0, 1]): the rest is the
    # margin for the linearisation error.
    stroke_constraint: str = "box"
    stroke_use_limit: float = 0.9


STROKE_CONSTRAINTS = ("box", "jacobian")


@dataclass
class WashoutParams:
    """Classical washout filter (Reid & Nahon 1985; Nahon & Reid 1990), diagram and
    signs in stewart_fapc.cueing.washout. Per-axis lists are [x, y, z] of the vehicle
    frame (x forward, y left, z up). Defaults: typical classical-washout tunings of the
    kind Reid & Nahon published (not their exact numbers); tune them for your platform.
    """

    # Translational scale k_t per axis, -.
    translational_scale: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    # Limit of the scaled acceleration |k_t (f - g e_z)| per axis, m/s^2.
    translational_limit: list[float] = field(default_factory=lambda: [4.0, 4.0, 4.0])
    # Natural frequency w_n of the translational high-pass per axis, rad/s.
    translational_frequency: list[float] = field(default_factory=lambda: [2.5, 2.5, 4.0])
    # Damping ratio zeta of the translational high-pass per axis, -.
    translational_damping: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    # Break frequency w_b of the first-order part s/(s + w_b) per axis, rad/s
    # (third order: the platform returns to neutral after a step of f; 0: 2nd order).
    translational_break_frequency: list[float] = field(default_factory=lambda: [0.25, 0.25, 1.0])
    # Tilt-coordination scale k_tilt on f_x, f_y, -.
    tilt_scale: float = 1.0
    # Natural frequency and damping ratio of the tilt low-pass, rad/s and -.
    tilt_frequency: float = 5.0
    tilt_damping: float = 1.0
    # Tilt rate limit, rad/s (3 deg/s: the rotation perception threshold).
    tilt_rate_limit: float = math.radians(3.0)
    # Tilt angle limit |alpha|, |beta|, rad (15 deg; the platform reaches ~23 deg).
    tilt_angle_limit: float = math.radians(15.0)
    # Critically damped low-pass after the rate limiter, rad/s (0: none): rounds the
    # limiter's rate corners (acceleration impulses otherwise) and keeps both limits.
    tilt_smoothing_frequency: float = 10.0
    # Rotational scale k_r per axis (roll, pitch, yaw rates), -.
    rotational_scale: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    # Natural frequency and damping ratio of the rotational high-pass per axis, rad/s and -.
    rotational_frequency: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    rotational_damping: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    # Gravitational acceleration of the vehicle data and of the tilt, m/s^2.
    gravity: float = 9.81
    # Sample period of the (discrete, ZOH-exact) washout diagram, s.
    period: float = 1e-3


@dataclass
class WashoutReference:
    """Vehicle motion (specific force f = a - g, m/s^2, f_z = +g at rest; angular rate,
    rad/s; at the head, vehicle frame) through the classical washout: the closed loop's
    pose reference is a C2 spline of the washout's 1 ms poses (loop.trajectories)."""

    # A built-in manoeuvre (MANOEUVRES: "braking" 0.3 g for 4 s, "lane-change",
    # "slalom") or a CSV path with columns VEHICLE_COLUMNS (relative to the scenario file).
    vehicle: str = "braking"
    # A vehicle CSV that ends before the run's duration is rejected before simulating,
    # unless hold_last (True) holds its last sample to the end (logged as a warning).
    # The built-in manoeuvres end at rest and are always held.
    hold_last: bool = False
    washout: WashoutParams = field(default_factory=WashoutParams)
    # The driver's head (vestibular organs) in {P}, m: where the perceived motion
    # is computed, and the centre of the washout's rotations with rotation_centre "head".
    head_position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.9])
    # Centre of the washout's rotations: "platform" (the {P} origin; the
    # translational channel moves {P}) or "head" (the cabin rotates about the head,
    # the translational channel moves the head: no linear motion of the head from
    # the rotations, at the cost of stroke, e.g. 0.74 instead of 0.58 of it on "braking").
    rotation_centre: str = "platform"
    # The cueing algorithm (CUEING_ALGORITHMS): "classical" (the washout above) or "mpc".
    cueing: str = "classical"
    # Model-predictive cueing (cueing "mpc") and the vestibular model (sensed signals, MPC).
    mpc: MpcParams = field(default_factory=MpcParams)
    vestibular: VestibularParams = field(default_factory=VestibularParams)
