"""The plant on MuJoCo: a Drake system that advances MuJoCo once per control period.

:class:`MujocoPlatform` runs the model of :func:`stewart_fapc.platform.mjcf.platform_mjcf`
(the SDF's model) in MuJoCo. One periodic discrete update at offset 0 (t_k = k h)
advances MuJoCo by n = h / step steps under the input held over the period, in
two calls (``mj_step(n - 1)``, record, ``mj_step(1)``): no Python runs per MuJoCo
step, and every output is a state output port (evaluating it runs no Python).

Timing (the convention of the project's discrete Drake plant)
-------------------------------------------------------------
The update at t_k reads the input present at t_k (the project's
``CommandHold`` samples u[k] at t_k - 10 us) and leaves on [t_k, t_{k+1}) the
physical state at t_{k+1}, so the controller's tick k+1 (which reads the
pre-update state at t_{k+1}) sees x(t_{k+1}), as with the Drake plant.

The whole MuJoCo state (``mjSTATE_INTEGRATION``: time, qpos, qvel, the solver's
warm start, ctrl, ...) is discrete state of the context: runs repeat, contexts
are independent and the MjData is only scratch.

The states on the outputs are in the Drake ``MultibodyPlant``'s order and
conventions (:class:`MujocoStateMap`), so the standalone Drake plant of the same
SDF (``MujocoPlatform.kinematics``, a :class:`~stewart_fapc.platform.plant.StewartPlatform`)
computes poses and constraint gaps from a logged ``plant_state`` exactly as for
the Drake engine.
"""

from __future__ import annotations

import mujoco
import numpy as np
from pydrake.systems.framework import DiagramBuilder

from stewart_fapc.config.schema import Scenario, plant_time_step
from stewart_fapc.config.validation import validate_scenario
from stewart_fapc.platform import kinematics
from stewart_fapc.platform import model as platform_model
from stewart_fapc.platform.mjcf import platform_mjcf
from stewart_fapc.platform.plant import (
    StewartPlatform,
    add_stewart_platform,
    set_platform_pose,
)
from stewart_fapc.platform.actuators.servo_valve import (
    ServoValveLaw,
    ServoValveStepper,
)
from stewart_fapc.platform.mujoco_servo import MujocoServoPeriod
from stewart_fapc.systems import LeafSystem

NUM_LEGS = kinematics.NUM_LEGS
ACTUATIONS = ("valve", "position_loop")  # the inputs this system offers
# Everything mj_step reads (time, qpos, qvel, act, warm start, ctrl, applied forces, ...).
MUJOCO_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
# Discrete state groups.
_PLANT_STATE, _STROKE, _STROKE_RATE, _STROKE_ACCELERATION, _MUJOCO, _SERVO = range(6)


def _rotation(quaternion_wxyz) -> np.ndarray:
    matrix = np.empty(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(quaternion_wxyz, dtype=float))
    return matrix.reshape(3, 3)


class MujocoStateMap:
    """MuJoCo (qpos, qvel) <-> the Drake plant state [q; v] of the same model.

    Drake: free body q = quaternion (w x y z) then position, v = angular
    velocity in the world then translational velocity in the world; universal
    joint q0, q1; prismatic x. MuJoCo: free joint qpos = position then
    quaternion, qvel = linear velocity in the world then angular velocity in
    the **body** frame (hence ω_W = R_WP ω_P); hinges ``universal_i_x``,
    ``universal_i_y``; slide ``prismatic_i``. The index arrays come from both
    models' own joint addresses, so the map follows any declaration order.
    """

    def __init__(self, model: mujoco.MjModel, platform: StewartPlatform):
        self.num_positions, self.num_velocities = platform.num_positions, platform.num_velocities
        if (model.nq, model.nv) != (self.num_positions, self.num_velocities):
            raise RuntimeError(f"MuJoCo model has nq, nv = {model.nq}, {model.nv}; the Drake plant "
                               f"{self.num_positions}, {self.num_velocities}")

        def joint(name: str) -> int:
            index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if index < 0:
                raise RuntimeError(f"MuJoCo model has no joint {name!r}")
            return index

        q_drake, q_mujoco, v_drake, v_mujoco = [], [], [], []
        for k in range(NUM_LEGS):
            n = k + 1
            for axis, name in enumerate((f"universal_{n}_x", f"universal_{n}_y")):
                j = joint(name)
                q_drake.append(platform.universal_joints[k].position_start() + axis)
                v_drake.append(platform.universal_joints[k].velocity_start() + axis)
                q_mujoco.append(model.jnt_qposadr[j])
                v_mujoco.append(model.jnt_dofadr[j])
            j = joint(f"prismatic_{n}")
            q_drake.append(platform.prismatic_joints[k].position_start())
            v_drake.append(platform.prismatic_joints[k].velocity_start())
            q_mujoco.append(model.jnt_qposadr[j])
            v_mujoco.append(model.jnt_dofadr[j])
        j = joint("platform")
        q_free, v_free = model.jnt_qposadr[j], model.jnt_dofadr[j]
        f_q = platform.platform_body.floating_positions_start()
        f_v = platform.platform_body.floating_velocities_start_in_v()
        q_drake += list(range(f_q, f_q + 7))  # quaternion (4), position (3)
        q_mujoco += [q_free + 3, q_free + 4, q_free + 5, q_free + 6, q_free, q_free + 1, q_free + 2]
        v_drake += list(range(f_v, f_v + 6))  # angular (3), translational (3)
        v_mujoco += [v_free + 3, v_free + 4, v_free + 5, v_free, v_free + 1, v_free + 2]
        # Drake index i holds MuJoCo entry perm[i].
        self._q_perm = np.empty(self.num_positions, dtype=int)
        self._q_perm[q_drake] = q_mujoco
        self._v_perm = np.empty(self.num_velocities, dtype=int)
        self._v_perm[v_drake] = v_mujoco
        for perm, size, what in ((self._q_perm, model.nq, "positions"), (self._v_perm, model.nv, "velocities")):
            if sorted(perm) != list(range(size)):
                raise RuntimeError(f"the {what} of the two models do not map one to one")
        self._quaternion = slice(q_free + 3, q_free + 7)
        self._angular = slice(v_free + 3, v_free + 6)  # in MuJoCo's qvel
        nq = self.num_positions
        self._drake_angular = slice(nq + f_v, nq + f_v + 3)  # in the Drake state
        self._omega = np.empty(3)
        self.stroke_position_indices = platform.stroke_position_indices.copy()
        self.stroke_velocity_indices = nq + platform.stroke_velocity_indices

    def to_plant_state(self, qpos, qvel, out: np.ndarray | None = None) -> np.ndarray:
        """Drake [q; v] from MuJoCo's qpos, qvel (into ``out`` if given, (nq + nv,))."""
        nq = self.num_positions
        x = np.empty(nq + self.num_velocities) if out is None else out
        qpos.take(self._q_perm, out=x[:nq])  # (the methods: no numpy wrapper per call)
        qvel.take(self._v_perm, out=x[nq:])
        # omega_W = R_WP omega_P (this runs twice per control period: one MuJoCo call).
        mujoco.mju_rotVecQuat(self._omega, x[self._drake_angular], qpos[self._quaternion])
        x[self._drake_angular] = self._omega
        return x

    def to_mujoco(self, plant_state) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) from a Drake [q; v]."""
        x = np.asarray(plant_state, dtype=float)
        qpos = np.empty(self.num_positions)
        qpos[self._q_perm] = x[:self.num_positions]
        qvel = np.empty(self.num_velocities)
        qvel[self._v_perm] = x[self.num_positions:]
        qvel[self._angular] = _rotation(qpos[self._quaternion]).T @ qvel[self._angular]
        return qpos, qvel


def steps_per_period(period: float, step: float) -> int:
    """n = period / step, which must be a whole number >= 1."""
    n = round(period / step)
    if n < 1 or abs(period / step - n) > 1e-9:
        raise ValueError(f"period: {period} s must be a whole multiple of the plant step "
                         f"(plant.time_step) {step} s")
    return n


class MujocoPlatform(LeafSystem):
    """The platform plant on MuJoCo, advanced once per control period h.

    Input (one of, by ``actuation``):
        - ``valve_command`` (6, V): U_A, saturated in MuJoCo at +-valve_limit
          (``actuation="valve"``, the default); actuator force K_sv sat(U_A).
        - ``reference`` (6, m): stroke reference r of an analog P loop evaluated
          at every MuJoCo step (``actuation="position_loop"``, the
          identification experiment): force K_sv clip(K_p (r - x) + U_ff, +-U_max).

    Outputs (all state outputs):
        - ``plant_state`` (nq + nv): [q; v] in the Drake plant's order and
          conventions (m, rad, quaternion; m/s, rad/s), the same size and layout
          as ``StewartPlatform.state_output_port``.
        - ``stroke`` (6, m): prismatic positions from mid-stroke, leg order.
        - ``stroke_rate`` (6, m/s): prismatic velocities.
        - ``stroke_acceleration`` (6, m/s^2): their change over the last MuJoCo step / step.

    With ``actuator.model: servo-valve`` also ``chamber_pressures`` (12, Pa),
    ``spool_position`` (6) and ``valve_flags`` (12), read from the held valve state.
    The rest of Eq. 5, - C_A x' - F_c (dry friction), is the slide joints'
    damping and friction loss (:mod:`stewart_fapc.platform.mjcf`); with the servo
    valve the whole joint force is its chambers' (``actuation="force"`` MJCF).

    Args:
        scenario: geometry, masses, actuator and ``plant`` (time_step, which
            must divide ``period``; integrator; gravity).
        period: control period h, s (one MuJoCo call per period).
        actuation: "valve" or "position_loop".
        position_gain: K_p, V/m (number or 6); default
            ``control.nominal.kp_ksv / actuator.spool_constant`` ("position_loop").
        feedforward: U_ff, V (number or 6; default 0) ("position_loop").

    Attributes: ``model`` (MjModel), ``mjcf`` (its text), ``kinematics`` (a
    standalone :class:`~stewart_fapc.platform.plant.StewartPlatform` of the same
    SDF, for poses and gaps from a ``plant_state``), ``state_map``
    (:class:`MujocoStateMap`), ``time_step``, ``period``, ``steps_per_period``,
    ``num_positions``, ``num_velocities``, ``state_output_port``.
    The MjData is shared scratch: one thread per system. A non-finite input
    raises ``RuntimeError`` naming the port, actuator and time; so does a
    diverging MuJoCo state (the MJCF turns MuJoCo's silent autoreset off).
    """

    __slots__ = ()

    def __init__(self, scenario: Scenario, period: float, *, actuation: str = "valve",
                 position_gain=None, feedforward=None, validate: bool = True):
        super().__init__()
        if validate:
            validate_scenario(scenario)
        if actuation not in ACTUATIONS:
            raise ValueError(f"actuation: unknown value {actuation!r}; choose one of {list(ACTUATIONS)}")
        # (the MJCF's "force" actuation is this system's own choice for the servo valve)
        self.scenario, self.actuation = scenario, actuation
        self.time_step = plant_time_step(scenario)
        self.period = float(period)
        self.steps_per_period = steps_per_period(self.period, self.time_step)
        if actuation == "position_loop" and position_gain is None:
            position_gain = scenario.control.nominal.kp_ksv / scenario.actuator.spool_constant
        # With the servo valve the joint force comes from its chambers, stepped here at
        # every MuJoCo step (one mj_step call per step, in one compiled loop per period):
        # the valve's flow couples to the motion within the period.
        self.servo = None
        if scenario.actuator.model == "servo-valve":
            g = scenario.geometry
            law = ServoValveLaw(scenario.actuator, g.stroke_lower, g.stroke_upper)
            self.servo = ServoValveStepper(law, self.time_step)
            self._gain = None if position_gain is None else np.broadcast_to(
                np.asarray(position_gain, dtype=float), (NUM_LEGS,))
            self._feedforward = np.zeros(NUM_LEGS) if feedforward is None else np.broadcast_to(
                np.asarray(feedforward, dtype=float), (NUM_LEGS,))
            self.mjcf = platform_mjcf(scenario, validate=False, actuation="force")
        else:
            self.mjcf = platform_mjcf(scenario, validate=False, actuation=actuation,
                                      position_gain=position_gain, feedforward=feedforward)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self._data = mujoco.MjData(self.model)
        # The standalone Drake plant: kept with its diagram (which owns it).
        builder = DiagramBuilder()
        self.kinematics = add_stewart_platform(builder, scenario, validate=False)
        self._kinematics_diagram = builder.Build()
        self._kinematics_context = self.kinematics.plant.CreateDefaultContext()
        self.state_map = MujocoStateMap(self.model, self.kinematics)
        self.num_positions = self.state_map.num_positions
        self.num_velocities = self.state_map.num_velocities
        self._state_size = mujoco.mj_stateSize(self.model, MUJOCO_STATE)
        slides = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, f"prismatic_{k + 1}")
                  for k in range(NUM_LEGS)]
        self._slide_q = self.model.jnt_qposadr[slides]
        self._slide_v = self.model.jnt_dofadr[slides]
        if self.servo is not None:  # the period's loop, compiled (platform.mujoco_servo)
            self._servo_period = MujocoServoPeriod(self.model, self._data, self.servo,
                                                   self._slide_q, self._slide_v, self._gain,
                                                   self._feedforward)

        groups = self._pose_groups(kinematics.home_pose(scenario.geometry), None)
        # In the order _PLANT_STATE ... _MUJOCO.
        indices = [self.DeclareDiscreteState(group) for group in groups]
        input_name = "valve_command" if actuation == "valve" else "reference"
        self._input = self.DeclareVectorInputPort(name=input_name, size=NUM_LEGS)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self.period, offset_sec=0.0,
                                                update=self._advance)
        self.state_output_port = self.DeclareStateOutputPort("plant_state", indices[_PLANT_STATE])
        self.DeclareStateOutputPort("stroke", indices[_STROKE])
        self.DeclareStateOutputPort("stroke_rate", indices[_STROKE_RATE])
        self.DeclareStateOutputPort("stroke_acceleration", indices[_STROKE_ACCELERATION])
        if self.servo is not None:  # the hydraulic signals, read at the ticks (Python slices)
            n = NUM_LEGS
            for port, (start, stop) in (("spool_position", (0, n)),
                                        ("chamber_pressures", (2 * n, 4 * n)),
                                        ("valve_flags", (4 * n, 6 * n))):
                self.DeclareVectorOutputPort(
                    name=port, size=stop - start, prerequisites_of_calc={self.xd_ticket()},
                    calc=lambda context, out, start=start, stop=stop: out.SetFromVector(
                        context.get_discrete_state(_SERVO).value()[start:stop]))

    # ------------------------------------------------------------ state
    def _write_outputs(self, vectors, rate_before) -> None:
        """Fill the output groups ``vectors`` (plant_state, stroke, stroke_rate,
        stroke_acceleration, mujoco: writable arrays) from the MjData, in place."""
        data = self._data
        plant, stroke, rate, acceleration, state = vectors
        self.state_map.to_plant_state(data.qpos, data.qvel, plant)
        data.qpos.take(self._slide_q, out=stroke)
        data.qvel.take(self._slide_v, out=rate)
        np.subtract(rate, rate_before, out=acceleration)
        acceleration /= self.time_step
        mujoco.mj_getState(self.model, data, state, MUJOCO_STATE)

    def _groups_from_data(self) -> list[np.ndarray]:
        """The output groups of the MjData at rest (stroke_acceleration 0)."""
        groups = [np.empty(self.num_positions + self.num_velocities), np.empty(NUM_LEGS),
                  np.empty(NUM_LEGS), np.empty(NUM_LEGS), np.empty(self._state_size)]
        self._write_outputs(groups, self._data.qvel[self._slide_v])
        return groups

    def _servo_state(self, pose) -> np.ndarray:
        """The servo valve at rest holding the gravity load at ``pose`` (or [0] without it)."""
        if self.servo is None:
            return np.zeros(1)
        return self.servo.law.steady_state(platform_model.static_leg_forces(pose, self.scenario)).to_vector()

    def _pose_groups(self, pose, pose_velocity) -> list[np.ndarray]:
        """The discrete state at ``pose`` (Drake's set_platform_pose: constraints exact)."""
        set_platform_pose(self.kinematics, self._kinematics_context, pose, pose_velocity)
        qpos, qvel = self.state_map.to_mujoco(
            self.kinematics.plant.GetPositionsAndVelocities(self._kinematics_context))
        data = self._data
        mujoco.mj_resetData(self.model, data)
        data.qpos[:], data.qvel[:] = qpos, qvel
        return self._groups_from_data() + [self._servo_state(pose)]

    def set_pose(self, context, pose, pose_velocity=None) -> None:
        """Put the platform at ``pose`` (6: m, rad, Bryant), at rest or with ``pose_velocity``
        (6: m/s, rad/s, Bryant rates), every coordinate consistent with the constraints.

        ``context``: this system's context or a root context containing it;
        ``stroke_acceleration`` is 0; MuJoCo's warm start and time are reset. Errors as
        :func:`~stewart_fapc.platform.plant.set_platform_pose` (unreachable pose,
        non-finite component).
        """
        context = self._own_context(context)
        for index, value in enumerate(self._pose_groups(pose, pose_velocity)):
            context.SetDiscreteState(index, value)

    # ------------------------------------------------------------ context-free use
    def reset_data(self, pose, pose_velocity=None) -> list[np.ndarray]:
        """Put the scratch MjData at ``pose`` as :meth:`set_pose` does and return the discrete
        state groups set_pose would set (plant_state, stroke, stroke_rate, stroke_acceleration,
        mujoco, servo): the start of a run without a context (:mod:`stewart_fapc.loop.twin`,
        which then steps :attr:`data` itself, as ``_advance`` does)."""
        return self._pose_groups(pose, pose_velocity)

    @property
    def data(self) -> mujoco.MjData:
        """The scratch MjData (one thread per system)."""
        return self._data

    @property
    def slide_addresses(self) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) addresses of the six prismatic joints, leg order."""
        return self._slide_q, self._slide_v

    @property
    def servo_period(self):
        """The compiled period with the servo valve (:class:`MujocoServoPeriod`), or None."""
        return self._servo_period if self.servo is not None else None

    def _own_context(self, context):
        try:
            self.ValidateContext(context)
            return context
        except (RuntimeError, ValueError):
            return self.GetMyMutableContextFromRoot(context)

    def mujoco_state(self, context) -> np.ndarray:
        """The whole MuJoCo state (``mjSTATE_INTEGRATION``) held in ``context``."""
        return self._own_context(context).get_discrete_state(_MUJOCO).CopyToVector()

    # ------------------------------------------------------------ update
    def _advance(self, context, discrete_state) -> None:
        command = self._input.Eval(context)
        total = float(np.add.reduce(command))
        if total - total != 0.0 and not np.all(np.isfinite(command)):  # NaN/inf (fast path first)
            leg = int(np.flatnonzero(~np.isfinite(command))[0])
            raise RuntimeError(f"MujocoPlatform: input {self._input.get_name()} of actuator {leg + 1} "
                               f"is {command[leg]} at t = {context.get_time():.6g} s")
        model, data = self.model, self._data
        mujoco.mj_setState(model, data, context.get_discrete_state(_MUJOCO).value(), MUJOCO_STATE)
        if self.servo is not None:
            servo, rate_before = self._step_servo(context.get_discrete_state(_SERVO).value(), command)
        else:
            data.ctrl[:] = command
            if self.steps_per_period > 1:
                mujoco.mj_step(model, data, self.steps_per_period - 1)
            rate_before = data.qvel[self._slide_v]  # (a copy: fancy indexing)
            mujoco.mj_step(model, data, 1)
        vectors = [discrete_state.get_mutable_vector(index).get_mutable_value()
                   for index in (_PLANT_STATE, _STROKE, _STROKE_RATE, _STROKE_ACCELERATION, _MUJOCO)]
        self._write_outputs(vectors, rate_before)
        # The MJCF disables MuJoCo's autoreset, so a diverged state stays visible: NaN, inf
        # or past mjMAXVAL (one reduction instead of an element-wise check).
        total = float(np.add.reduce(vectors[0]))
        if not abs(total) < mujoco.mjMAXVAL:
            raise RuntimeError(f"MujocoPlatform: MuJoCo diverged (NaN or huge qpos/qvel) in the period "
                               f"from t = {context.get_time():.6g} s; inputs {command}")
        if self.servo is not None:
            discrete_state.get_mutable_vector(_SERVO).SetFromVector(servo)

    def _step_servo(self, servo_vector, command) -> np.ndarray:
        """The period with the servo valve: per MuJoCo step, the force of the chambers' pressures
        (and the seal friction) at the step's start, one mj_step, then the valve's step with the
        moved piston (mechanics first, then the oil: the stable order,
        :class:`~stewart_fapc.platform.actuators.servo_valve_block.ServoValveActuator`), in one
        compiled loop (:class:`~stewart_fapc.platform.mujoco_servo.MujocoServoPeriod`; the seal
        friction is the MJCF's friction loss, implicit). ``command``: U_A (V), or the P loop's
        reference (m). Returns the new servo state vector and the stroke rates before the last
        step."""
        return self._servo_period.advance(servo_vector, command, self.steps_per_period)
