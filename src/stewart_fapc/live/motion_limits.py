"""The supervisor's motion primitives and limits (:mod:`stewart_fapc.live.supervisor_law`).

Pure numpy: the quintic blend (the minimum-jerk profile, Flash & Hogan 1985) and the
shortest times of a return under rate and acceleration limits, the scaling of a cue into
the strokes (bisection on the scale), the rate and acceleration limiter (a discrete double
integrator whose catch-up never exceeds the braking curve v = sqrt(2 a d), Kroger 2010)
and the rate and acceleration handed to the feedforward. The supervisor's module
docstring gives the law they serve.
"""

from __future__ import annotations

import math

import numpy as np

CATCH_UP_TICKS = 4  # the limiter closes a lag with time constant 4 h (no one-tick deadbeat: it rings)


def quintic(s):
    """Blend 0 -> 1 on s in [0, 1]: 10 s^3 - 15 s^4 + 6 s^5 and its first two derivatives."""
    s = min(max(float(s), 0.0), 1.0)
    return s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s)


def quintic_return_time(distance, v_max, a_max) -> float:
    """The shortest T (s) of a quintic rest-to-rest move of ``distance`` (per DOF, m or
    rad) within ``v_max`` and ``a_max`` (per DOF): max_j max(1.875 d_j / v_j,
    sqrt(5.7735 d_j / a_j)) (peak rate 15/8 d/T at the middle, peak acceleration
    10 sqrt(3)/3 d/T^2 at s = 1/2 -+ sqrt(3)/6)."""
    d = np.abs(np.asarray(distance, float))
    return float(np.max(np.maximum(1.875 * d / np.asarray(v_max, float),
                                   np.sqrt(10.0 * math.sqrt(3.0) / 3.0 * d / np.asarray(a_max, float)))))


def time_optimal_return_time(distance, v_max, a_max) -> float:
    """The shortest time (s) of any rest-to-rest move of ``distance`` within ``v_max`` and
    ``a_max`` per DOF (bang-coast-bang; no jerk bound): d/v + v/a when d > v^2/a,
    else 2 sqrt(d/a); the largest over the DOFs (a lower bound of every return)."""
    d = np.abs(np.asarray(distance, float))
    v, a = np.asarray(v_max, float), np.asarray(a_max, float)
    return float(np.max(np.where(d > v * v / a, d / v + v / a, 2.0 * np.sqrt(d / a))))


def limit_to_strokes(cue, strokes_of, lower: float, upper: float, points: int = 16,
                     rounds: int = 2, inside=None):
    """(scale in [0, 1], scale * cue): the largest scale on a grid of ``points`` per round,
    refined ``rounds`` times (resolution points^-rounds, 1/256 by default), whose pose
    offset keeps ``strokes_of(dq)`` within [lower, upper]; 1 if the cue fits.
    ``strokes_of`` takes (6,) or a batch (N, 6) of offsets; being inside is assumed
    monotone in the scale (true near neutral, where the strokes are monotone along a ray).
    ``inside(scales, cue, lower, upper) -> (M,) bool``, if given, replaces the test on
    ``strokes_of`` (a compiled twin: :class:`stewart_fapc.live.kernels.SupervisorKernels`)."""
    cue = np.asarray(cue, dtype=float)

    def fits(scales):
        if inside is not None:
            return inside(scales, cue, lower, upper)
        x = np.atleast_2d(strokes_of(np.outer(scales, cue)))
        return np.all(np.isfinite(x) & (x >= lower) & (x <= upper), axis=1)

    if fits(np.array([1.0]))[0]:
        return 1.0, cue
    low, high = 0.0, 1.0
    for _ in range(rounds):
        scales = np.linspace(low, high, points + 1)
        ok = fits(scales)
        if not ok[0]:  # not even the low end: neutral (or the known-good low end) only
            break
        last = int(np.argmin(ok)) - 1 if not np.all(ok) else points
        low, high = scales[last], scales[min(last + 1, points)]
    return low, low * cue


def rate_acceleration_limit(pose, rate, previous_target, target, h, v_max, a_max):
    """One step of the limiter (:mod:`stewart_fapc.live.supervisor_law`'s docstring): (dq[k],
    dq'[k], dq''[k], whether the velocity limit acted, whether the acceleration limit acted)."""
    pose, rate = np.asarray(pose, float), np.asarray(rate, float)
    target_rate = (np.asarray(target, float) - previous_target) / h
    lag = previous_target - pose
    catch_up = np.sign(lag) * np.minimum(np.abs(lag) / (CATCH_UP_TICKS * h),
                                         np.sqrt(a_max * np.abs(lag)))
    unlimited = target_rate + catch_up
    wanted = np.clip(unlimited, -v_max, v_max)
    new_rate = np.clip(wanted, rate - h * a_max, rate + h * a_max)
    return (pose + h * new_rate, new_rate, (new_rate - rate) / h,
            bool(np.any(wanted != unlimited)), bool(np.any(new_rate != wanted)))


FOLLOW_TOLERANCE = 1e-6  # m or rad: the limiter's pose "is" the target within this


def feedforward_motion(pose, rate, acceleration, target, target_rate, target_acceleration,
                       limited: bool):
    """(rate, acceleration) of the commanded pose for the feedforward, (6,) each.

    The analytic derivatives of the target (``target_rate``, ``target_acceleration``: the
    soft start's, the return's and the park's quintic blends, differentiated in closed
    form) where it has them, the limiter passed it on (``limited`` False) and the pose is
    the target within ``FOLLOW_TOLERANCE``; otherwise (the live cue, whose derivatives are
    not known in closed form, or a limited or lagging pose) the limiter's own ``rate`` and
    ``acceleration``: the backward differences of its double-integrator trajectory,
    dq'[k] = (dq[k] - dq[k-1]) / h and dq''[k] = (dq'[k] - dq'[k-1]) / h, which lag the
    analytic ones by h / 2 and h."""
    if (target_rate is None or limited
            or np.abs(np.asarray(pose) - np.asarray(target)).max() > FOLLOW_TOLERANCE):
        return np.asarray(rate, float).copy(), np.asarray(acceleration, float).copy()
    return np.asarray(target_rate, float).copy(), np.asarray(target_acceleration, float).copy()


__all__ = ["CATCH_UP_TICKS", "FOLLOW_TOLERANCE", "feedforward_motion", "limit_to_strokes", "quintic",
           "quintic_return_time", "rate_acceleration_limit", "time_optimal_return_time"]
