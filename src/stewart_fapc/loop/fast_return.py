"""The fast return to neutral as a pose reference: the live watchdog's wash-out, offline.

When the telemetry stops, the live supervisor freezes the pose and brings it back to
neutral along a quintic over ``return_time`` (0.39 s by default; docs/live.md "Lost
telemetry"). This module builds that move as a pose table for ``simulate`` (a
``CsvPoseReference``), so the closed loop's answer to it can be measured without the
live runner::

    q(t) = w_rise(t) (1 - w_return(t - t_return)) q_held

with w(s) = 10 s^3 - 15 s^4 + 6 s^5 the quintic blend (w, w', w'' = 0 at the ends) over
``rise_time`` from t = 0 (slow: the platform starts at rest at home and reaches the held
pose quasi-statically) and over ``return_time`` from ``return_start``. The quintic's
peak rate and acceleration are 1.875 d / T and 5.7735 d / T^2 (d the offset).

:data:`FAST_RETURN_POSE` (0.15 m surge, 0.2 rad pitch: a braking cue's pose, about the
largest the live benchmark's braking drive froze) and the timing below are those of the
shipped scenario ``fast-return`` (``data/poses/fast-return.csv``, written by
:func:`write_fast_return_csv`; a test checks the file against this function).
"""

from __future__ import annotations

import numpy as np

from stewart_fapc.loop.trajectories import write_pose_csv

FAST_RETURN_POSE = (0.15, 0.0, 0.0, 0.0, 0.2, 0.0)  # surge, sway, heave m; roll, pitch, yaw rad
RISE_TIME = 1.5  # s, quintic from home to the held pose
RETURN_START = 2.5  # s, the frozen pose starts back to neutral
RETURN_TIME = 0.39  # s, the live supervisor's default return_time
DURATION = 6.0  # s
SAMPLE_STEP = 0.005  # s, the table's step (the spline through it is C2)


def quintic_blend(s):
    """w(s) = 10 s^3 - 15 s^4 + 6 s^5 on s clipped to [0, 1] (0 before, 1 after)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def fast_return_offsets(pose=FAST_RETURN_POSE, rise_time: float = RISE_TIME,
                        return_start: float = RETURN_START, return_time: float = RETURN_TIME,
                        duration: float = DURATION, step: float = SAMPLE_STEP):
    """(times (N,) s, pose offsets (N, 6) m and rad) of the move in the module docstring."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"fast return: pose must be 6 finite numbers (m, rad), got {pose}")
    for name, value in (("rise_time", rise_time), ("return_time", return_time),
                        ("step", step)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"fast return: {name} must be > 0 s, got {value}")
    if not (rise_time <= return_start and return_start + return_time <= duration):
        raise ValueError(f"fast return: need rise_time <= return_start and return_start + "
                         f"return_time <= duration, got {rise_time}, {return_start}, "
                         f"{return_time}, {duration} s")
    times = step * np.arange(int(round(duration / step)) + 1)
    weight = quintic_blend(times / rise_time) * (
        1.0 - quintic_blend((times - return_start) / return_time))
    return times, weight[:, None] * pose[None, :]


def write_fast_return_csv(path, **kwargs) -> None:
    """Write :func:`fast_return_offsets` (its keyword arguments) as a pose CSV."""
    write_pose_csv(path, *fast_return_offsets(**kwargs))


__all__ = ["DURATION", "FAST_RETURN_POSE", "RETURN_START", "RETURN_TIME", "RISE_TIME",
           "SAMPLE_STEP", "fast_return_offsets", "quintic_blend", "write_fast_return_csv"]
