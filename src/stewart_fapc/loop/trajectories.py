"""Reference trajectories: platform motion cues mapped to actuator references.

A pose trajectory q(t) = home + dq(t) in the Bryant convention (kinematics)
is mapped to the actuator references by inverse kinematics with analytic
rates: x_d = L(q) - L_home, xdot_d = J qdot, xddot_d = J qddot + Jdot qdot
(:func:`stewart_fapc.platform.kinematics.leg_motion`; no finite differences).

Two sources, chosen by the scenario's ``reference``:

* :class:`MotionCue` — a sum of sines per DOF times a C2 ramp, so the
  platform starts from rest at home (``schema.MotionCueReference``);
* :class:`PoseSeries` — a pose time series from CSV, interpolated by a C2
  cubic spline (``schema.CsvPoseReference``);
* :class:`WashoutTrajectory` — vehicle motion through the classical washout
  (``schema.WashoutReference``, :mod:`stewart_fapc.cueing`): a
  :class:`PoseSeries` of the washout diagram's poses at its period.

Both are callables ``reference(t) -> (x_d, xdot_d, xddot_d)`` (each (6,) for
a scalar t, (N, 6) for an array), which is what
``stewart_fapc.control.blocks.timing.TickReference`` samples. :func:`validate_reference`
rejects, before any simulation, a trajectory that leaves the stroke limits,
naming the time and the leg.
"""

from __future__ import annotations

import contextlib
import logging
import math
from pathlib import Path

import numpy as np

from stewart_fapc import files
from stewart_fapc.config import schema, validation
from stewart_fapc.cueing import vehicle as vehicles
from stewart_fapc.cueing import algorithms, workspace
from stewart_fapc.platform import kinematics

POSE_COLUMNS = ("time",) + schema.POSE_DOFS
LOG = logging.getLogger(__name__)  # a library's logger: the application shows it (the CLI echoes
LOG.addHandler(logging.NullHandler())  # a run's warnings from its metrics["warnings"])


class ReferenceError(ValueError):
    """A reference trajectory is malformed or leaves the workspace."""


def _smoothstep(t: np.ndarray, ramp: float):
    """Quintic ramp w(t) with w, w', w'' = 0 at t = 0 and 1, 0, 0 at t = ramp."""
    if ramp <= 0:
        one = np.ones_like(t)
        return one, 0 * t, 0 * t
    s = np.clip(t / ramp, 0.0, 1.0)
    inside = (t > 0) & (t < ramp)
    w = s**3 * (10 - 15 * s + 6 * s**2)
    wd = np.where(inside, 30 * s**2 * (1 - s) ** 2 / ramp, 0.0)
    wdd = np.where(inside, 60 * s * (1 - s) * (1 - 2 * s) / ramp**2, 0.0)
    return w, wd, wdd


class PoseTrajectory:
    """Base: subclasses give ``pose_offset(t) -> (dq, dqd, dqdd)`` (N, 6)."""

    def __init__(self, geometry: schema.Geometry):
        self.geometry = geometry
        self.warnings: list[str] = []  # what the run should log (SimulationResult.metrics)
        self._home = kinematics.home_pose(geometry)
        self._home_lengths = kinematics.home_lengths(geometry)

    def pose_offset(self, t: np.ndarray):  # pragma: no cover - abstract
        """The pose offset from home at times ``t`` (s) and its first two derivatives, each (N, 6)
        in m and rad.
        """
        raise NotImplementedError

    def pose(self, t):
        """Pose, pose rates and pose accelerations at t: (q, qd, qdd)."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        dq, dqd, dqdd = self.pose_offset(times)
        q = self._home + dq
        if np.ndim(t) == 0:
            return q[0], dqd[0], dqdd[0]
        return q, dqd, dqdd

    def __call__(self, t, check: bool = True):
        """Actuator references (x_d m, xdot_d m/s, xddot_d m/s^2) at t.

        ``check``: reject a pose past the stroke limits (``kinematics.leg_motion``)."""
        q, qd, qdd = self.pose(np.atleast_1d(np.asarray(t, dtype=float)))
        L, Ld, Ldd = kinematics.leg_motion(q, qd, qdd, self.geometry, check=check)
        x = L - self._home_lengths
        if np.ndim(t) == 0:
            return x[0], Ld[0], Ldd[0]
        return x, Ld, Ldd


class MotionCue(PoseTrajectory):
    """Sum of sines per DOF times a quintic ramp (from rest at home)."""

    def __init__(self, geometry: schema.Geometry, cue: schema.MotionCueReference):
        super().__init__(geometry)
        validation.validate_reference(cue)
        self.cue = cue
        self._index = np.array([schema.POSE_DOFS.index(term.dof) for term in cue.terms], dtype=int)
        self._amplitude = np.array([term.amplitude for term in cue.terms], dtype=float)
        self._omega = np.array([2 * math.pi * term.frequency for term in cue.terms], dtype=float)
        self._phase = np.array([term.phase for term in cue.terms], dtype=float)

    def pose_offset(self, t: np.ndarray):
        """The sum of sines at times ``t`` (s) and its first two derivatives, each (N, 6) in m and
        rad.
        """
        arg = np.outer(t, self._omega) + self._phase  # (N, terms)
        f = self._amplitude * np.sin(arg)
        fd = self._amplitude * self._omega * np.cos(arg)
        fdd = -self._amplitude * self._omega**2 * np.sin(arg)
        g = np.zeros((len(t), 6))
        gd = np.zeros((len(t), 6))
        gdd = np.zeros((len(t), 6))
        for k, dof in enumerate(self._index):
            g[:, dof] += f[:, k]
            gd[:, dof] += fd[:, k]
            gdd[:, dof] += fdd[:, k]
        w, wd, wdd = (v[:, None] for v in _smoothstep(t, self.cue.ramp_time))
        return w * g, wd * g + w * gd, wdd * g + 2 * wd * gd + w * gdd


class PoseSeries(PoseTrajectory):
    """Pose offsets from a table, interpolated by a C2 cubic spline.

    ``times`` (N,) strictly increasing, ``offsets`` (N, 6): surge, sway,
    heave (m from home), roll, pitch, yaw (rad). Outside the table the pose
    is held at its first/last sample; :func:`validate_reference` rejects a run
    longer than the table unless ``hold_last``.
    """

    def __init__(self, geometry: schema.Geometry, times, offsets, source: str = "table",
                 hold_last: bool = False):
        super().__init__(geometry)
        self.source = source
        self.hold_last = bool(hold_last)
        from scipy.interpolate import CubicSpline

        times = np.asarray(times, dtype=float)
        offsets = np.asarray(offsets, dtype=float)
        if times.ndim != 1 or offsets.shape != (len(times), 6):
            raise ReferenceError(f"{source}: need times (N,) and poses (N, 6), got "
                                 f"{times.shape} and {offsets.shape}")
        if len(times) < 4:
            raise ReferenceError(f"{source}: need at least 4 samples, got {len(times)}")
        bad = np.argwhere(~np.isfinite(offsets))
        if len(bad):
            row, col = bad[0]
            raise ReferenceError(f"{source}: row {row + 1}: column {schema.POSE_DOFS[col]!r} is "
                                 f"not a finite number ({offsets[row, col]})")
        if not np.all(np.isfinite(times)):
            raise ReferenceError(f"{source}: row {int(np.argmin(np.isfinite(times))) + 1}: "
                                 "time is not finite")
        steps = np.diff(times)
        if np.any(steps <= 0):
            row = int(np.argmax(steps <= 0)) + 2
            raise ReferenceError(f"{source}: row {row}: time {times[row - 1]} s does not increase")
        self.times = times
        self._spline = CubicSpline(times, offsets, axis=0, bc_type="clamped")

    def pose_offset(self, t: np.ndarray):
        """The spline through the recorded poses at ``t`` (s), held outside the record, with its
        derivatives (zero outside), each (N, 6) in m and rad.
        """
        tc = np.clip(t, self.times[0], self.times[-1])
        inside = ((t >= self.times[0]) & (t <= self.times[-1]))[:, None]
        return (self._spline(tc), self._spline(tc, 1) * inside, self._spline(tc, 2) * inside)

    @classmethod
    def from_csv(cls, geometry: schema.Geometry, path, hold_last: bool = False) -> "PoseSeries":
        """Read a CSV with header ``time, surge, sway, heave, roll, pitch, yaw``."""
        path = Path(path)
        data, lines = files.read_csv_columns(path, POSE_COLUMNS, ReferenceError, "pose CSV")
        bad = np.argwhere(~np.isfinite(data))
        if len(bad):
            row, col = bad[0]
            raise ReferenceError(f"{path}: line {lines[row]}: column {POSE_COLUMNS[col]!r} is "
                                 f"{data[row, col]}")
        return cls(geometry, data[:, 0], data[:, 1:], source=str(path), hold_last=hold_last)


class WashoutTrajectory(PoseSeries):
    """Vehicle motion through the classical washout, as a pose reference.

    The washout diagram (:func:`stewart_fapc.cueing.washout.run_washout`, from
    rest) runs on the vehicle data over ``duration`` s plus ``WASHOUT_TAIL``;
    its poses at the washout period (1 ms) are interpolated by the C2 spline
    of :class:`PoseSeries`, whose derivatives are the pose rates and
    accelerations (the rate-limited tilt has corners; the spline rounds them
    within a period). Attributes: ``reference``, ``vehicle``
    (:class:`~stewart_fapc.cueing.vehicle.VehicleMotion`), ``response``
    (:class:`~stewart_fapc.cueing.washout.WashoutResponse`).
    """

    WASHOUT_TAIL = 0.05  # s past the duration (the tick table reads two ticks past it)

    def __init__(self, geometry: schema.Geometry, reference: schema.WashoutReference, duration: float):
        validation.validate_reference(reference)
        try:
            motion = vehicles.vehicle_motion(reference)
            warning = vehicles.check_record_length(reference, motion, duration)
        except vehicles.VehicleDataError as error:
            raise ReferenceError(f"reference.vehicle: {error}") from None
        self.reference, self.vehicle, self.duration = reference, motion, float(duration)
        self.response = algorithms.cueing_response(reference, motion, self.duration + self.WASHOUT_TAIL,
                                                   geometry)
        super().__init__(geometry, self.response.times, self.response.pose_offset,
                         source=f"washout of {motion.name}")
        if warning is not None:  # held: the run's log (metrics["warnings"]) and the logger
            self.warnings.append(f"reference.vehicle: {warning}")
            LOG.warning("warning: reference.vehicle: %s", warning)

    def cueing_stats(self) -> dict | None:
        """The MPC's solve times and failures (:meth:`stewart_fapc.cueing.mpc.MpcResponse.stats`);
        None for the classical washout."""
        stats = getattr(self.response, "stats", None)
        return stats() if stats is not None else None

    def workspace_hint(self, duration: float, margin: float = 0.0) -> str:
        """The largest common scale that fits (:func:`stewart_fapc.cueing.workspace.largest_fitting_scale`)."""
        scale = workspace.largest_fitting_scale(self.reference, self.vehicle, self.geometry,
                                                min(duration, self.duration + self.WASHOUT_TAIL), margin)
        w = self.reference.washout
        return (f"washout of {self.vehicle.name}: the largest common factor on its scales that keeps "
                f"every stroke within the limits is {scale:.3f} (translational_scale "
                f"{np.round(scale * np.asarray(w.translational_scale), 3).tolist()}, tilt_scale "
                f"{scale * w.tilt_scale:.3f}, rotational_scale "
                f"{np.round(scale * np.asarray(w.rotational_scale), 3).tolist()})")


def make_reference(scenario: schema.Scenario) -> PoseTrajectory:
    """The reference trajectory the scenario describes."""
    reference = scenario.reference
    if isinstance(reference, schema.MotionCueReference):
        return MotionCue(scenario.geometry, reference)
    if isinstance(reference, schema.CsvPoseReference):
        return PoseSeries.from_csv(scenario.geometry, reference.path, hold_last=reference.hold_last)
    if isinstance(reference, schema.WashoutReference):
        return WashoutTrajectory(scenario.geometry, reference, scenario.duration)
    raise ReferenceError(f"reference: unknown type {type(reference).__name__}")


# Motion cues already checked in this process, kept only while reuse_validation() is on:
# (geometry, cue, duration, step, margin) as text -> sample times. See reuse_validation.
_VALIDATED: dict | None = None
_TICK_TABLES: dict | None = None  # tick_table's tables inside reuse_validation (per block)


@contextlib.contextmanager
def reuse_validation(cache: dict | None = None):
    """Within the block, :func:`validate_reference` checks each motion cue once per process.

    A study that runs the same reference on many runs (the envelope tuning: every trial,
    every corner) otherwise repeats the same check each run: the stroke limits and
    cond(J) at every 1 ms sample, two SVDs of ~10^4 Jacobians (about 0.1 s of a 10 s MuJoCo
    run, drake-facts). The check is a pure function of the key, so reusing its answer
    changes no result. Only :class:`MotionCue` is cached (its geometry and terms are
    dataclasses, compared by value); other references are checked every time.

    ``cache``: the dict that keeps the answers (the caller's, so that they outlive the
    block: a worker process passes the same dict to every run's block); None: a fresh
    one, dropped at the end of the block. Inside an outer block, the outer's.
    """
    global _VALIDATED, _TICK_TABLES
    outer, outer_tables = _VALIDATED, _TICK_TABLES
    _VALIDATED = outer if outer is not None else ({} if cache is None else cache)
    _TICK_TABLES = outer_tables if outer_tables is not None else {}
    try:
        yield
    finally:
        _VALIDATED, _TICK_TABLES = outer, outer_tables


def validate_reference(trajectory: PoseTrajectory, duration: float, step: float = 1e-3,
                       margin: float = 0.0) -> np.ndarray:
    if _VALIDATED is not None and type(trajectory) is MotionCue:
        key = repr((trajectory.geometry, trajectory.cue, float(duration), float(step),
                    float(margin)))
        if key not in _VALIDATED:
            _VALIDATED[key] = _validate_reference(trajectory, duration, step, margin)
        return _VALIDATED[key].copy()
    return _validate_reference(trajectory, duration, step, margin)


def _validate_reference(trajectory: PoseTrajectory, duration: float, step: float = 1e-3,
                        margin: float = 0.0) -> np.ndarray:
    """Check the whole trajectory on a ``step`` grid before simulating.

    Raises :class:`ReferenceError` naming the file, its last time and the
    duration for a pose table that ends before ``duration`` (s) without
    ``hold_last``, and :class:`stewart_fapc.platform.kinematics.KinematicsError`
    naming the first time and leg whose stroke leaves the limits (shrunk by
    ``margin``, m), or the pose whose Jacobian is singular. Returns the sample
    times.
    """
    if isinstance(trajectory, PoseSeries) and not trajectory.hold_last:
        last = float(trajectory.times[-1])
        if last < duration - 1e-9:
            raise ReferenceError(
                f"{trajectory.source}: the pose table ends at t = {last:g} s, before the run's "
                f"duration {duration:g} s; extend the file, shorten the run, or set "
                f"'hold_last: true' in the scenario's reference to hold the last pose")
    times = np.arange(0.0, duration + 0.5 * step, step)
    q, _, _ = trajectory.pose(times)
    geometry = trajectory.geometry
    limits = schema.replace(
        geometry,
        stroke_lower=geometry.stroke_lower + margin,
        stroke_upper=geometry.stroke_upper - margin,
    )
    try:
        kinematics.check_reachable(q, limits, times=times)
    except kinematics.KinematicsError as error:
        hint = getattr(trajectory, "workspace_hint", None)  # e.g. WashoutTrajectory's largest scale
        if hint is None:
            raise
        raise kinematics.KinematicsError(f"{error}; {hint(duration, margin)}") from None
    # Unchecked: check_reachable has just said which leg leaves which limit when.
    conditions = np.linalg.cond(kinematics.jacobian(q, geometry, check=False))
    if np.max(conditions) > 1e3:
        n = int(np.argmax(conditions))
        raise kinematics.KinematicsError(
            f"reference leaves the workspace at t = {times[n]:.4f} s: the platform is near "
            f"singular there (cond(J) = {conditions[n]:.3g})"
        )
    return times


validate_reference.__doc__ = _validate_reference.__doc__ + """
    Inside :func:`reuse_validation`, a motion cue is checked once per process."""


def tick_table(trajectory: PoseTrajectory, period: float, duration: float) -> "TickTable":
    """``TickTable(trajectory, period, duration)``; inside :func:`reuse_validation`, one table
    per motion cue, period and duration for the block (a pure function of them, as the check;
    its arrays read-only, so that no run can change another's reference; a reproduction
    worker's block lasts as long as the worker)."""
    if _TICK_TABLES is None or type(trajectory) is not MotionCue:
        return TickTable(trajectory, period, duration)
    key = repr((trajectory.geometry, trajectory.cue, float(period), float(duration)))
    if key not in _TICK_TABLES:
        table = TickTable(trajectory, period, duration)
        for array in (table._x, table._v, table._a, table.times):
            array.flags.writeable = False
        _TICK_TABLES[key] = table
    return _TICK_TABLES[key]


def write_pose_csv(path, times, offsets) -> None:
    """Write a pose-offset table in the format :meth:`PoseSeries.from_csv` reads (atomic)."""
    lines = [",".join(POSE_COLUMNS)]
    for t, row in zip(np.asarray(times, float), np.asarray(offsets, float)):
        lines.append(",".join(f"{v:.9g}" for v in (t, *row)))
    files.atomic_write_text(path, "\n".join(lines) + "\n")


class TickTable:
    """A reference tabulated on the control ticks t_k = k h (what the controller samples).

    ``table(t)`` returns the row of the tick nearest to t, computed once and
    vectorised at construction; times past the table fall back to the
    trajectory itself. Exact at the tick times, so the controller sees the
    same values as with the trajectory, at a fraction of the cost. The table
    runs one tick past ``duration``; that tick is evaluated unchecked
    (:func:`validate_reference` covers the run's duration, not what follows).
    """

    def __init__(self, trajectory: PoseTrajectory, period: float, duration: float):
        self.trajectory = trajectory
        self.period = float(period)
        ticks = int(round(duration / self.period))
        self.times = self.period * np.arange(ticks + 2)
        inside = trajectory(self.times[:ticks + 1])
        after = trajectory(self.times[ticks + 1:], check=False)
        self._x, self._v, self._a = (np.vstack(pair) for pair in zip(inside, after))

    @property
    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The table itself, (x_d, x_d', x_d'') of shape (ticks + 2, 6) each, row k at t_k
        (to read, not to change)."""
        return self._x, self._v, self._a

    def __call__(self, t):
        if np.ndim(t) != 0:
            return self.trajectory(t)
        k = int(round(float(t) / self.period))
        if 0 <= k < len(self.times):
            return self._x[k], self._v[k], self._a[k]
        return self.trajectory(k * self.period)
