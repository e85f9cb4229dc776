"""Validation of the configuration: each function raises ConfigError naming the field.

Public entry points (:func:`stewart_fapc.config.loader.load_scenario`,
:func:`stewart_fapc.loop.simulation.simulate`, ...) call
:func:`validate_scenario` once; internal functions trust a validated scenario.

Two imports reach out of ``config``, on purpose:

* :mod:`stewart_fapc.platform.kinematics` (a pure numpy module with no Drake and
  no config import): a geometry is valid only if its legs are not singular at
  home, and that is a property of the Jacobian (Eq. 3), which has one home.
* :func:`stewart_fapc.control.laws.robust_adaptation.check_robust_options`: the
  robust-adaptation law owns its option vocabulary (projections, leakages) and
  checks it at construction; validation calls the same check so a bad preset
  fails at load with the same message, rather than keep a second copy that drifts.
"""

import math

import numpy as np

from stewart_fapc.config.schema import (
    ACTUATOR_MODELS,
    COMPENSATORS,
    CONTROLLERS,
    DELAY_COMPENSATIONS,
    ENGINES,
    FEEDFORWARDS,
    PAYLOAD_ESTIMATES,
    MANOEUVRES,
    MUJOCO_INTEGRATORS,
    NUM_LEGS,
    POSE_DOFS,
    ROTATION_CENTRES,
    SMC_FORMS,
    Actuator,
    ConfigError,
    ControlParams,
    CsvPoseReference,
    Geometry,
    Inertia,
    MotionCueReference,
    PlantConfig,
    Scenario,
    SensorConfig,
    ServoValveParams,
    WashoutParams,
    WashoutReference,
    plant_time_step,
)
from stewart_fapc.config import schema_cueing, validation_cueing
from stewart_fapc.config.checks import _array, _choice, _finite, _positive
from stewart_fapc.control.laws.robust_adaptation import check_robust_options
from stewart_fapc.platform import kinematics


def validate_geometry(g: Geometry, prefix: str = "geometry") -> None:
    """Check the joint layout and stroke limits (m); raises ``ConfigError`` naming the field."""
    b = _array(g.base_joints, (NUM_LEGS, 3), f"{prefix}.base_joints")
    p = _array(g.platform_joints, (NUM_LEGS, 3), f"{prefix}.platform_joints")
    _positive(g.home_height, f"{prefix}.home_height")
    lo = _finite(g.stroke_lower, f"{prefix}.stroke_lower")
    hi = _finite(g.stroke_upper, f"{prefix}.stroke_upper")
    if not lo < 0.0 < hi:
        raise ConfigError(
            f"{prefix}.stroke_lower/stroke_upper: need stroke_lower < 0 < stroke_upper "
            f"(home is mid-stroke), got {lo} and {hi}"
        )
    for name, joints in (("base_joints", b), ("platform_joints", p)):
        distances = np.linalg.norm(joints[:, None] - joints[None], axis=-1)
        np.fill_diagonal(distances, np.inf)
        if np.min(distances) < 1e-3:
            i, j = np.unravel_index(np.argmin(distances), distances.shape)
            raise ConfigError(f"{prefix}.{name}: joints {i + 1} and {j + 1} coincide")
    # The legs must not be degenerate at home.
    J = kinematics.jacobian(kinematics.home_pose(g), g)
    if np.linalg.cond(J) > 1e4:
        raise ConfigError(f"{prefix}: the platform is (near) singular at home, cond(J) = "
                          f"{np.linalg.cond(J):.3g}")


def validate_inertia(i: Inertia, prefix: str = "inertia") -> None:
    """Check the masses (kg), CoM heights (m) and moments (kg m²); raises ``ConfigError`` naming the
    field.
    """
    for name in ("frame_mass", "cylinder_mass", "rod_mass"):
        _positive(getattr(i, name), f"{prefix}.{name}")
    # No payload (0 kg) is the bare platform: the frame alone is the moving body.
    payload = _positive(i.payload_mass, f"{prefix}.payload_mass", allow_zero=True)
    for name in ("frame_com_height", "payload_com_height"):
        _finite(getattr(i, name), f"{prefix}.{name}")
    for name in ("frame_inertia", "payload_inertia"):
        moments = _array(getattr(i, name), (3,), f"{prefix}.{name}")
        # The payload's moments may be 0 (a point mass, or no payload); the frame's may not.
        if np.any(moments < 0) or (name == "frame_inertia" and np.any(moments == 0)):
            bound = ">= 0" if name == "payload_inertia" else "> 0"
            raise ConfigError(f"{prefix}.{name}: principal moments must be {bound}, got "
                              f"{moments.tolist()}")
        a, b, c = moments
        if a + b < c or b + c < a or a + c < b:
            raise ConfigError(f"{prefix}.{name}: moments {moments.tolist()} violate the "
                              "triangle inequality of a rigid body")
    if payload == 0 and np.any(np.asarray(i.payload_inertia, float) != 0):
        raise ConfigError(f"{prefix}.payload_inertia: a payload of 0 kg has no rotational "
                          f"inertia; set it to [0, 0, 0] (got {list(i.payload_inertia)}), or "
                          "sweep the derived factor payload, which scales it with the mass")


def validate_actuator(a: Actuator, prefix: str = "actuator") -> None:
    """Check the Eq. 5 actuator (K_sv N/V, C_A N s/m, valve limit V, friction N) and its servo
    valve; raises ``ConfigError``.
    """
    _positive(a.spool_constant, f"{prefix}.spool_constant")
    _positive(a.viscous_damping, f"{prefix}.viscous_damping", allow_zero=True)
    _positive(a.valve_limit, f"{prefix}.valve_limit")
    _positive(a.coulomb_friction, f"{prefix}.coulomb_friction", allow_zero=True)
    _positive(a.friction_velocity, f"{prefix}.friction_velocity")
    _choice(a.model, ACTUATOR_MODELS, f"{prefix}.model")
    validate_servo_valve(a.servo_valve, f"{prefix}.servo_valve")


def validate_servo_valve(p: ServoValveParams, prefix: str = "actuator.servo_valve") -> None:
    """Check the servo-valve parameters (SI units, supply above tank pressure); raises
    ``ConfigError`` naming the field.
    """
    for name in ("bulk_modulus", "area_a", "area_b", "dead_volume", "rated_flow",
                 "rated_pressure_drop", "transition_pressure", "spool_frequency", "spool_damping"):
        _positive(getattr(p, name), f"{prefix}.{name}")
    _positive(p.leakage_coefficient, f"{prefix}.leakage_coefficient", allow_zero=True)
    tank = _finite(p.tank_pressure, f"{prefix}.tank_pressure")
    supply = _finite(p.supply_pressure, f"{prefix}.supply_pressure")
    if not supply > tank:
        raise ConfigError(f"{prefix}.supply_pressure: must be above tank_pressure ({tank} Pa), "
                          f"got {supply} Pa")


def validate_plant(p: PlantConfig, prefix: str = "plant") -> None:
    """Check the plant engine, its time step (s), integrator and gravity (m/s²); raises
    ``ConfigError``.
    """
    _choice(p.engine, ENGINES, f"{prefix}.engine")
    if p.time_step is not None:
        _positive(p.time_step, f"{prefix}.time_step")
    if p.integrator is not None:
        _choice(p.integrator, MUJOCO_INTEGRATORS, f"{prefix}.integrator")
    _choice(p.discrete_contact_approximation, ("sap", "lagged"),
            f"{prefix}.discrete_contact_approximation")
    _positive(p.gravity, f"{prefix}.gravity", allow_zero=True)


def validate_control(c: ControlParams, prefix: str = "control") -> None:
    """Check the controller preset (period s, nominal model, observer, SMC, FAN, compensators);
    raises ``ConfigError`` naming the field.
    """
    _positive(c.period, f"{prefix}.period")
    mass = _array(c.nominal.mass, (NUM_LEGS,), f"{prefix}.nominal.mass")
    damping = _array(c.nominal.damping, (NUM_LEGS,), f"{prefix}.nominal.damping")
    if np.any(mass <= 0):
        raise ConfigError(f"{prefix}.nominal.mass: must be > 0, got {mass.tolist()}")
    if np.any(damping < 0):
        raise ConfigError(f"{prefix}.nominal.damping: must be >= 0, got {damping.tolist()}")
    _positive(c.nominal.kp_ksv, f"{prefix}.nominal.kp_ksv")
    for name in ("k1", "k2", "eps_o"):
        _positive(getattr(c.observer, name), f"{prefix}.observer.{name}")
    for name in ("alpha1", "alpha2"):
        _positive(getattr(c.observer, name), f"{prefix}.observer.{name}", allow_zero=True)
    for name in ("c", "K", "eps_c"):
        _positive(getattr(c.smc, name), f"{prefix}.smc.{name}")
    _choice(c.smc.form, SMC_FORMS, f"{prefix}.smc.form")
    for name in ("gamma", "omega1", "omega2", "error_scale", "theta_max", "bell_a", "bell_b"):
        _positive(getattr(c.fan, name), f"{prefix}.fan.{name}")
    _array(c.fan.bell_centres, (3,), f"{prefix}.fan.bell_centres")
    for name in ("stroke_range", "rate_range"):
        if getattr(c.fan, name) is not None:
            _positive(getattr(c.fan, name), f"{prefix}.fan.{name}")
    _validate_robust_fan(c.fan, c.period, f"{prefix}.fan")
    if int(c.tdc.delay_steps) != c.tdc.delay_steps or c.tdc.delay_steps < 1:
        raise ConfigError(f"{prefix}.tdc.delay_steps: must be an integer >= 1, got "
                          f"{c.tdc.delay_steps}")
    validate_baselines(c, prefix)
    validate_feedforward_and_predictor(c, prefix)


def validate_baselines(c: ControlParams, prefix: str = "control") -> None:
    """The ADRC and ARC baselines' sections (schema.AdrcParams, schema.ArcParams)."""
    for name in ("observer_bandwidth", "controller_bandwidth", "b0_scale"):
        _positive(getattr(c.adrc, name), f"{prefix}.adrc.{name}")
    for name in ("k1", "ks1", "epsilon", "disturbance_bound"):
        _positive(getattr(c.arc, name), f"{prefix}.arc.{name}")
    _positive(c.arc.delta, f"{prefix}.arc.delta", allow_zero=True)
    rates = _array(c.arc.adaptation_rates, (3,), f"{prefix}.arc.adaptation_rates")
    if np.any(rates < 0):
        raise ConfigError(f"{prefix}.arc.adaptation_rates: must be >= 0 (M, C, d_n), got "
                          f"{rates.tolist()}")
    for name in ("mass_bounds", "damping_bounds"):
        low, high = _array(getattr(c.arc, name), (2,), f"{prefix}.arc.{name}")
        if not 0.0 <= low <= 1.0 <= high:
            raise ConfigError(f"{prefix}.arc.{name}: need 0 <= low <= 1 <= high (factors of "
                              f"the nominal value), got {[float(low), float(high)]}")


def validate_feedforward_and_predictor(c: ControlParams, prefix: str = "control") -> None:
    """control.feedforward, .feedforward_model, .delay_compensation, .predictor."""
    _choice(c.feedforward, FEEDFORWARDS, f"{prefix}.feedforward")
    _choice(c.delay_compensation, DELAY_COMPENSATIONS, f"{prefix}.delay_compensation")
    model = c.feedforward_model
    _positive(model.payload_mass, f"{prefix}.feedforward_model.payload_mass", allow_zero=True)
    _finite(model.payload_com_height, f"{prefix}.feedforward_model.payload_com_height")
    moments = _array(model.payload_inertia, (3,), f"{prefix}.feedforward_model.payload_inertia")
    if np.any(moments < 0):
        raise ConfigError(f"{prefix}.feedforward_model.payload_inertia: must be >= 0, got "
                          f"{moments.tolist()}")
    _positive(model.scale, f"{prefix}.feedforward_model.scale")
    d = c.predictor.delay_ticks
    if d is not None and (isinstance(d, bool) or int(d) != d or d < 0):
        raise ConfigError(f"{prefix}.predictor.delay_ticks: must be an integer >= 0 or null "
                          f"(the scenario's sensors.delay_ticks), got {d}")
    _positive(c.predictor.drive_time_constant, f"{prefix}.predictor.drive_time_constant",
              allow_zero=True)
    validate_payload_estimate(c, prefix)


def validate_payload_estimate(c: ControlParams, prefix: str = "control") -> None:
    """control.payload_estimate (schema_feedforward.PayloadEstimateParams)."""
    p = getattr(c, "payload_estimate", None)
    if p is None:
        return
    name = f"{prefix}.payload_estimate"
    _choice(p.method, PAYLOAD_ESTIMATES, f"{name}.method")
    _positive(p.time_constant, f"{name}.time_constant")
    if p.time_constant < c.period:
        raise ConfigError(f"{name}.time_constant: must be >= the control period {c.period} s "
                          f"(h / tau <= 1), got {p.time_constant} s")
    low, high = _array(p.mass_bounds, (2,), f"{name}.mass_bounds")
    if not 0.0 <= low <= high:
        raise ConfigError(f"{name}.mass_bounds: need 0 <= m_min <= m_max (kg), got "
                          f"{[float(low), float(high)]}")
    initial = c.feedforward_model.payload_mass if p.initial_mass is None else p.initial_mass
    _positive(initial, f"{name}.initial_mass", allow_zero=True)
    if not low <= initial <= high:
        raise ConfigError(f"{name}.initial_mass: {initial} kg (null: feedforward_model."
                          f"payload_mass) is outside mass_bounds [{float(low)}, {float(high)}] kg")
    scale = getattr(p, "acceleration_scale", None)
    if scale is not None:
        _positive(scale, f"{name}.acceleration_scale")
    if p.method != "none" and c.feedforward == "none":
        raise ConfigError(f"{name}.method: {p.method!r} feeds the feedforward; it needs "
                          f"{prefix}.feedforward 'inverse-dynamics', got 'none'")


def _validate_robust_fan(fan, period: float, prefix: str) -> None:
    """The robust-adaptation fields of FanParams (control.laws.robust_adaptation)."""
    try:
        _, leakage, sigma, _, _, _ = check_robust_options(
            fan.projection, fan.leakage, fan.sigma, fan.sigma_threshold, fan.dead_zone,
            fan.dead_zone_rate, fan.theta_max, prefix)
    except (TypeError, ValueError) as error:
        raise ConfigError(str(error)) from None
    if leakage in ("sigma", "switching-sigma") and period * sigma >= 1.0:
        raise ConfigError(f"{prefix}.sigma: h sigma must be < 1 (the Euler leakage step would "
                          f"overshoot zero), got {sigma} 1/s with h = {period} s")


def validate_scenario(s: Scenario) -> None:
    """Raise :class:`ConfigError` naming the first invalid field of ``s``."""
    validate_geometry(s.geometry)
    validate_inertia(s.inertia)
    validate_actuator(s.actuator)
    validate_plant(s.plant)
    _choice(s.controller, CONTROLLERS, "controller")
    _choice(s.compensator, COMPENSATORS, "compensator")
    if s.controller in ("adrc", "arc") and s.compensator != "none":
        raise ConfigError(f"compensator: the {s.controller} baseline takes no compensator, got "
                          f"{s.compensator!r}; use 'none'")
    validate_control(s.control)
    if not isinstance(s.nominal_source, str) or not s.nominal_source:
        raise ConfigError(f"nominal_source: expected \"preset\" or a path to an "
                          f"identification.json, got {s.nominal_source!r}")
    validate_reference(s.reference)
    validate_sensors(s.sensors)
    duration = _positive(s.duration, "duration")
    _array(s.initial_stroke_offset, (6,), "initial_stroke_offset")
    step = plant_time_step(s)
    steps = s.control.period / step
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ConfigError(
            f"plant.time_step: the control period {s.control.period} s must be a whole multiple "
            f"of the plant step {step} s"
        )
    if duration < s.control.period:
        raise ConfigError(f"duration: {duration} s is shorter than one control period")


def validate_reference(r, prefix: str = "reference") -> None:
    """Check the reference (motion cue, CSV poses or washout); raises ``ConfigError`` naming the
    field.
    """
    if isinstance(r, MotionCueReference):
        _positive(r.ramp_time, f"{prefix}.ramp_time", allow_zero=True)
        for i, term in enumerate(r.terms):
            where = f"{prefix}.terms[{i}]"
            _choice(term.dof, POSE_DOFS, f"{where}.dof")
            _finite(term.amplitude, f"{where}.amplitude")
            _positive(term.frequency, f"{where}.frequency")
            _finite(term.phase, f"{where}.phase")
    elif isinstance(r, CsvPoseReference):
        if not r.path:
            raise ConfigError(f"{prefix}.path: a CSV pose reference needs a file path")
        if not isinstance(r.hold_last, bool):
            raise ConfigError(f"{prefix}.hold_last: expected true or false, got {r.hold_last!r}")
    elif isinstance(r, WashoutReference):
        if not isinstance(r.vehicle, str) or not r.vehicle:
            raise ConfigError(f"{prefix}.vehicle: a built-in manoeuvre {list(MANOEUVRES)} or a CSV "
                              f"path, got {r.vehicle!r}")
        if not isinstance(r.hold_last, bool):
            raise ConfigError(f"{prefix}.hold_last: expected true or false, got {r.hold_last!r}")
        validate_washout(r.washout, f"{prefix}.washout")
        _array(r.head_position, (3,), f"{prefix}.head_position")
        _choice(r.rotation_centre, ROTATION_CENTRES, f"{prefix}.rotation_centre")

        _choice(r.cueing, schema_cueing.CUEING_ALGORITHMS, f"{prefix}.cueing")
        validation_cueing.validate_mpc(r.mpc, f"{prefix}.mpc")
        validation_cueing.validate_vestibular(r.vestibular, f"{prefix}.vestibular")
    else:
        raise ConfigError(f"{prefix}: unknown reference type {type(r).__name__}")


def validate_washout(w: WashoutParams, prefix: str = "reference.washout") -> None:
    """The classical washout's parameters (schema.WashoutParams)."""
    for name in ("translational_scale", "translational_limit", "translational_frequency",
                 "translational_damping", "translational_break_frequency", "rotational_scale",
                 "rotational_frequency", "rotational_damping"):
        values = _array(getattr(w, name), (3,), f"{prefix}.{name}")
        zero_ok = name.endswith(("scale", "break_frequency"))
        if np.any(values < 0) or (not zero_ok and np.any(values == 0)):
            raise ConfigError(f"{prefix}.{name}: must be {'>= 0' if zero_ok else '> 0'} per axis, "
                              f"got {values.tolist()}")
    _positive(w.tilt_scale, f"{prefix}.tilt_scale", allow_zero=True)
    _positive(w.tilt_smoothing_frequency, f"{prefix}.tilt_smoothing_frequency", allow_zero=True)
    for name in ("tilt_frequency", "tilt_damping", "tilt_rate_limit", "gravity", "period"):
        _positive(getattr(w, name), f"{prefix}.{name}")
    limit = _positive(w.tilt_angle_limit, f"{prefix}.tilt_angle_limit", allow_zero=True)
    if limit >= math.pi / 2:
        raise ConfigError(f"{prefix}.tilt_angle_limit: must be < pi/2 rad, got {limit}")


def validate_sensors(s: SensorConfig, prefix: str = "sensors") -> None:
    """Check the sensor settings (noise and resolutions in m and N, seed, delay ticks); raises
    ``ConfigError``.
    """
    for name in ("stroke_noise", "stroke_resolution", "dac_resolution"):
        _positive(getattr(s, name), f"{prefix}.{name}", allow_zero=True)
    for name in ("seed", "delay_ticks"):
        value = getattr(s, name)
        if isinstance(value, bool) or int(value) != value or value < 0:
            raise ConfigError(f"{prefix}.{name}: must be a non-negative integer, got {value}")

