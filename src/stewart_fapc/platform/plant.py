"""The Drake plant of the hydraulic Stewart platform (issue 2, item 5; note §1.1, §2).

:func:`add_stewart_platform` generates the SDF from the scenario
(:func:`stewart_fapc.platform.sdf.platform_sdf`), loads it into a discrete
``MultibodyPlant`` (SAP solver, needed by the six ball constraints that close the
leg loops) with a ``SceneGraph``, sets gravity, **finalises the plant** and
returns a :class:`StewartPlatform` handle. Because the plant is finalised, add
any other models to the builder through your own plant, not this one.

State conventions
-----------------
* Pose ``q = [u, v, w, alpha, beta, gamma]``: {P} origin in {B} = world (m)
  and Bryant angles, R = Rx(alpha) Ry(beta) Rz(gamma) (note §2.1) -- *not*
  Drake's RollPitchYaw.
* Stroke ``x_i`` = prismatic joint position = leg length - home length (m,
  from mid-stroke). Actuator i (plant actuation input entry i) drives leg i.
* The plant's actuation input is the six prismatic forces (N), in leg order;
  feed it from :class:`stewart_fapc.platform.actuators.hydraulics.HydraulicActuator`.

Ports of the helper systems
---------------------------
``LegSensor``: input ``plant_state`` (plant state, q then v); outputs
``stroke`` (6, m) and ``stroke_rate`` (6, m/s).
``ConstraintGap``: input ``plant_state``; output ``constraint_gap`` (6, m), the
distance between each rod tip and its platform joint point.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import BasicVector

from stewart_fapc.config.schema import Scenario, plant_time_step
from stewart_fapc.config.validation import validate_scenario
from stewart_fapc.platform import batched, kinematics, sdf
from stewart_fapc.platform.kinematics import KinematicsError
from stewart_fapc.systems import LeafSystem

NUM_LEGS = kinematics.NUM_LEGS
POSE_NAMES = ("u", "v", "w", "alpha", "beta", "gamma")
POSE_RATE_NAMES = ("u_dot", "v_dot", "w_dot", "alpha_dot", "beta_dot", "gamma_dot")
# |beta| beyond this (rad) is refused: the Bryant rates are singular at 90 deg (note §2.3).
MAX_ABS_BETA = math.radians(85.0)


class StewartPlatform:
    """Handle to the platform in a diagram: plant, joints, indices and pose helpers.

    Attributes:
        plant: the (finalised) ``MultibodyPlant``.
        scene_graph: its ``SceneGraph``.
        scenario: the :class:`~stewart_fapc.config.schema.Scenario` the plant was built from.
        model_instance: the platform's model instance.
        base_body: ``RigidBody``, welded to the world.
        platform_body: ``RigidBody``, free.
        cylinder_bodies: list of 6 ``RigidBody``, leg order.
        rod_bodies: list of 6 ``RigidBody``, leg order.
        universal_joints: list of 6 joints, leg order.
        prismatic_joints: list of 6 joints, leg order.
        stroke_position_indices: (6,) int, indices of the strokes in the plant positions q.
        stroke_velocity_indices: (6,) int, indices of the stroke rates in the plant velocities v.
        actuation_input_port: the plant's actuation input (6 prismatic forces, N, leg order).
        state_output_port: the plant's state output ([q; v]).
        home_lengths: (6,) leg lengths at mid-stroke (zero prismatic position), m; equal to
            ``kinematics.home_lengths`` to the SDF's 10 significant digits.
        rod_tip_offsets: (6, 3) ball-constraint point on each rod, in the rod frame, m.
        platform_joint_offsets: (6, 3) ball-constraint point on the platform, in {P}, m.
    """

    def __init__(self, plant, scene_graph, scenario: Scenario, model_instance):
        self.plant = plant
        self.scene_graph = scene_graph
        self.scenario = scenario
        self.model_instance = model_instance
        self.geometry = scenario.geometry
        self.base_body = plant.GetBodyByName("base", model_instance)
        self.platform_body = plant.GetBodyByName("platform", model_instance)
        legs = range(1, NUM_LEGS + 1)
        self.cylinder_bodies = [plant.GetBodyByName(f"cylinder_{n}", model_instance) for n in legs]
        self.rod_bodies = [plant.GetBodyByName(f"rod_{n}", model_instance) for n in legs]
        self.universal_joints = [plant.GetJointByName(f"universal_{n}", model_instance) for n in legs]
        self.prismatic_joints = [plant.GetJointByName(f"prismatic_{n}", model_instance) for n in legs]
        self.stroke_position_indices = np.array([j.position_start() for j in self.prismatic_joints])
        self.stroke_velocity_indices = np.array([j.velocity_start() for j in self.prismatic_joints])
        self.actuation_input_port = plant.get_actuation_input_port()
        self.state_output_port = plant.get_state_output_port()
        self.num_positions = plant.num_positions()
        self.num_velocities = plant.num_velocities()
        # Our own record of the constraint points (get_ball_constraint_specs is
        # not bound), as the SDF writes them (sdf.sdf_value: 10 digits).
        self.home_lengths = sdf.sdf_value(kinematics.home_lengths(self.geometry))
        self.rod_tip_offsets = np.column_stack(
            [np.zeros(NUM_LEGS), np.zeros(NUM_LEGS), self.home_lengths]
        )
        self.platform_joint_offsets = sdf.sdf_value(self.geometry.platform_joints)
        # Universal joint parent frames in the world (the base is welded at identity).
        default_context = plant.CreateDefaultContext()
        self._X_WF = [j.frame_on_parent().CalcPoseInWorld(default_context) for j in self.universal_joints]
        self._check_structure()
        # For constraint_gap_from_state (pure numpy on the state vector).
        self._free_start = self.platform_body.floating_positions_start()
        self._universal_indices = np.array([[j.position_start(), j.position_start() + 1]
                                            for j in self.universal_joints])
        self._p_WF = np.array([X.translation() for X in self._X_WF])
        self._R_WF = np.array([X.rotation().matrix() for X in self._X_WF])

    def _check_structure(self) -> None:
        """Fail loudly if the parsed model is not what set_platform_pose assumes."""
        plant = self.plant
        if plant.num_actuators() != NUM_LEGS:
            raise RuntimeError(f"expected {NUM_LEGS} actuators (the prismatic joints), got "
                               f"{plant.num_actuators()}")
        for k, index in enumerate(plant.GetJointActuatorIndices()):
            joint = plant.get_joint_actuator(index).joint()
            if joint.index() != self.prismatic_joints[k].index():
                raise RuntimeError(f"actuator {k + 1} drives {joint.name()}, expected prismatic_{k + 1}")
        for k in range(NUM_LEGS):
            axis = np.asarray(self.prismatic_joints[k].translation_axis())
            if not np.allclose(axis, [0.0, 0.0, 1.0], atol=1e-12):
                raise RuntimeError(f"prismatic_{k + 1} axis {axis} is not the cylinder z axis")
            for frame in (self.universal_joints[k].frame_on_child(),
                          self.prismatic_joints[k].frame_on_parent(),
                          self.prismatic_joints[k].frame_on_child()):
                X = frame.GetFixedPoseInBodyFrame()
                if not X.IsNearlyIdentity(1e-12):
                    raise RuntimeError(f"leg {k + 1}: joint frame {frame.name()} is not its body frame")

    # ---------------------------------------------------------------- reading
    def _validate(self, plant_context) -> None:
        self.plant.ValidateContext(plant_context)

    def platform_pose(self, plant_context) -> np.ndarray:
        """Pose [u, v, w, alpha, beta, gamma] of {P} (m, rad, Bryant angles), (6,)."""
        self._validate(plant_context)
        X_WP = self.platform_body.EvalPoseInWorld(plant_context)
        return np.concatenate([X_WP.translation(), kinematics.bryant_angles(X_WP.rotation().matrix())])

    def platform_velocity(self, plant_context) -> np.ndarray:
        """Pose rates [u', v', w', alpha', beta', gamma'] (m/s, rad/s), (6,).

        Translational part: velocity of the {P} origin in the world; angular
        part: Bryant rates, omega_W = T(alpha, beta) rates (note §2.3).
        """
        self._validate(plant_context)
        pose = self.platform_pose(plant_context)
        V_WP = self.platform_body.EvalSpatialVelocityInWorld(plant_context)
        T = kinematics.angular_velocity_map(pose[3], pose[4])
        return np.concatenate([V_WP.translational(), np.linalg.solve(T, V_WP.rotational())])

    def strokes(self, plant_context) -> np.ndarray:
        """Strokes x (prismatic positions, from mid-stroke), m, (6,)."""
        self._validate(plant_context)
        return self.plant.GetPositions(plant_context)[self.stroke_position_indices]

    def stroke_rates(self, plant_context) -> np.ndarray:
        """Stroke rates x' (prismatic velocities), m/s, (6,)."""
        self._validate(plant_context)
        return self.plant.GetVelocities(plant_context)[self.stroke_velocity_indices]

    def leg_lengths(self, plant_context) -> np.ndarray:
        """Actuator lengths (base joint to rod tip) L_home + x, m, (6,)."""
        return self.home_lengths + self.strokes(plant_context)

    def constraint_gap(self, plant_context) -> np.ndarray:
        """Distance between each rod tip and its platform joint point, m, (6,)."""
        self._validate(plant_context)
        X_WP = self.platform_body.EvalPoseInWorld(plant_context).GetAsMatrix34()
        points = self.platform_joint_offsets @ X_WP[:, :3].T + X_WP[:, 3]
        tips = np.empty((NUM_LEGS, 3))
        for k, rod in enumerate(self.rod_bodies):
            X_WR = rod.EvalPoseInWorld(plant_context).GetAsMatrix34()
            tips[k] = X_WR[:, :3] @ self.rod_tip_offsets[k] + X_WR[:, 3]
        return np.sqrt(np.sum((tips - points) ** 2, axis=1))

    def _platform_rotations(self, q: np.ndarray) -> np.ndarray:
        """R_WP (N, 3, 3) from the free body's quaternions in the positions q (N, nq)."""
        f = self._free_start
        w, x, y, z = (q[:, f + i] for i in range(4))
        scale = 2.0 / (w * w + x * x + y * y + z * z)  # unit quaternion up to rounding
        R = np.empty((q.shape[0], 3, 3))
        R[:, 0, 0] = 1 - scale * (y * y + z * z)
        R[:, 0, 1] = scale * (x * y - w * z)
        R[:, 0, 2] = scale * (x * z + w * y)
        R[:, 1, 0] = scale * (x * y + w * z)
        R[:, 1, 1] = 1 - scale * (x * x + z * z)
        R[:, 1, 2] = scale * (y * z - w * x)
        R[:, 2, 0] = scale * (x * z - w * y)
        R[:, 2, 1] = scale * (y * z + w * x)
        R[:, 2, 2] = 1 - scale * (x * x + y * y)
        return R

    def constraint_gap_from_state(self, state) -> np.ndarray:
        """:meth:`constraint_gap` computed in numpy from plant states [q; v] (or q), m:
        (6,) for one state, (N, 6) for a batch (N, nx).

        Same result as :meth:`constraint_gap` (tested to 1e-12 m) at a fraction
        of the cost: platform pose from the free body's quaternion and
        position, rod tips from R_WC = R_WF Rx(t1) Ry(t2) and the strokes.
        """
        q = np.asarray(state, dtype=float)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        f = self._free_start
        R_WP = self._platform_rotations(q)
        points = batched.rotate_points(R_WP, self.platform_joint_offsets) + q[:, None, f + 4:f + 7]
        angles = q[:, self._universal_indices]  # (N, 6, 2): t1, t2
        sin, cos = np.sin(angles), np.cos(angles)
        # Rx(t1) Ry(t2) e_z = [sin t2, -sin t1 cos t2, cos t1 cos t2], scaled by the rod length.
        axis_F = np.empty(angles.shape[:2] + (3,))
        axis_F[..., 0] = sin[..., 1]
        axis_F[..., 1] = -sin[..., 0] * cos[..., 1]
        axis_F[..., 2] = cos[..., 0] * cos[..., 1]
        axis_F *= (self.home_lengths + q[:, self.stroke_position_indices])[..., None]
        difference = self._p_WF + batched.rotate_rows(self._R_WF, axis_F) - points
        gaps = np.sqrt((difference * difference).sum(axis=-1))
        return gaps[0] if single else gaps

    def platform_poses_from_states(self, states) -> np.ndarray:
        """Poses [u, v, w, alpha, beta, gamma] (N, 6) of {P} from plant states (N, nx),
        in numpy (equal to :meth:`platform_pose` of each state; |beta| < 90 deg)."""
        q = np.atleast_2d(np.asarray(states, dtype=float))
        R = self._platform_rotations(q)
        f = self._free_start
        angles = np.column_stack([np.arctan2(-R[:, 1, 2], R[:, 2, 2]),
                                  np.arcsin(np.clip(R[:, 0, 2], -1.0, 1.0)),
                                  np.arctan2(-R[:, 0, 1], R[:, 0, 0])])
        return np.column_stack([q[:, f + 4:f + 7], angles])

    def set_pose(self, plant_context, pose, pose_velocity=None) -> None:
        """Same as :func:`set_platform_pose` (``set_platform_pose(self, ...)``)."""
        set_platform_pose(self, plant_context, pose, pose_velocity)


def add_stewart_platform(builder, scenario: Scenario, *, validate: bool = True,
                         actuator_damping: bool = False) -> StewartPlatform:
    """Add the platform (finalised discrete SAP plant + SceneGraph) to ``builder``.

    The plant's time step, contact approximation and gravity come from
    ``scenario.plant``; geometry and masses from the scenario (the SDF text is
    generated from it and loaded with ``Parser.AddModelsFromString``).
    Returns the :class:`StewartPlatform` handle; the plant is **finalised**.
    ``validate=False``: the caller has validated ``scenario`` (internal use).
    ``actuator_damping``: the prismatic joints carry C_A (``sdf.platform_sdf``), so
    the actuation input is the force without the viscous term.
    """
    if validate:
        validate_scenario(scenario)
    config = MultibodyPlantConfig(
        time_step=plant_time_step(scenario),
        discrete_contact_approximation=scenario.plant.discrete_contact_approximation,
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    (model_instance,) = Parser(plant).AddModelsFromString(
        sdf.platform_sdf(scenario, validate=False, actuator_damping=actuator_damping), "sdf")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -float(scenario.plant.gravity)])
    plant.Finalize()
    return StewartPlatform(plant, scene_graph, scenario, model_instance)


def _checked_vector(values, names, what: str) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise KinematicsError(f"{what} must be 6 numbers, got {values!r}") from None
    if array.shape != (6,):
        raise KinematicsError(f"{what} must have shape (6,), got {array.shape}")
    for k in range(6):
        if not math.isfinite(array[k]):
            raise KinematicsError(f"{what}[{k}] ({names[k]}) is {array[k]}: must be finite")
    return array


def set_platform_pose(platform: StewartPlatform, plant_context, pose, pose_velocity=None) -> None:
    """Set every tree coordinate of the plant for the platform at ``pose``.

    Sets the free-body pose and spatial velocity of the platform, both angles
    and rates of each universal joint and each prismatic position (stroke) and
    rate, so that all six ball constraints hold exactly (gap < 1e-9 m, in
    practice ~1e-15 m) and their velocities match.

    pose : (6,) [u, v, w, alpha, beta, gamma], m and rad (Bryant).
    pose_velocity : (6,) pose rates (m/s, rad/s, Bryant rates) or None (at rest).

    Raises :class:`~stewart_fapc.platform.kinematics.KinematicsError` naming the
    component for a NaN/inf or badly shaped pose, naming the leg and limit for
    an unreachable pose (``kinematics.check_reachable``), and for
    |beta| > 85 deg (Bryant singularity).
    """
    plant = platform.plant
    plant.ValidateContext(plant_context)
    q = _checked_vector(pose, POSE_NAMES, "pose")
    qd = np.zeros(6) if pose_velocity is None else _checked_vector(
        pose_velocity, POSE_RATE_NAMES, "pose_velocity")
    if abs(q[4]) > MAX_ABS_BETA:
        raise KinematicsError(
            f"pose beta = {math.degrees(q[4]):.2f} deg is too close to the Bryant singularity "
            f"(|beta| must be <= {math.degrees(MAX_ABS_BETA):.0f} deg)"
        )
    kinematics.check_reachable(q, platform.geometry)

    R_WP = kinematics.bryant_rotation(*q[3:])
    p_WP = q[:3]
    omega_W = kinematics.angular_velocity_map(q[3], q[4]) @ qd[3:]
    v_WP = qd[:3]
    plant.SetFreeBodyPose(plant_context, platform.platform_body,
                          RigidTransform(RotationMatrix(R_WP), p_WP))
    plant.SetFreeBodySpatialVelocity(plant_context, platform.platform_body,
                                     SpatialVelocity(omega_W, v_WP))

    for k in range(NUM_LEGS):
        X_WF = platform._X_WF[k]
        r_PQ_W = R_WP @ platform.platform_joint_offsets[k]
        point = p_WP + r_PQ_W  # platform joint point Q_i in the world
        point_velocity = v_WP + np.cross(omega_W, r_PQ_W)
        l = point - X_WF.translation()
        L = float(np.linalg.norm(l))
        n = l / L
        L_dot = float(n @ point_velocity)
        n_dot = (point_velocity - n * L_dot) / L
        # Universal joint: R_WC = R_WF Rx(t1) Ry(t2) and R_WC e_z = n, i.e.
        # R_WF^T n = [sin t2, -sin t1 cos t2, cos t1 cos t2] (Drake's UniversalJoint).
        R_FW = X_WF.rotation().matrix().T
        a, a_dot = R_FW @ n, R_FW @ n_dot
        t2 = math.asin(max(-1.0, min(1.0, a[0])))
        t1 = math.atan2(-a[1], a[2])
        t2_dot = a_dot[0] / math.cos(t2)
        t1_dot = (a[1] * a_dot[2] - a[2] * a_dot[1]) / (a[1] ** 2 + a[2] ** 2)
        platform.universal_joints[k].set_angles(plant_context, [t1, t2])
        platform.universal_joints[k].set_angular_rates(plant_context, [t1_dot, t2_dot])
        platform.prismatic_joints[k].set_translation(plant_context, L - platform.home_lengths[k])
        platform.prismatic_joints[k].set_translation_rate(plant_context, L_dot)

    gap = platform.constraint_gap(plant_context)
    if np.max(gap) > 1e-9:  # a defect here, not a user error
        raise RuntimeError(f"set_platform_pose left constraint gaps {gap} m (> 1e-9 m)")


class LegSensor(LeafSystem):
    """Actuator strokes and stroke rates from the plant state.

    Input ``plant_state`` (nq + nv): the plant's state output [q; v].
    Output ``stroke`` (6, m): prismatic positions, from mid-stroke, leg order.
    Output ``stroke_rate`` (6, m/s): prismatic velocities.
    """

    __slots__ = ()

    def __init__(self, platform: StewartPlatform):
        super().__init__()
        self._positions = platform.stroke_position_indices.copy()
        self._velocities = platform.num_positions + platform.stroke_velocity_indices
        self._state_port = self.DeclareVectorInputPort(
            name="plant_state", size=platform.num_positions + platform.num_velocities)
        self.DeclareVectorOutputPort(name="stroke", size=NUM_LEGS, calc=self._calc_stroke)
        self.DeclareVectorOutputPort(name="stroke_rate", size=NUM_LEGS, calc=self._calc_stroke_rate)

    def _calc_stroke(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._state_port.Eval(context)[self._positions])

    def _calc_stroke_rate(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._state_port.Eval(context)[self._velocities])


class ConstraintGap(LeafSystem):
    """Ball-constraint gaps (rod tip to platform joint point) from the plant state.

    Input ``plant_state`` (nq + nv). Output ``constraint_gap`` (6, m), by
    :meth:`StewartPlatform.constraint_gap_from_state` (numpy; no plant context).
    """

    __slots__ = ()

    def __init__(self, platform: StewartPlatform):
        super().__init__()
        self._platform = platform
        self._state_port = self.DeclareVectorInputPort(
            name="plant_state", size=platform.num_positions + platform.num_velocities)
        self.DeclareVectorOutputPort(name="constraint_gap", size=NUM_LEGS, calc=self._calc_gap)

    def _calc_gap(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._platform.constraint_gap_from_state(self._state_port.Eval(context)))


def add_leg_sensor(builder, platform: StewartPlatform, name: str = "leg_sensor") -> LegSensor:
    """Add a :class:`LegSensor` fed by the plant state."""
    sensor = builder.AddNamedSystem(name, LegSensor(platform))
    builder.Connect(platform.state_output_port, sensor.get_input_port())
    return sensor


def add_constraint_gap(builder, platform: StewartPlatform, name: str = "constraint_gap") -> ConstraintGap:
    """Add a :class:`ConstraintGap` fed by the plant state."""
    gap = builder.AddNamedSystem(name, ConstraintGap(platform))
    builder.Connect(platform.state_output_port, gap.get_input_port())
    return gap
