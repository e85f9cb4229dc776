"""The classical washout (Reid & Nahon 1985; Nahon & Reid 1990) as a Drake diagram.

::

    specific_force f ─► AffineSystem k_t (f - g e_z) ─► Saturation ─► translational filter ─┐
       │                                                  (H(s), integrated twice: surge, sway, heave)
       └──► MatrixGain k_tilt [f_x, f_y] ─► tilt low-pass ─► TiltAngles ─► RateLimiter ─► smoothing ─┤
    angular_rate ω ─► MatrixGain k_r ─► rotational filter (s^2/D(s), integrated) ───────────────┤
                                                                                                 ▼
                         MatrixGain (sum: translation, tilt + rotation) ─► HeadCentredPose ─► pose_offset

Channels (D(s) = s^2 + 2 zeta w s + w^2 with each channel's w, zeta):

* translational: a = clip(k_t (f - g e_z), +-limit), high-passed by
  H(s) = s^2/D(s) * s/(s + w_b) (third order: the platform returns to neutral
  after a step of f; w_b = 0: the second-order s^2/D(s)), integrated twice to
  surge, sway, heave;
* tilt coordination: k_tilt [f_x, f_y] low-passed by w^2/D(s), turned into
  roll and pitch (signs below), limited in angle, then in rate (below the
  rotation perception threshold, 3 deg/s), then rounded by a critically
  damped low-pass (``tilt_smoothing_frequency``; it keeps both limits);
* rotational: k_r omega high-passed by s^2/D(s) and integrated to roll, pitch,
  yaw, added to the tilt.

Every block is discrete at ``WashoutParams.period`` (1 ms by default; the
linear filters ZOH-discretised, :mod:`stewart_fapc.cueing.filters`), so the
diagram adds no continuous state to a diagram with a discrete plant.

Signs (platform pose [u v w alpha beta gamma], x forward, y left, z up, R =
Rx(alpha) Ry(beta) Rz(gamma)): a static tilt puts g R^T e_z =
g [-cos(alpha) sin(beta), sin(alpha), cos(alpha) cos(beta)] into the cabin, so
the tilt that reproduces f_x, f_y is beta = -asin(f_x / g) (braking, f_x < 0:
beta > 0, nose down, the driver leans into the belts) and alpha = asin(f_y / g)
(a left turn, f_y > 0: right side down). The aerospace form theta = asin(f_x/g),
phi = -asin(f_y/g) is the same tilt in axes with y right and z down.

Simplifications of the classical algorithm, for a driving simulator's small
angles: the translational high-pass acts on f - g e_z in the vehicle frame
(Reid & Nahon rotate f into the inertial frame with the cabin attitude first),
and the rotational high-pass acts on omega as if it were the Bryant rates
(their T_s transformation is the identity at zero angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder
from pydrake.systems.primitives import (
    AffineSystem,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    Saturation,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from stewart_fapc.config import schema
from stewart_fapc.cueing import filters
from stewart_fapc.cueing.vehicle import VehicleMotion
from stewart_fapc.systems import LeafSystem

# ---------------------------------------------------------------- pure laws


def tilt_angles(low_pass_force, gravity: float, angle_limit: float) -> np.ndarray:
    """(roll alpha, pitch beta), rad, whose gravity component in the cabin is the
    low-passed [f_x, f_y] (m/s^2): alpha = asin(f_y/g), beta = -asin(f_x/g)
    (module docstring), each clipped to +-angle_limit; (2,) or (N, 2)."""
    # ufuncs (np.minimum/maximum), not np.clip: this runs once per 1 ms step on 2 numbers.
    ratio = np.asarray(low_pass_force, dtype=float)[..., ::-1] / gravity  # [f_y, f_x] / g
    angles = np.arcsin(np.minimum(np.maximum(ratio, -1.0), 1.0)) * _TILT_SIGNS
    return np.minimum(np.maximum(angles, -angle_limit), angle_limit)


_TILT_SIGNS = np.array([1.0, -1.0])  # alpha = +asin(f_y/g), beta = -asin(f_x/g)


def rate_limit(previous, target, max_rate: float, period: float) -> np.ndarray:
    """One step of a rate limiter: y[k+1] = y[k] + clip(u[k] - y[k], +-max_rate period)."""
    step = max_rate * period
    previous = np.asarray(previous, dtype=float)
    change = np.asarray(target, dtype=float) - previous
    return previous + np.minimum(np.maximum(change, -step), step)


def rotate_bryant(alpha, beta, gamma, r, cos=np.cos, sin=np.sin):
    """R r for R = Rx(alpha) Ry(beta) Rz(gamma) (kinematics.bryant_rotation), as
    three plane rotations; arrays broadcast, and ``cos``, ``sin`` = math's for
    one pose (a 1 ms block: numpy's overhead would dominate)."""
    x, y, z = r
    ca, sa, cb, sb, cg, sg = cos(alpha), sin(alpha), cos(beta), sin(beta), cos(gamma), sin(gamma)
    x, y = cg * x - sg * y, sg * x + cg * y  # Rz(gamma)
    x, z = cb * x + sb * z, -sb * x + cb * z  # Ry(beta)
    y, z = ca * y - sa * z, sa * y + ca * z  # Rx(alpha)
    return x, y, z


def head_centred_offset(washout_pose, head_position) -> np.ndarray:
    """{P} pose offset for a cabin that rotates about the head point r (in {P}):
    translation d = s - (R - I) r, with s the head's displacement and R the
    Bryant rotation of the angles; (6,) or (N, 6)."""
    q = np.array(washout_pose, dtype=float)
    r = np.asarray(head_position, dtype=float).reshape(3)
    rotated = rotate_bryant(q[..., 3], q[..., 4], q[..., 5], r)
    for k in range(3):
        q[..., k] -= rotated[k] - r[k]
    return q


# ---------------------------------------------------------------- Drake blocks


class TiltAngles(LeafSystem):
    """Tilt-coordination angles from the low-passed specific force (:func:`tilt_angles`).

    Input ``low_pass_specific_force`` (2, m/s^2): [f_x, f_y] after the tilt low-pass.
    Output ``tilt_target`` (2, rad): [roll alpha, pitch beta], angle-limited.
    """

    __slots__ = ()

    def __init__(self, gravity: float, angle_limit: float):
        super().__init__()
        self.gravity, self.angle_limit = float(gravity), float(angle_limit)
        self._force = self.DeclareVectorInputPort(name="low_pass_specific_force", size=2)
        self.DeclareVectorOutputPort(name="tilt_target", size=2, calc=self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        # tilt_angles on one sample, its clips on Python floats (the same IEEE operations;
        # numpy's wrappers cost more than the arithmetic here) and numpy's arcsin on the
        # same two-element array: bit-identical to tilt_angles, and runs twice per live tick.
        f_x, f_y = self._force.Eval(context).tolist()
        g, limit = self.gravity, self.angle_limit
        roll, pitch = np.arcsin(np.array([min(max(f_y / g, -1.0), 1.0),
                                          min(max(f_x / g, -1.0), 1.0)])).tolist()
        output.SetFromVector([min(max(roll * 1.0, -limit), limit),
                              min(max(pitch * -1.0, -limit), limit)])


class RateLimiter(LeafSystem):
    """Discrete rate limiter (:func:`rate_limit`), one step per period, starting at 0.

    Input ``target`` (size, any unit u). Output ``rate_limited`` (size, u): the
    state y[k], which moves towards the target by at most ``max_rate`` (u/s)
    times ``period`` (s) per step.
    """

    __slots__ = ()

    def __init__(self, max_rate: float, period: float, size: int = 2):
        super().__init__()
        self.max_rate, self.period = float(max_rate), float(period)
        self._target = self.DeclareVectorInputPort(name="target", size=size)
        state = self.DeclareDiscreteState(size)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self.period, offset_sec=0.0,
                                                update=self._update)
        self.DeclareStateOutputPort("rate_limited", state)

    def _update(self, context, discrete_state) -> None:
        # rate_limit on Python floats (the same IEEE operations, bit-identical).
        previous = context.get_discrete_state_vector().value().tolist()
        step = self.max_rate * self.period
        discrete_state.get_mutable_vector().SetFromVector(
            [y + min(max(u - y, -step), step)
             for y, u in zip(previous, self._target.Eval(context).tolist())])


class HeadCentredPose(LeafSystem):
    """{P} pose offset of a cabin rotating about the head (:func:`head_centred_offset`).

    Input ``washout_pose`` (6, m and rad): head displacement and Bryant angles.
    Output ``pose_offset`` (6, m and rad): [u v w alpha beta gamma] from home.
    """

    __slots__ = ()

    def __init__(self, head_position):
        super().__init__()
        self.head_position = np.asarray(head_position, dtype=float).reshape(3)
        self._pose = self.DeclareVectorInputPort(name="washout_pose", size=6)
        self.DeclareVectorOutputPort(name="pose_offset", size=6, calc=self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        q = self._pose.Eval(context).tolist()
        r = self.head_position.tolist()
        rotated = rotate_bryant(q[3], q[4], q[5], r, cos=math.cos, sin=math.sin)
        output.SetFromVector([q[k] - rotated[k] + r[k] for k in range(3)] + q[3:])


@dataclass
class WashoutHandles:
    """What :func:`add_washout` added: the subsystems by name."""

    diagram: object
    systems: dict


def _scaled(params: schema.WashoutParams, scale: float):
    """Translational, tilt and rotational scales times a common factor ``scale``."""
    return (scale * np.asarray(params.translational_scale, float), scale * float(params.tilt_scale),
            scale * np.asarray(params.rotational_scale, float))


def make_washout_diagram(params: schema.WashoutParams, head_position=(0.0, 0.0, 0.0),
                         rotation_centre: str = "platform", scale: float = 1.0):
    """The washout as one Drake ``Diagram`` (module docstring) and its subsystems.

    Input ports: ``specific_force`` (3, m/s^2, f = a - g, vehicle frame) and
    ``angular_rate`` (3, rad/s). Output ports: ``pose_offset`` (6, m and rad,
    the platform pose from home), ``tilt_angles`` (2, rad: roll, pitch of the
    tilt coordination, rate-limited and smoothed) and ``translational_acceleration`` (3, m/s^2: the
    high-passed scaled acceleration the translation reproduces).

    ``rotation_centre``: "platform" (rotations about the {P} origin) or "head"
    (about ``head_position`` in {P}, m: the translational channel then moves
    the head). ``scale`` multiplies the three channels' scales (used to find the
    largest scale that fits the workspace).
    """
    h = float(params.period)
    k_t, k_tilt, k_r = _scaled(params, scale)
    g = float(params.gravity)
    builder = DiagramBuilder()
    add = builder.AddNamedSystem
    # Translational: a = clip(k_t (f - g e_z), +-limit).
    scale_t = add("translational_scale", AffineSystem(
        np.zeros((0, 0)), np.zeros((0, 3)), np.zeros(0), np.zeros((3, 0)), np.diag(k_t),
        -k_t * np.array([0.0, 0.0, g])))
    limit = np.asarray(params.translational_limit, dtype=float)
    saturation = add("translational_limit", Saturation(-limit, limit))
    translational = add("translational_filter", filters.filter_system(filters.block_diagonal([
        filters.translational_filter(w, z, b) for w, z, b in zip(
            params.translational_frequency, params.translational_damping,
            params.translational_break_frequency)]), h))
    # Tilt coordination.
    select = np.zeros((2, 3))
    select[0, 0] = select[1, 1] = k_tilt
    scale_tilt = add("tilt_scale", MatrixGain(select))
    low_pass = add("tilt_low_pass", filters.filter_system(filters.block_diagonal(
        [filters.tilt_low_pass(params.tilt_frequency, params.tilt_damping)] * 2), h))
    angles = add("tilt_angles", TiltAngles(g, params.tilt_angle_limit))
    limiter = add("tilt_rate_limiter", RateLimiter(params.tilt_rate_limit, h, size=2))
    tilt = limiter.GetOutputPort("rate_limited")
    if params.tilt_smoothing_frequency > 0:
        # Critically damped: a non-negative impulse response of unit gain keeps both limits.
        smoothing = add("tilt_smoothing", filters.filter_system(filters.block_diagonal(
            [filters.tilt_low_pass(params.tilt_smoothing_frequency, 1.0)] * 2), h))
        builder.Connect(tilt, smoothing.get_input_port())
        tilt = smoothing.get_output_port()
    # Rotational.
    scale_r = add("rotational_scale", MatrixGain(np.diag(k_r)))
    rotational = add("rotational_filter", filters.filter_system(filters.block_diagonal([
        filters.rotational_filter(w, z) for w, z in zip(params.rotational_frequency,
                                                        params.rotational_damping)]), h))
    # Sum: [translational outputs (9: positions first), tilt (2), rotational (6: angles first)].
    mux = add("channels", Multiplexer([9, 2, 6]))
    combine = np.zeros((6, 17))
    combine[:3, :3] = np.eye(3)  # surge, sway, heave
    combine[3, 9] = combine[4, 10] = 1.0  # tilt roll, pitch
    combine[3:6, 11:14] = np.eye(3)  # rotational roll, pitch, yaw
    total = add("washout_pose", MatrixGain(combine))

    connect = builder.Connect
    builder.ExportInput(scale_t.get_input_port(), "specific_force")
    builder.ConnectInput("specific_force", scale_tilt.get_input_port())
    builder.ExportInput(scale_r.get_input_port(), "angular_rate")
    connect(scale_t.get_output_port(), saturation.get_input_port())
    connect(saturation.get_output_port(), translational.get_input_port())
    connect(scale_tilt.get_output_port(), low_pass.get_input_port())
    connect(low_pass.get_output_port(), angles.GetInputPort("low_pass_specific_force"))
    connect(angles.GetOutputPort("tilt_target"), limiter.GetInputPort("target"))
    connect(scale_r.get_output_port(), rotational.get_input_port())
    connect(translational.get_output_port(), mux.get_input_port(0))
    connect(tilt, mux.get_input_port(1))
    connect(rotational.get_output_port(), mux.get_input_port(2))
    connect(mux.get_output_port(), total.get_input_port())
    if rotation_centre == "head":
        centre = add("head_centred_pose", HeadCentredPose(head_position))
        connect(total.get_output_port(), centre.GetInputPort("washout_pose"))
        builder.ExportOutput(centre.GetOutputPort("pose_offset"), "pose_offset")
    elif rotation_centre == "platform":
        builder.ExportOutput(total.get_output_port(), "pose_offset")
    else:
        raise ValueError(f"rotation_centre: unknown value {rotation_centre!r}; choose one of "
                         f"{list(schema.ROTATION_CENTRES)}")
    builder.ExportOutput(tilt, "tilt_angles")
    acceleration = add("translational_acceleration", MatrixGain(np.eye(9)[6:]))
    connect(translational.get_output_port(), acceleration.get_input_port())
    builder.ExportOutput(acceleration.get_output_port(), "translational_acceleration")
    diagram = builder.Build()
    diagram.set_name("classical_washout")
    return diagram


def add_washout(builder, params: schema.WashoutParams, name: str = "washout", **options):
    """Add :func:`make_washout_diagram` (``options`` passed on) to ``builder`` as ``name``."""
    return builder.AddNamedSystem(name, make_washout_diagram(params, **options))


@dataclass
class WashoutResponse:
    """The washout's outputs on a vehicle motion, at t_k = k period."""

    times: np.ndarray  # (N,) s
    pose_offset: np.ndarray  # (N, 6) m, rad
    tilt_angles: np.ndarray  # (N, 2) rad
    translational_acceleration: np.ndarray  # (N, 3) m/s^2


def run_washout(params: schema.WashoutParams, vehicle: VehicleMotion, duration: float | None = None,
                head_position=(0.0, 0.0, 0.0), rotation_centre: str = "platform",
                scale: float = 1.0) -> WashoutResponse:
    """Simulate the washout diagram on ``vehicle`` from rest for ``duration`` s
    (default: the vehicle data's end), sampled at its period."""
    duration = vehicle.end_time if duration is None else float(duration)
    h = float(params.period)
    steps = int(math.floor(duration / h + 1e-9))
    builder = DiagramBuilder()
    times = vehicle.times
    values = np.hstack([vehicle.specific_force, vehicle.angular_rate]).T
    source = builder.AddNamedSystem("vehicle", TrajectorySource(
        PiecewisePolynomial.FirstOrderHold(times, values)))  # held outside the data
    washout = add_washout(builder, params, head_position=head_position,
                          rotation_centre=rotation_centre, scale=scale)
    split = builder.AddNamedSystem("split", MatrixGain(np.eye(6)[:3]))
    rates = builder.AddNamedSystem("split_rates", MatrixGain(np.eye(6)[3:]))
    builder.Connect(source.get_output_port(), split.get_input_port())
    builder.Connect(source.get_output_port(), rates.get_input_port())
    builder.Connect(split.get_output_port(), washout.GetInputPort("specific_force"))
    builder.Connect(rates.get_output_port(), washout.GetInputPort("angular_rate"))
    loggers = {name: LogVectorOutput(washout.GetOutputPort(name), builder, publish_period=h)
               for name in ("pose_offset", "tilt_angles", "translational_acceleration")}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(steps * h)
    context = simulator.get_context()
    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    sample_times = np.asarray(logs["pose_offset"].sample_times())
    keep = np.concatenate([[True], np.diff(sample_times) > 0.5 * h])  # one sample per tick
    data = {name: np.asarray(log.data()).T[keep][:steps + 1] for name, log in logs.items()}
    return WashoutResponse(times=sample_times[keep][:steps + 1], **data)
