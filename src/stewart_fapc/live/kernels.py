"""Compiled twins of the live tick's small numpy laws: leg lengths, the pose reference, the
supervisor's stroke test and rate/acceleration limiter.

Each is the per-pose scalar form of the numpy law it replaces, compiled by Numba, for the
few poses of one live tick (numpy's per-call overhead, a few microseconds per operation on
6-vectors, was most of the tick's cost; docs/live.md, "The tick's cost, by block"):

* :func:`leg_lengths` - :func:`stewart_fapc.platform.kinematics.inverse_kinematics`
  (``check=False``) of N poses: L_i = |d + R p_i - b_i| with R = Rx Ry Rz (paper Eq. 1-2,
  note §2.1-2.2), in the numpy law's order of operations (R's entries as
  ``bryant_rotation`` writes them, R p_i summed j = 0, 1, 2 as ``einsum``, d + R p_i - b_i,
  the squares summed left to right as ``np.linalg.norm``), so on this machine it is
  bit for bit the numpy law's (checked at 20000 random poses; the tests hold it to 1e-15 m);
* :class:`PoseReferenceKernel` - :func:`stewart_fapc.live.supervisor.reference_from_pose`;
* :class:`SupervisorKernels` - for :func:`stewart_fapc.live.supervisor_law.supervise`
  (``kernels=``): the stroke test of ``limit_to_strokes`` on the ray s cue from neutral
  (``inside``), ``rate_acceleration_limit``, the live cue's target (box clip, stroke test at
  scale 1, weight: ``running_target``) and the limiter followed by ``feedforward_motion``
  (``limit_and_follow``); the rare bisection of a cue past the strokes stays in the law.

The elementwise laws (the limiter, the differences of the reference) are IEEE operations in
the same order as numpy's, so they are bit-identical wherever the leg lengths are. No Drake.
"""

from __future__ import annotations

import math

import numpy as np

from stewart_fapc.control.laws.tick_kernel_parts import compiled
from stewart_fapc.live.motion_limits import CATCH_UP_TICKS, FOLLOW_TOLERANCE
from stewart_fapc.platform import kinematics

NUM_LEGS = kinematics.NUM_LEGS


@compiled
def _lengths_into(q, base, platform, out):
    """Leg lengths of the poses q (N, 6) into out (N, 6) (module docstring)."""
    for n in range(q.shape[0]):
        ca, sa = np.cos(q[n, 3]), np.sin(q[n, 3])
        cb, sb = np.cos(q[n, 4]), np.sin(q[n, 4])
        cg, sg = np.cos(q[n, 5]), np.sin(q[n, 5])
        r00, r01, r02 = cb * cg, -cb * sg, sb
        r10, r11, r12 = ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb
        r20, r21, r22 = sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb
        for k in range(base.shape[0]):
            p0, p1, p2 = platform[k, 0], platform[k, 1], platform[k, 2]
            l0 = (q[n, 0] + (r00 * p0 + r01 * p1 + r02 * p2)) - base[k, 0]
            l1 = (q[n, 1] + (r10 * p0 + r11 * p1 + r12 * p2)) - base[k, 1]
            l2 = (q[n, 2] + (r20 * p0 + r21 * p1 + r22 * p2)) - base[k, 2]
            out[n, k] = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)


@compiled
def _reference_into(q, qd, qdd, h, base, platform, home, poses, lengths, out):
    """reference_from_pose: poses (3, 6) and lengths (3, 6) scratch, out (3, 6)."""
    for j in range(6):
        poses[0, j] = q[j]
        poses[1, j] = q[j] - h * qd[j]
        poses[2, j] = poses[1, j] - h * (qd[j] - h * qdd[j])
    _lengths_into(poses, base, platform, lengths)
    hh = h * h
    for i in range(lengths.shape[1]):
        out[0, i] = lengths[0, i] - home[i]
        out[1, i] = (lengths[0, i] - lengths[1, i]) / h
        out[2, i] = (lengths[0, i] - 2.0 * lengths[1, i] + lengths[2, i]) / hh


@compiled
def _inside_into(scales, cue, neutral, base, platform, home, lower, upper, poses, lengths, out):
    """Whether every stroke of neutral + s cue is finite and in [lower, upper], per scale s."""
    for m in range(scales.shape[0]):
        for j in range(6):
            poses[0, j] = neutral[j] + scales[m] * cue[j]
        _lengths_into(poses, base, platform, lengths)
        ok = True
        for i in range(lengths.shape[1]):
            x = lengths[0, i] - home[i]
            if not (math.isfinite(x) and x >= lower and x <= upper):
                ok = False
        out[m] = ok


@compiled
def _clip(value, lower, upper):
    """np.clip of one finite value: (value > lower ? value : lower) < upper ? ... : upper."""
    value = value if value > lower else lower
    return value if value < upper else upper


@compiled
def _limit_into(pose, rate, previous_target, target, h, v_max, a_max, catch_up_ticks, out):
    """rate_acceleration_limit into out (3, 6): pose, rate, acceleration; returns the two
    flags as an int (1: velocity limit acted, 2: acceleration limit acted)."""
    flags = 0
    for j in range(6):
        target_rate = (target[j] - previous_target[j]) / h
        lag = previous_target[j] - pose[j]
        sign = 1.0 if lag > 0.0 else (-1.0 if lag < 0.0 else (0.0 if lag == 0.0 else lag))
        size = abs(lag)
        catch_up = sign * min(size / (catch_up_ticks * h), math.sqrt(a_max[j] * size))
        unlimited = target_rate + catch_up
        wanted = _clip(unlimited, -v_max[j], v_max[j])
        new_rate = _clip(wanted, rate[j] - h * a_max[j], rate[j] + h * a_max[j])
        if wanted != unlimited:
            flags |= 1
        if new_rate != wanted:
            flags |= 2
        out[0, j] = pose[j] + h * new_rate
        out[1, j] = new_rate
        out[2, j] = (new_rate - rate[j]) / h
    return flags


@compiled
def _running_target_into(cue, limit, neutral, base, platform, home, lower, upper, weight, poses,
                         lengths, out):
    """The live cue's target (supervise, RUNNING): clip to the pose box, the stroke test at
    scale 1, times the weight, into out (6,). Returns -1 for a non-finite cue (nothing
    written), else bit 0: the pose box clipped, bit 1: the strokes do not fit (out is the
    clipped cue, unweighted: the caller bisects the scale)."""
    for j in range(6):
        if not math.isfinite(cue[j]):
            return -1
    flags = 0
    for j in range(6):
        value = cue[j] if cue[j] >= -limit[j] else -limit[j]  # np.maximum(cue, -limit)
        value = value if value <= limit[j] else limit[j]  # np.minimum(..., limit)
        if value != cue[j]:
            flags |= 1
        out[j] = value
        poses[0, j] = neutral[j] + 1.0 * value
    _lengths_into(poses, base, platform, lengths)
    for i in range(lengths.shape[1]):
        x = lengths[0, i] - home[i]
        if not (math.isfinite(x) and x >= lower and x <= upper):
            return flags | 2
    for j in range(6):
        out[j] = weight * out[j]
    return flags


@compiled
def _follow_into(pose, target, target_rate, target_acceleration, analytic, tolerance, out):
    """feedforward_motion into rows 3, 4 of out (rows 1, 2: the limiter's rate and
    acceleration): the analytic derivatives when ``analytic`` (a blend the limiter passed on)
    and max |pose - target| <= tolerance, else the limiter's."""
    if analytic:
        largest = 0.0
        for j in range(6):
            difference = abs(pose[j] - target[j])
            largest = difference if difference > largest else largest
        analytic = not largest > tolerance
    for j in range(6):
        out[3, j] = target_rate[j] if analytic else out[1, j]
        out[4, j] = target_acceleration[j] if analytic else out[2, j]


def _vector(value) -> np.ndarray:
    return np.ascontiguousarray(value, dtype=float)


def _joints(geometry):
    base = np.ascontiguousarray(np.asarray(geometry.base_joints, float).reshape(NUM_LEGS, 3))
    platform = np.ascontiguousarray(
        np.asarray(geometry.platform_joints, float).reshape(NUM_LEGS, 3))
    return base, platform


def leg_lengths(pose, geometry) -> np.ndarray:
    """Leg lengths (m) of a pose (6,) -> (6,) or poses (N, 6) -> (N, 6), unchecked: the
    compiled twin of ``kinematics.inverse_kinematics(pose, geometry, check=False)``."""
    q = np.ascontiguousarray(np.atleast_2d(np.asarray(pose, dtype=float)))
    if q.ndim != 2 or q.shape[1] != 6:
        raise ValueError(f"pose must have shape (6,) or (N, 6); got {np.shape(pose)}")
    base, platform = _joints(geometry)
    out = np.empty((q.shape[0], NUM_LEGS))
    _lengths_into(q, base, platform, out)
    return out[0] if np.ndim(pose) == 1 else out


class PoseReferenceKernel:
    """(x_d, x_d', x_d'') of :func:`~stewart_fapc.live.supervisor.reference_from_pose` for one
    geometry and period, compiled, with its buffers allocated once (the three rows of the
    returned (3, 6) array are fresh each call)."""

    def __init__(self, geometry, period: float, home_lengths):
        self.base, self.platform = _joints(geometry)
        self.period = float(period)
        self.home = np.ascontiguousarray(home_lengths, dtype=float)
        self._poses, self._lengths = np.empty((3, 6)), np.empty((3, NUM_LEGS))
        self(kinematics.home_pose(geometry), np.zeros(6), np.zeros(6))  # load before a tick

    def __call__(self, q, qd, qdd) -> np.ndarray:
        out = np.empty((3, NUM_LEGS))
        _reference_into(q, qd, qdd, self.period, self.base, self.platform, self.home,
                        self._poses, self._lengths, out)
        return out


class SupervisorKernels:
    """The supervisor law's per-tick numerics, compiled, for one geometry
    (``supervisor_law.supervise(..., kernels=)``): the stroke test of ``limit_to_strokes``
    for ``strokes_of(dq) = L(neutral + dq) - L_home`` and the rate/acceleration limiter."""

    def __init__(self, geometry, neutral, home_lengths):
        self.base, self.platform = _joints(geometry)
        self.neutral = np.ascontiguousarray(neutral, dtype=float)
        self.home = np.ascontiguousarray(home_lengths, dtype=float)
        self._poses, self._lengths = np.empty((1, 6)), np.empty((1, NUM_LEGS))
        self._limited = np.empty((5, 6))
        self._zeros = np.zeros(6)
        self._warm_up()

    def _warm_up(self) -> None:
        """Call every kernel once, so that Numba compiles or loads them (milliseconds) when
        the block is built, not in a tick (a first call in the run took 10 ms, measured)."""
        zeros, ones = np.zeros(6), np.ones(6)
        self.inside(np.array([1.0]), zeros, -1.0, 1.0)
        self.rate_acceleration_limit(zeros, zeros, zeros, zeros, 0.01, ones, ones)
        self.running_target(zeros, ones, -1.0, 1.0, 1.0)
        self.running_target(np.full(6, np.nan), ones, -1.0, 1.0, 1.0)
        self.limit_and_follow(zeros, zeros, zeros, zeros, 0.01, ones, ones, None, None)
        self.limit_and_follow(zeros, zeros, zeros, zeros, 0.01, ones, ones, zeros, zeros)

    def inside(self, scales, cue, lower: float, upper: float) -> np.ndarray:
        """(M,) bool: every stroke of the offset s cue finite and in [lower, upper], per s."""
        scales = np.ascontiguousarray(scales, dtype=float)
        out = np.empty(scales.shape[0], dtype=np.bool_)
        _inside_into(scales, np.ascontiguousarray(cue, dtype=float), self.neutral, self.base,
                     self.platform, self.home, float(lower), float(upper), self._poses,
                     self._lengths, out)
        return out

    def rate_acceleration_limit(self, pose, rate, previous_target, target, h, v_max, a_max):
        """The law's ``rate_acceleration_limit`` (same arguments, same return)."""
        out = self._limited
        flags = _limit_into(_vector(pose), _vector(rate), _vector(previous_target),
                            _vector(target), float(h), _vector(v_max), _vector(a_max),
                            float(CATCH_UP_TICKS), out)
        return out[0].copy(), out[1].copy(), out[2].copy(), bool(flags & 1), bool(flags & 2)

    def running_target(self, cue, limit, lower: float, upper: float, weight: float):
        """The RUNNING tick's target from the live cue (``supervise``): (code, target):
        code -1 for a non-finite cue (target None), else bit 0 the pose box clipped and bit
        1 the strokes do not fit at scale 1 (target: the clipped cue, unweighted)."""
        out = np.empty(6)
        code = _running_target_into(_vector(cue), _vector(limit), self.neutral, self.base,
                                    self.platform, self.home, float(lower), float(upper),
                                    float(weight), self._poses, self._lengths, out)
        return int(code), (None if code < 0 else out)

    def limit_and_follow(self, pose, rate, previous_target, target, h, v_max, a_max,
                         target_rate, target_acceleration):
        """``rate_acceleration_limit`` then ``feedforward_motion`` (the law's order): (pose,
        rate, acceleration, velocity limit acted, acceleration limit acted, feedforward rate,
        feedforward acceleration)."""
        out = self._limited
        target = _vector(target)
        flags = _limit_into(_vector(pose), _vector(rate), _vector(previous_target), target,
                            float(h), _vector(v_max), _vector(a_max), float(CATCH_UP_TICKS),
                            out)
        analytic = target_rate is not None and flags == 0
        zeros = self._zeros
        _follow_into(out[0], target, zeros if target_rate is None else _vector(target_rate),
                     zeros if target_acceleration is None else _vector(target_acceleration),
                     analytic, FOLLOW_TOLERANCE, out)
        rows = out.copy()
        return rows[0], rows[1], rows[2], bool(flags & 1), bool(flags & 2), rows[3], rows[4]


__all__ = ["PoseReferenceKernel", "SupervisorKernels", "leg_lengths"]
