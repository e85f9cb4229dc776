"""The platform model: mass properties and the SDF generated from a scenario.

Single source of truth: the configuration (:class:`stewart_fapc.config.Scenario`).
:func:`platform_sdf` writes the SDF text for any scenario; the plant
(:func:`stewart_fapc.plant.add_stewart_platform`) loads that text, so a user's
geometry or masses are simulated exactly as configured. The committed file
``sdf/stewart_platform.sdf`` is the default scenario's SDF, regenerated with::

    python -m stewart_fapc.model            # writes sdf/stewart_platform.sdf

and ``tests/test_model.py`` fails when it differs from what the generator writes.

Model (note §1.1, §2.2; all frames right-handed, SI units)
----------------------------------------------------------
* ``base``: welded to the world; its frame is {B} = world.
* ``platform``: free body; its frame is {P} (origin at the platform joint plane,
  at height ``home_height`` in the SDF's default pose). One rigid body carries
  the moving frame and the payload; their masses, centres of mass and inertias
  (``Inertia``) are combined by the parallel-axis theorem
  (:func:`platform_mass_properties`).
* Leg i (1..6): ``cylinder_i`` (the barrel) on a universal joint ``universal_i``
  at base joint b_i, and ``rod_i`` (piston + rod, mass M_A of Eq. 5) on a
  prismatic joint ``prismatic_i`` along the leg axis. The cylinder frame {C_i}
  has its origin at b_i and its z axis along the home leg direction; at zero
  prismatic position the rod frame coincides with it, so the prismatic position
  **is the stroke x_i measured from mid-stroke** and the rod tip sits at
  ``z = L_home_i`` in the rod frame.
* Each loop is closed by a ``<drake:ball_constraint>`` between the rod tip and
  the platform joint point p_i (in {P}).
* Universal joints have ``<effort>0</effort>`` (no actuator); the six prismatic
  joints are the actuators, declared in leg order 1..6, with the stroke limits
  of ``Geometry`` as joint limits (the end stops).
* Visual geometry only (no collision geometry).

This module is pure numpy (no Drake import).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stewart_fapc import kinematics
from stewart_fapc.config import Scenario, atomic_write_text, load_scenario, validate_scenario

NUM_LEGS = kinematics.NUM_LEGS
MODEL_NAME = "stewart_platform"

# Leg shapes (m). They only shape the legs' mass distribution (swing inertia,
# centres of mass) and the visuals; the masses come from ``Inertia``.
BARREL_OUTER_RADIUS = 0.06
BARREL_INNER_RADIUS = 0.045
ROD_RADIUS = 0.035
# Clearance between the barrel's top and the rod tip at the shortest leg, m.
BARREL_CLEARANCE = 0.05
# Rod length beyond the full stroke (piston and overlap), m.
ROD_OVERLAP = 0.1

COLOURS = {
    "base": "0.25 0.25 0.28 1",
    "platform": "0.15 0.35 0.7 1",
    "payload": "0.9 0.55 0.15 0.8",
    "barrel": "0.6 0.6 0.62 1",
    "rod": "0.85 0.85 0.88 1",
    "joint": "0.8 0.1 0.1 1",
}


# --------------------------------------------------------------------------
# Mass properties
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class PlatformMassProperties:
    """The moving platform (frame + payload) as one rigid body, in {P}."""

    mass: float  # kg
    p_PScm: np.ndarray  # centre of mass in {P}, (3,), m
    I_Scm: np.ndarray  # rotational inertia about the CoM, axes of {P}, (3, 3), kg m^2


@dataclass(frozen=True)
class LegMassProperties:
    """One leg's barrel and rod, in the leg's cylinder frame {C} (z along the leg)."""

    home_length: float  # L_home, m (base joint to platform joint at home)
    barrel_length: float  # m, from the base joint along +z
    barrel_mass: float  # kg
    barrel_com: float  # z of the barrel CoM in {C}, m
    barrel_inertia: np.ndarray  # (3,) principal moments about its CoM (x, y, z), kg m^2
    rod_length: float  # m, ending at the rod tip
    rod_mass: float  # M_A, kg
    rod_com: float  # z of the rod CoM in the rod frame (= {C} at zero stroke), m
    rod_inertia: np.ndarray  # (3,) principal moments about its CoM, kg m^2

    def swing_inertia(self, stroke: float = 0.0) -> float:
        """Moment of inertia of barrel + rod about an axis through the base joint
        perpendicular to the leg, kg m^2 (parallel-axis theorem)."""
        return float(
            self.barrel_inertia[0] + self.barrel_mass * self.barrel_com**2
            + self.rod_inertia[0] + self.rod_mass * (self.rod_com + stroke) ** 2
        )


def platform_mass_properties(scenario: Scenario) -> PlatformMassProperties:
    """Combine the moving frame and the payload (both on the {P} z axis)."""
    i = scenario.inertia
    parts = [
        (float(i.frame_mass), float(i.frame_com_height), np.diag(np.asarray(i.frame_inertia, float))),
        (float(i.payload_mass), float(i.payload_com_height), np.diag(np.asarray(i.payload_inertia, float))),
    ]
    mass = sum(m for m, _, _ in parts)
    com_height = sum(m * h for m, h, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, h, I in parts:
        dz = h - com_height
        inertia += I + m * np.diag([dz * dz, dz * dz, 0.0])
    return PlatformMassProperties(mass, np.array([0.0, 0.0, com_height]), inertia)


def _tube_inertia(mass: float, r_out: float, r_in: float, length: float) -> np.ndarray:
    """Principal moments of a uniform tube about its CoM (x, y transverse; z axial)."""
    r2 = r_out**2 + r_in**2
    transverse = mass * (3.0 * r2 + length**2) / 12.0
    return np.array([transverse, transverse, mass * r2 / 2.0])


def leg_mass_properties(scenario: Scenario) -> list[LegMassProperties]:
    """Barrel and rod of each leg: lengths from the stroke range, masses from ``Inertia``.

    The barrel runs from the base joint to ``L_min - BARREL_CLEARANCE`` (L_min =
    L_home + stroke_lower); the rod runs back from the tip over the full stroke
    plus ``ROD_OVERLAP``, shortened if needed so that it never reaches the base
    joint at the shortest leg.
    """
    g, inertia = scenario.geometry, scenario.inertia
    stroke_range = float(g.stroke_upper) - float(g.stroke_lower)
    legs = []
    for L in kinematics.home_lengths(g):
        L_min = L + float(g.stroke_lower)
        barrel = max(0.5 * L_min, L_min - BARREL_CLEARANCE)
        rod = min(stroke_range + ROD_OVERLAP, 0.9 * L_min)
        legs.append(
            LegMassProperties(
                home_length=float(L),
                barrel_length=barrel,
                barrel_mass=float(inertia.cylinder_mass),
                barrel_com=barrel / 2.0,
                barrel_inertia=_tube_inertia(
                    float(inertia.cylinder_mass), BARREL_OUTER_RADIUS, BARREL_INNER_RADIUS, barrel
                ),
                rod_length=rod,
                rod_mass=float(inertia.rod_mass),
                rod_com=float(L) - rod / 2.0,
                rod_inertia=_tube_inertia(float(inertia.rod_mass), ROD_RADIUS, 0.0, rod),
            )
        )
    return legs


def cylinder_rotations(scenario: Scenario) -> np.ndarray:
    """R_BC of each leg's cylinder frame at home, (6, 3, 3).

    z: the home leg direction n_i; x: horizontal, perpendicular to n_i
    (e_z x n_i normalised; e_x if the leg is vertical); y = z x x. The universal
    joint's two axes are x and y, so the home pose is far from its singularity.
    """
    g = scenario.geometry
    legs = kinematics.leg_vectors(kinematics.home_pose(g), g)
    rotations = np.empty((NUM_LEGS, 3, 3))
    for k, l in enumerate(legs):
        z = l / np.linalg.norm(l)
        x = np.cross([0.0, 0.0, 1.0], z)
        if np.linalg.norm(x) < 1e-9:
            x = np.array([1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        rotations[k] = np.column_stack([x, y, z])
    return rotations


# --------------------------------------------------------------------------
# Statics (pure kinematics + masses): what the actuators must push to hold a pose
# --------------------------------------------------------------------------


def potential_energy(pose, scenario: Scenario, include_legs: bool = True) -> float:
    """Gravitational potential energy of the moving parts at ``pose`` (J).

    Platform: m g z_cm. Each leg (if ``include_legs``): barrel and rod CoMs on
    the leg axis n_i at distances ``barrel_com`` and ``rod_com + x_i`` from the
    base joint (x_i the stroke).
    """
    g = scenario.geometry
    gravity = float(scenario.plant.gravity)
    pose = np.asarray(pose, dtype=float)
    props = platform_mass_properties(scenario)
    R = kinematics.bryant_rotation(*pose[3:])
    energy = props.mass * gravity * (pose[2] + (R @ props.p_PScm)[2])
    if include_legs:
        l = kinematics.leg_vectors(pose, g)
        L = np.linalg.norm(l, axis=1)
        n_z = l[:, 2] / L
        x = L - kinematics.home_lengths(g)
        for leg, nz, xi in zip(leg_mass_properties(scenario), n_z, x):
            energy += gravity * nz * (leg.barrel_mass * leg.barrel_com + leg.rod_mass * (leg.rod_com + xi))
    return float(energy)


def static_leg_forces(pose, scenario: Scenario, include_legs: bool = True, step: float = 1e-6) -> np.ndarray:
    """Leg (actuator) forces that hold the platform at rest at ``pose``, N (6,).

    Virtual work in Bryant coordinates (note §1.1, Eq. 3-4 with qdot = 0):
    J^T U_P = dV/dq, so U_P = J^-T dV/dq with V = :func:`potential_energy`.
    Without the legs, dV/dq is the gravity wrench of the moving mass,
    [m g e_z ; T^T (R p_cm x m g e_z)]. The gradient is a central difference
    (O(step^2), about 1e-9 relative). Positive force pushes the leg longer.
    """
    kinematics.check_reachable(pose, scenario.geometry)
    q = np.asarray(pose, dtype=float)
    grad = np.empty(6)
    for k in range(6):
        dq = np.zeros(6)
        dq[k] = step
        grad[k] = (potential_energy(q + dq, scenario, include_legs)
                   - potential_energy(q - dq, scenario, include_legs)) / (2.0 * step)
    return np.linalg.solve(kinematics.jacobian(q, scenario.geometry).T, grad)


# --------------------------------------------------------------------------
# SDF text
# --------------------------------------------------------------------------


# Significant digits of the numbers in the SDF. Ten keep every configured
# value (given to at most 9-10 digits) exact and make the text independent of
# last-bit differences between math libraries (the committed file is compared
# with the generator's output); |x| < 1e-12 is written as 0.
SDF_DIGITS = 10


def _num(value: float) -> str:
    """``value`` as written in the SDF (``SDF_DIGITS`` significant digits)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value} in the SDF")
    if abs(value) < 1e-12:
        return "0"
    return f"{value:.{SDF_DIGITS}g}"


def sdf_value(value) -> np.ndarray:
    """The number(s) the plant parses from the SDF for ``value`` (rounded as written)."""
    return np.vectorize(lambda v: float(_num(v)), otypes=[float])(np.asarray(value, dtype=float))


def _vec(values) -> str:
    return " ".join(_num(v) for v in values)


def _rpy(R: np.ndarray) -> np.ndarray:
    """SDF roll-pitch-yaw of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def _inertial(mass: float, com, inertia: np.ndarray, indent: str) -> str:
    I = np.asarray(inertia, float)
    if I.ndim == 1:
        I = np.diag(I)
    return (
        f"{indent}<inertial>\n"
        f"{indent}  <pose>{_vec(com)} 0 0 0</pose>\n"
        f"{indent}  <mass>{_num(mass)}</mass>\n"
        f"{indent}  <inertia>\n"
        f"{indent}    <ixx>{_num(I[0, 0])}</ixx><ixy>{_num(I[0, 1])}</ixy><ixz>{_num(I[0, 2])}</ixz>\n"
        f"{indent}    <iyy>{_num(I[1, 1])}</iyy><iyz>{_num(I[1, 2])}</iyz><izz>{_num(I[2, 2])}</izz>\n"
        f"{indent}  </inertia>\n"
        f"{indent}</inertial>\n"
    )


def _visual(name: str, pose, shape: str, colour: str, indent: str) -> str:
    return (
        f"{indent}<visual name=\"{name}\">\n"
        f"{indent}  <pose>{_vec(pose)}</pose>\n"
        f"{indent}  <geometry>{shape}</geometry>\n"
        f"{indent}  <material><diffuse>{colour}</diffuse></material>\n"
        f"{indent}</visual>\n"
    )


def _cylinder(radius: float, length: float) -> str:
    return f"<cylinder><radius>{_num(radius)}</radius><length>{_num(length)}</length></cylinder>"


def _sphere(radius: float) -> str:
    return f"<sphere><radius>{_num(radius)}</radius></sphere>"


def _box(size) -> str:
    return f"<box><size>{_vec(size)}</size></box>"


def platform_sdf(scenario: Scenario | None = None) -> str:
    """SDF text (version 1.9, drake namespace) of the platform for ``scenario``.

    ``None`` means the default scenario. The scenario is validated first, so a
    bad value raises :class:`stewart_fapc.config.ConfigError` naming the field.
    """
    scenario = load_scenario() if scenario is None else scenario
    validate_scenario(scenario)
    g, inertia = scenario.geometry, scenario.inertia
    base_joints = np.asarray(g.base_joints, float)
    platform_joints = np.asarray(g.platform_joints, float)
    home = kinematics.home_pose(g)
    platform = platform_mass_properties(scenario)
    legs = leg_mass_properties(scenario)
    rotations = cylinder_rotations(scenario)
    # Visual sizes, rounded to mm.
    base_radius = round(float(np.max(np.linalg.norm(base_joints[:, :2], axis=1))) + 0.15, 3)
    top_radius = round(float(np.max(np.linalg.norm(platform_joints[:, :2], axis=1))) + 0.08, 3)
    plate = 0.05  # visual plate thickness, m
    payload_height = max(2.0 * (float(inertia.payload_com_height) - plate), 0.2)

    i2, i3, i4 = "    ", "      ", "        "
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by stewart_fapc.model.platform_sdf from the scenario configuration.\n"
        "     Do not edit: regenerate with `python -m stewart_fapc.model`.\n"
        "     Units SI. Leg i = cylinder_i + rod_i; prismatic_i position = stroke from mid-stroke. -->\n",
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n',
        f'  <model name="{MODEL_NAME}">\n',
        # Base: welded to the world; its mass does not matter.
        f'{i2}<link name="base">\n',
        _inertial(1000.0, [0.0, 0.0, -plate / 2], [100.0, 100.0, 200.0], i3),
        _visual("base_plate", [0, 0, -plate / 2, 0, 0, 0], _cylinder(base_radius, plate), COLOURS["base"], i3),
        f"{i2}</link>\n",
        f'{i2}<joint name="base_weld" type="fixed">\n{i3}<parent>world</parent>\n{i3}<child>base</child>\n{i2}</joint>\n',
        # Platform: free body, default pose = home.
        f'{i2}<link name="platform">\n',
        f"{i3}<pose>{_vec(home[:3])} 0 0 0</pose>\n",
        _inertial(platform.mass, platform.p_PScm, platform.I_Scm, i3),
        _visual("frame", [0, 0, plate / 2, 0, 0, 0], _cylinder(top_radius, plate), COLOURS["platform"], i3),
        _visual("payload", [0, 0, plate + payload_height / 2, 0, 0, 0],
                _box([0.8 * top_radius, 0.8 * top_radius, payload_height]), COLOURS["payload"], i3),
        f"{i2}</link>\n",
    ]
    for k in range(NUM_LEGS):
        leg, n = legs[k], k + 1
        pose = _vec(np.concatenate([base_joints[k], _rpy(rotations[k])]))
        out += [
            f'{i2}<link name="cylinder_{n}">\n',
            f"{i3}<pose>{pose}</pose>\n",
            _inertial(leg.barrel_mass, [0.0, 0.0, leg.barrel_com], leg.barrel_inertia, i3),
            _visual("barrel", [0, 0, leg.barrel_com, 0, 0, 0],
                    _cylinder(BARREL_OUTER_RADIUS, leg.barrel_length), COLOURS["barrel"], i3),
            _visual("universal", [0, 0, 0, 0, 0, 0], _sphere(1.4 * BARREL_OUTER_RADIUS), COLOURS["joint"], i3),
            f"{i2}</link>\n",
            f'{i2}<joint name="universal_{n}" type="universal">\n',
            f"{i3}<parent>base</parent>\n{i3}<child>cylinder_{n}</child>\n",
            f"{i3}<axis><xyz>1 0 0</xyz><limit><effort>0</effort></limit></axis>\n",
            f"{i3}<axis2><xyz>0 1 0</xyz><limit><effort>0</effort></limit></axis2>\n",
            f"{i2}</joint>\n",
            f'{i2}<link name="rod_{n}">\n',
            f"{i3}<pose>{pose}</pose>\n",
            _inertial(leg.rod_mass, [0.0, 0.0, leg.rod_com], leg.rod_inertia, i3),
            _visual("rod", [0, 0, leg.rod_com, 0, 0, 0], _cylinder(ROD_RADIUS, leg.rod_length), COLOURS["rod"], i3),
            _visual("ball", [0, 0, leg.home_length, 0, 0, 0], _sphere(1.4 * ROD_RADIUS), COLOURS["joint"], i3),
            f"{i2}</link>\n",
            f'{i2}<joint name="prismatic_{n}" type="prismatic">\n',
            f"{i3}<parent>cylinder_{n}</parent>\n{i3}<child>rod_{n}</child>\n",
            f"{i3}<axis>\n{i4}<xyz>0 0 1</xyz>\n",
            f"{i4}<limit><lower>{_num(g.stroke_lower)}</lower><upper>{_num(g.stroke_upper)}</upper>"
            f"<effort>{_num(PRISMATIC_EFFORT_LIMIT)}</effort></limit>\n",
            f"{i3}</axis>\n{i2}</joint>\n",
        ]
    for k in range(NUM_LEGS):
        n = k + 1
        out += [
            f"{i2}<drake:ball_constraint>\n",
            f"{i3}<drake:ball_constraint_body_A>rod_{n}</drake:ball_constraint_body_A>\n",
            f"{i3}<drake:ball_constraint_body_B>platform</drake:ball_constraint_body_B>\n",
            f"{i3}<drake:ball_constraint_p_AP>0 0 {_num(legs[k].home_length)}</drake:ball_constraint_p_AP>\n",
            f"{i3}<drake:ball_constraint_p_BQ>{_vec(platform_joints[k])}</drake:ball_constraint_p_BQ>\n",
            f"{i2}</drake:ball_constraint>\n",
        ]
    out += ["  </model>\n", "</sdf>\n"]
    return "".join(out)


# The prismatic joints' effort limit, N. Set far above any hydraulic force so
# that the limit never acts: the force limit is K_sv * valve_limit, applied by
# stewart_fapc.hydraulics.HydraulicActuator (a non-zero effort makes the joint
# an actuator).
PRISMATIC_EFFORT_LIMIT = 1.0e7


def default_sdf_path() -> Path:
    """The committed model: ``sdf/stewart_platform.sdf`` of the repository / package."""
    from stewart_fapc.config import sdf_path

    return sdf_path()


def write_sdf(path=None, scenario: Scenario | None = None) -> Path:
    """Write :func:`platform_sdf` atomically; default path: the committed model."""
    path = default_sdf_path() if path is None else Path(path)
    atomic_write_text(path, platform_sdf(scenario))
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m stewart_fapc.model",
        description="Write the platform SDF generated from a scenario (default: the default scenario "
                    "into sdf/stewart_platform.sdf).",
    )
    parser.add_argument("--scenario", help="scenario YAML (default: the repository default)")
    parser.add_argument("--out", help="output SDF path (default: sdf/stewart_platform.sdf)")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    path = write_sdf(args.out, scenario)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
