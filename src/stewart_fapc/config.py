"""Typed configuration: platform, actuators, nominal model, controller presets.

Every field states its SI unit. Scenarios and presets are YAML files read and
written with pydrake's ``yaml_load_typed`` / ``yaml_dump_typed``; everything
that is loaded is validated and a bad value raises :class:`ConfigError`
(a ``ValueError``) naming the field, e.g. ``inertia.payload_mass``.

The default scenario lives in ``stewart_fapc/data/scenarios/default.yaml``;
controller presets (``default``, ``paper``) in ``stewart_fapc/data/presets``.
A scenario names a preset; the preset's values fill ``control`` and any
``control:`` entries in the scenario YAML override them.
"""


import dataclasses
import math
import os
import tempfile
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

NUM_LEGS = 6

CONTROLLERS = ("observer-smc", "conventional-smc")
COMPENSATORS = ("none", "fapc", "rpc", "fapc+rpc", "tdc", "tdc-literal")
SMC_FORMS = ("general", "paper")


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field."""


# --------------------------------------------------------------------------
# Platform
# --------------------------------------------------------------------------


def circle_joints(radius: float, angles_deg: list[float], z: float = 0.0) -> list[list[float]]:
    """Joint centres on a circle of ``radius`` (m) at the given angles (deg)."""
    return [
        [round(radius * math.cos(math.radians(a)), 9), round(radius * math.sin(math.radians(a)), 9), z]
        for a in angles_deg
    ]


# Default layout (README "Geometry"): base circle 1.0 m with joint pairs at
# 120 k +- 15 deg, platform circle 0.7 m with pairs at 60 + 120 k +- 10 deg;
# leg i runs from base angle 15, 105, 135, 225, 255, 345 deg to platform angle
# 50, 70, 170, 190, 290, 310 deg. Home leg length 1.426 m, cond(J) = 3.2.
DEFAULT_BASE_ANGLES = [15.0, 105.0, 135.0, 225.0, 255.0, 345.0]
DEFAULT_PLATFORM_ANGLES = [50.0, 70.0, 170.0, 190.0, 290.0, 310.0]


@dataclass
class Geometry:
    """Joint layout of the 6-UPS platform. Leg i joins base joint i to platform joint i."""

    # Base (lower, universal) joint centres in the base frame {B}, 6x3, m.
    base_joints: list[list[float]] = field(
        default_factory=lambda: circle_joints(1.0, DEFAULT_BASE_ANGLES)
    )
    # Platform (upper, ball) joint centres in the platform frame {P}, 6x3, m.
    platform_joints: list[list[float]] = field(
        default_factory=lambda: circle_joints(0.7, DEFAULT_PLATFORM_ANGLES)
    )
    # Height of the {P} origin above the {B} origin at the home pose, m.
    home_height: float = 1.3
    # Stroke limits relative to the home (mid-stroke) leg length, m.
    stroke_lower: float = -0.25
    stroke_upper: float = 0.25


@dataclass
class Inertia:
    """Masses and inertias of the moving parts."""

    # Moving frame (upper plate): mass, kg; CoM above the {P} origin, m;
    # principal moments about its CoM (aligned with {P}), kg m^2.
    frame_mass: float = 150.0
    frame_com_height: float = 0.05
    frame_inertia: list[float] = field(default_factory=lambda: [30.0, 30.0, 55.0])
    # Payload (cockpit): mass, kg; CoM above the {P} origin, m; moments, kg m^2.
    payload_mass: float = 500.0
    payload_com_height: float = 0.45
    payload_inertia: list[float] = field(default_factory=lambda: [110.0, 110.0, 140.0])
    # Cylinder barrel (on the universal joint) of each leg, kg.
    # Light legs (a ~30 kN cylinder) keep the P loop of Eq. 8 (K_p K_sv =
    # 13181.6 N/m) statically stable under gravity: see
    # hydraulics.linearised_p_loop (heavier legs tip the platform over).
    cylinder_mass: float = 20.0
    # Piston and rod (on the prismatic joint) of each leg: M_A of Eq. 5, kg.
    rod_mass: float = 12.0


@dataclass
class Actuator:
    """Hydraulic actuator, paper Eq. 5: M_A xdd + C_A xd + U_P = K_sv U_A."""

    # Spool constant K_sv: force per valve volt, N/V (30 kN at the 10 V limit).
    spool_constant: float = 3000.0
    # Viscous damping C_A, N s/m: zeta = 0.74 (Table 1) for the common-mode
    # equivalent mass 144.7 kg: 2 * 0.74 * sqrt(13181.6 * 144.7).
    viscous_damping: float = 2044.2
    # Valve command limit |U_A| <= valve_limit, V.
    valve_limit: float = 10.0
    # Coulomb friction force magnitude (0 disables), N.
    coulomb_friction: float = 0.0
    # Velocity below which Coulomb friction is smoothed (tanh), m/s.
    friction_velocity: float = 1e-3


@dataclass
class PlantConfig:
    """Drake MultibodyPlant settings (ball constraints need a discrete SAP plant)."""

    # Plant time step, s. 0.5 ms: the fastest step of benchmarks/plant_step_study.py
    # whose tracking error stays within 0.05 mm of the 0.5 ms run (1 ms: 0.12 mm
    # over the default 10 s run); see README "Speed".
    time_step: float = 5e-4
    # "sap" or "lagged"; both run the SAP solver that ball constraints need.
    discrete_contact_approximation: str = "sap"
    # Gravitational acceleration (magnitude, along -z of {B}), m/s^2.
    gravity: float = 9.81


# --------------------------------------------------------------------------
# Controllers (paper §3-4; note §3-9)
# --------------------------------------------------------------------------


@dataclass
class NominalModel:
    """Decoupled nominal model per actuator, Eq. 7/11: M_n xdd + C_n xd = u + Psi."""

    # Nominal mass M_n per actuator, kg (Table 1).
    mass: list[float] = field(
        default_factory=lambda: [205.9, 228.2, 216.6, 205.9, 205.9, 205.9]
    )
    # Nominal damping C_n per actuator, N s/m (Table 1).
    damping: list[float] = field(
        default_factory=lambda: [2372.7, 2566.9, 2501.1, 2438.6, 2438.6, 2504.5]
    )
    # Proportional loop gain K_p K_sv used by the identification (Eq. 10), N/m.
    kp_ksv: float = 13181.6


@dataclass
class ObserverParams:
    """Sliding state observer, Eq. 15."""

    k1: float = 0.12  # switching gain on x1_hat, m/s
    k2: float = 2.4  # switching gain on x2_hat, m/s^2
    alpha1: float = 3.0  # linear gain on x1_hat, 1/s
    alpha2: float = 5.0  # linear gain on x2_hat, 1/s^2
    eps_o: float = 0.002  # observer boundary layer, m


@dataclass
class SmcParams:
    """Observer-based SMC (Eq. 24-30) and conventional SMC (Eq. 43) gains."""

    c: float = 20.0  # sliding surface slope, 1/s
    K: float = 50.0  # switching gain, m/s^2
    eps_c: float = 0.5  # controller boundary layer, m/s
    # Form of Eq. 30: "general" (note §4, valid outside the observer layer)
    # or "paper" (k/eps_o terms, alpha dropped).
    form: str = "general"


@dataclass
class FanParams:
    """Fuzzy adaptive network, Eq. 31-37 (note §6)."""

    gamma: float = 0.95  # adaptation rate, Eq. 37
    omega1: float = 100.0  # weight on x1_tilde, Eq. 37
    omega2: float = 100.0  # weight on x2_tilde, Eq. 37
    # Unit scale of the errors inside Eq. 37 (1000: mm and mm/s), note §6.5.
    error_scale: float = 1000.0
    # Projection bound |theta_r| <= theta_max, N (note §14.7).
    theta_max: float = 5000.0
    bell_a: float = 0.5  # generalised bell width, Eq. 41-42
    bell_b: float = 3.278  # generalised bell exponent, Eq. 41-42
    bell_centres: list[float] = field(default_factory=lambda: [-1.0, 0.0, 1.0])
    # Input normalisation X1 (m) and X2 (m/s); None: from the reference (note §14.6).
    stroke_range: Optional[float] = None
    rate_range: Optional[float] = None


@dataclass
class TdcParams:
    """Time-delay-control compensator, Eq. 44 (note §8)."""

    delay_steps: int = 1  # L = delay_steps * period


@dataclass
class ControlParams:
    """All controller-side parameters: one preset."""

    period: float = 0.01  # control period h, s
    nominal: NominalModel = field(default_factory=NominalModel)
    observer: ObserverParams = field(default_factory=ObserverParams)
    smc: SmcParams = field(default_factory=SmcParams)
    fan: FanParams = field(default_factory=FanParams)
    tdc: TdcParams = field(default_factory=TdcParams)


# --------------------------------------------------------------------------
# Reference trajectories and sensors (the closed loop)
# --------------------------------------------------------------------------

POSE_DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


@dataclass
class SineTerm:
    """One sine of a motion cue: amplitude * sin(2 pi frequency t + phase)."""

    dof: str = "heave"  # one of POSE_DOFS
    amplitude: float = 0.0  # m (surge, sway, heave) or rad (roll, pitch, yaw)
    frequency: float = 0.5  # Hz
    phase: float = 0.0  # rad


def _default_cue_terms() -> list:
    deg = math.pi / 180.0
    return [
        SineTerm("surge", 0.040, 0.30, 0.0),
        SineTerm("sway", 0.040, 0.40, 0.5),
        SineTerm("heave", 0.040, 0.50, 0.0),
        SineTerm("heave", 0.010, 1.00, 1.0),
        SineTerm("roll", 3.0 * deg, 0.60, 0.3),
        SineTerm("pitch", 3.0 * deg, 0.45, 0.8),
        SineTerm("yaw", 2.0 * deg, 0.25, 0.0),
    ]


@dataclass
class MotionCueReference:
    """Driving-simulator motion cue: a sum of sines per pose DOF about home.

    The sum is multiplied by a C2 ramp (quintic smoothstep over ``ramp_time``)
    so that the platform starts from rest at home.
    """

    terms: list[SineTerm] = field(default_factory=_default_cue_terms)
    ramp_time: float = 1.0  # s


@dataclass
class CsvPoseReference:
    """Pose time series from a CSV file with columns time (s), surge, sway,
    heave (m, displacement from home), roll, pitch, yaw (rad); interpolated by
    a C2 cubic spline (rates from its derivatives)."""

    path: str = ""
    # Seconds; the file's first sample must be at rest at home for a smooth start.


@dataclass
class SensorConfig:
    """Sensor and converter model applied to the 10 ms samples."""

    # LVDT stroke noise, standard deviation, m (0: ideal).
    stroke_noise: float = 0.0
    # LVDT/ADC quantisation step of the stroke, m (0: none).
    stroke_resolution: float = 0.0
    # DAC quantisation step of the valve command, V (0: none).
    dac_resolution: float = 0.0
    # Seed of the noise generator (noise is a function of the tick index).
    seed: int = 0


# --------------------------------------------------------------------------
# Scenario
# --------------------------------------------------------------------------


@dataclass
class Scenario:
    """One complete, simulatable configuration."""

    geometry: Geometry = field(default_factory=Geometry)
    inertia: Inertia = field(default_factory=Inertia)
    actuator: Actuator = field(default_factory=Actuator)
    plant: PlantConfig = field(default_factory=PlantConfig)
    # Controller: one of CONTROLLERS; compensator: one of COMPENSATORS.
    controller: str = "observer-smc"
    compensator: str = "fapc+rpc"
    # Controller preset name ("default", "paper") or a path to a preset YAML.
    preset: str = "default"
    control: ControlParams = field(default_factory=ControlParams)
    # Source of control.nominal (M_n, C_n of Eq. 7): "preset" (the preset's
    # values, Table 1) or a path to an identification.json written by
    # `stewart-fapc identify`; load_scenario then uses the identified values
    # (identification.apply_identified_nominal). Relative to the scenario file.
    nominal_source: str = "preset"
    # Reference: a !MotionCueReference (default) or a !CsvPoseReference.
    reference: MotionCueReference | CsvPoseReference = field(default_factory=MotionCueReference)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    duration: float = 10.0  # simulated time, s


# --------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------


def data_path(*parts: str) -> Path:
    """Path of a file shipped in ``stewart_fapc/data``."""
    return Path(str(resources.files("stewart_fapc").joinpath("data", *parts)))


def sdf_path(name: str = "stewart_platform.sdf") -> Path:
    """Path of a model in the top-level ``sdf/`` folder (package ``stewart_fapc.sdf``)."""
    return Path(str(resources.files("stewart_fapc.sdf").joinpath(name)))


def default_scenario_path() -> Path:
    return data_path("scenarios", "default.yaml")


SCENARIO_ALIASES = {"simulation": "default"}


def scenario_path(name_or_path) -> Path:
    """A YAML path, or the name of a shipped scenario: ``default`` (alias
    ``simulation``: ideal sensors, as the paper's §4 simulations) or
    ``experiment-like`` (sensor noise and quantisation, DAC, friction)."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return candidate
    name = SCENARIO_ALIASES.get(str(name_or_path), str(name_or_path))
    path = data_path("scenarios", f"{name}.yaml")
    if not path.is_file():
        known = sorted(p.stem for p in data_path("scenarios").glob("*.yaml")) + list(SCENARIO_ALIASES)
        raise ConfigError(f"scenario: no file {str(name_or_path)!r} and no shipped scenario of that "
                          f"name; shipped: {sorted(known)}")
    return path


def preset_path(name: str) -> Path:
    """Resolve a preset name (``default``, ``paper``) or a path to a YAML file."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise ConfigError(f"preset: file {name!r} does not exist")
        return candidate
    path = data_path("presets", f"{name}.yaml")
    if not path.is_file():
        known = sorted(p.stem for p in data_path("presets").glob("*.yaml"))
        raise ConfigError(f"preset: unknown preset {name!r}; known: {known}")
    return path


def _load(schema, path: Path, defaults=None, what: str = ""):
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what or 'file'}: {str(path)!r} does not exist")
    try:
        return yaml_load_typed(schema=schema, filename=str(path), defaults=defaults)
    except ConfigError:
        raise
    except Exception as error:  # pydrake raises RuntimeError/ValueError/TypeError
        raise ConfigError(f"{path}: malformed {what or schema.__name__}: {error}") from error


def load_preset(name: str = "default") -> ControlParams:
    """Load a controller preset by name or path, validated."""
    params = _load(ControlParams, preset_path(name), defaults=ControlParams(), what="preset")
    validate_control(params, "control")
    return params


def load_scenario(path: str | os.PathLike | None = None) -> Scenario:
    """Load and validate a scenario; the repository default when ``path`` is None.

    ``path`` may also name a shipped scenario (see :func:`scenario_path`).

    The preset the scenario names supplies ``control``; ``control:`` entries in
    the file override single values of it.
    """
    path = default_scenario_path() if path is None else scenario_path(path)
    first = _load(Scenario, path, defaults=Scenario(), what="scenario")
    base = Scenario(preset=first.preset, control=load_preset(first.preset))
    scenario = _load(Scenario, path, defaults=base, what="scenario")
    reference = scenario.reference
    if isinstance(reference, CsvPoseReference) and reference.path:
        # A relative CSV path is relative to the scenario file.
        reference.path = str((path.parent / reference.path).resolve())
    if isinstance(scenario.nominal_source, str) and scenario.nominal_source not in ("", "preset"):
        from stewart_fapc import identification

        source = path.parent / scenario.nominal_source
        try:
            scenario = identification.apply_identified_nominal(scenario, source.resolve())
        except ValueError as error:
            raise ConfigError(f"nominal_source: {error}") from None
    validate_scenario(scenario)
    return scenario


def save_scenario(scenario: Scenario, path: str | os.PathLike) -> None:
    """Write a scenario YAML atomically (temporary file, then rename)."""
    validate_scenario(scenario)
    atomic_write_text(path, yaml_dump_typed(scenario))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write bytes so that readers see either the old file or the whole new one
    (a temporary file in the same folder, then an atomic rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """:func:`atomic_write_bytes` of UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


# --------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------


def _finite(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ConfigError(f"{name}: must be finite, got {value}")
    return value


def _positive(value, name: str, allow_zero: bool = False) -> float:
    value = _finite(value, name)
    if value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{name}: must be {bound}, got {value}")
    return value


def _array(value, shape: tuple, name: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected numbers of shape {shape}, got {value!r}") from None
    if array.shape != shape:
        raise ConfigError(f"{name}: expected shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ConfigError(f"{name}: must be finite, got {array.tolist()}")
    return array


def _choice(value, choices, name: str) -> None:
    if value not in choices:
        raise ConfigError(f"{name}: unknown value {value!r}; choose one of {list(choices)}")


def validate_geometry(g: Geometry, prefix: str = "geometry") -> None:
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
    from stewart_fapc import kinematics

    J = kinematics.jacobian(kinematics.home_pose(g), g)
    if np.linalg.cond(J) > 1e4:
        raise ConfigError(f"{prefix}: the platform is (near) singular at home, cond(J) = "
                          f"{np.linalg.cond(J):.3g}")


def validate_inertia(i: Inertia, prefix: str = "inertia") -> None:
    for name in ("frame_mass", "payload_mass", "cylinder_mass", "rod_mass"):
        _positive(getattr(i, name), f"{prefix}.{name}")
    for name in ("frame_com_height", "payload_com_height"):
        _finite(getattr(i, name), f"{prefix}.{name}")
    for name in ("frame_inertia", "payload_inertia"):
        moments = _array(getattr(i, name), (3,), f"{prefix}.{name}")
        if np.any(moments <= 0):
            raise ConfigError(f"{prefix}.{name}: principal moments must be > 0, got "
                              f"{moments.tolist()}")
        a, b, c = moments
        if a + b < c or b + c < a or a + c < b:
            raise ConfigError(f"{prefix}.{name}: moments {moments.tolist()} violate the "
                              "triangle inequality of a rigid body")


def validate_actuator(a: Actuator, prefix: str = "actuator") -> None:
    _positive(a.spool_constant, f"{prefix}.spool_constant")
    _positive(a.viscous_damping, f"{prefix}.viscous_damping", allow_zero=True)
    _positive(a.valve_limit, f"{prefix}.valve_limit")
    _positive(a.coulomb_friction, f"{prefix}.coulomb_friction", allow_zero=True)
    _positive(a.friction_velocity, f"{prefix}.friction_velocity")


def validate_plant(p: PlantConfig, prefix: str = "plant") -> None:
    _positive(p.time_step, f"{prefix}.time_step")
    _choice(p.discrete_contact_approximation, ("sap", "lagged"),
            f"{prefix}.discrete_contact_approximation")
    _positive(p.gravity, f"{prefix}.gravity", allow_zero=True)


def validate_control(c: ControlParams, prefix: str = "control") -> None:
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
    if int(c.tdc.delay_steps) != c.tdc.delay_steps or c.tdc.delay_steps < 1:
        raise ConfigError(f"{prefix}.tdc.delay_steps: must be an integer >= 1, got "
                          f"{c.tdc.delay_steps}")


def validate_scenario(s: Scenario) -> None:
    """Raise :class:`ConfigError` naming the first invalid field of ``s``."""
    validate_geometry(s.geometry)
    validate_inertia(s.inertia)
    validate_actuator(s.actuator)
    validate_plant(s.plant)
    _choice(s.controller, CONTROLLERS, "controller")
    _choice(s.compensator, COMPENSATORS, "compensator")
    validate_control(s.control)
    if not isinstance(s.nominal_source, str) or not s.nominal_source:
        raise ConfigError(f"nominal_source: expected \"preset\" or a path to an "
                          f"identification.json, got {s.nominal_source!r}")
    validate_reference(s.reference)
    validate_sensors(s.sensors)
    duration = _positive(s.duration, "duration")
    steps = s.control.period / s.plant.time_step
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ConfigError(
            f"plant.time_step: the control period {s.control.period} s must be a whole multiple "
            f"of the plant step {s.plant.time_step} s"
        )
    if duration < s.control.period:
        raise ConfigError(f"duration: {duration} s is shorter than one control period")


def validate_reference(r, prefix: str = "reference") -> None:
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
    else:
        raise ConfigError(f"{prefix}: unknown reference type {type(r).__name__}")


def validate_sensors(s: SensorConfig, prefix: str = "sensors") -> None:
    for name in ("stroke_noise", "stroke_resolution", "dac_resolution"):
        _positive(getattr(s, name), f"{prefix}.{name}", allow_zero=True)
    if int(s.seed) != s.seed or s.seed < 0:
        raise ConfigError(f"{prefix}.seed: must be a non-negative integer, got {s.seed}")


def replace(obj, **changes):
    """``dataclasses.replace`` re-exported for scenario edits in notebooks."""
    return dataclasses.replace(obj, **changes)
