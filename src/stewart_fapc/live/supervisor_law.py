"""The safety supervisor's law: what pose the controller may follow, tick by tick.

Pure numpy, no Drake, no sockets, no clock: one call of :func:`supervise` per
control tick k (period h) maps the cue (the washout's pose offset from neutral),
the age of the newest valid telemetry sample and the run request to the
commanded pose offset dq[k], its rate and acceleration (the block passes ``kernels``,
compiled twins of the per-tick numerics, :mod:`stewart_fapc.live.kernels`: the same numbers,
a fifth of the time). Modes:

* ``PARKED`` - holds the parked pose (every leg at ``stroke_lower + park_margin``,
  pure heave). With the run requested and not latched, it starts:
* ``SOFT_START`` - parked to neutral along a quintic blend (C2: rate and
  acceleration start and end at 0) over ``soft_start_time``; then
* ``RUNNING`` - dq = w(t) cue, with the cue weight w moved between 0 and 1 along
  quintic blends: w -> 1 over ``fade_time`` while the telemetry is fresh; when no
  valid packet came for ``neutral_timeout`` (100 ms) the **return to neutral**:
  the target of the tick before, dq_0, is frozen and blended to neutral,
  dq = (w(t) / w_0) dq_0 with w: w_0 -> 0 along a quintic over ``return_time``
  (the cue, computed from a stale sample, no longer enters: the washout's
  filters cannot push during the return); valid packets again fade the live cue
  back in. After ``park_timeout`` (2 s) without a packet it parks (counted from
  the last valid packet, or from the start of RUNNING if none came yet);
* ``PARKING`` - from the pose at its start to parked along a quintic blend over
  ``park_time``, then ``PARKED``, latched (no automatic restart). A run request
  of 0 (the end of the run) parks from any mode.

Limits, on every tick, in this order: the cue is clipped to the pose box
(``pose_limit``) and scaled towards neutral until every leg is inside its stroke
limits shrunk by ``stroke_margin`` (bisection on the scale); the target then
goes through a rate and acceleration limiter, a discrete double integrator
q[k] = q[k-1] + h v[k], v[k] = clip(v*, v[k-1] +- h a_max), with
v* = clip(v_t + sgn(l) min(|l| / (4 h), sqrt(a_max |l|)), +-v_max), v_t the
target's backward-difference rate and l = target[k-1] - q[k-1] the lag: it
follows a target within the limits exactly, and closes a lag with a time
constant of 4 ticks, but never faster than a speed from which it can stop at
the target braking at a_max / 2 (the sqrt term: the braking curve
v = sqrt(2 a d) of time-optimal trajectories, Kroger 2010, with half the
deceleration as margin for the discrete steps). So |v| <= v_max and
|a| <= a_max hold on every tick.

Every intervention (mode change, watchdog, a limit starting or ceasing to act)
is an :class:`Intervention` with the tick's time and a reason.

For the inverse-dynamics feedforward each tick also gives the commanded pose's rate and
acceleration in closed form where the target is one of the quintic blends (soft start,
return, park: d/dt of q_0 + (q_1 - q_0) s(u), u = (t - t_0) / T, is (q_1 - q_0) s'(u) / T,
and s''(u) / T^2 for the acceleration) and the limiter passes it on; otherwise the
limiter's backward differences (:func:`~stewart_fapc.live.motion_limits.feedforward_motion`).

The return's duration. The quintic (the minimum-jerk profile, Flash & Hogan 1985)
over T moves a distance d with peak rate 1.875 d / T and peak acceleration
5.7735 d / T^2 (:func:`~stewart_fapc.live.motion_limits.quintic_return_time` inverts these), so it keeps within
the limits by design for |dq_0,j| <= min(v_j T / 1.875, a_j T^2 / 5.7735) (a pose
at rest; a moving one starts with a rate step that the limiter smooths); for a
larger pose the limiter stretches it. ``return_time`` = 0.39 s is the issue's
0.5 s less the watchdog's 0.1 s and one tick: with the default limits the
commanded pose is at neutral 0.5 s after the last packet from any pose within
0.166 m and 0.312 rad of neutral. From the worst pose of the workspace (the pose
box: 0.25 m surge or sway, 0.5 rad yaw, which the strokes allow) no profile can
do it: the time-optimal rest-to-rest move under v_max and a_max alone
(bang-coast-bang, :func:`~stewart_fapc.live.motion_limits.time_optimal_return_time`; unbounded jerk) takes
0.433 s (yaw: 0.5 / 1.5 + 1.5 / 15), 0.543 s after the last packet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from stewart_fapc.live.motion_limits import (  # noqa: F401 (also this module's names)
    CATCH_UP_TICKS, FOLLOW_TOLERANCE, feedforward_motion, limit_to_strokes, quintic,
    quintic_return_time, rate_acceleration_limit, time_optimal_return_time)

PARKED, SOFT_START, RUNNING, PARKING = 0, 1, 2, 3
MODE_NAMES = ("parked", "soft start", "running", "parking")
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
LIMITERS = ("pose limit", "stroke limit", "velocity limit", "acceleration limit")


@dataclass
class SupervisorParams:
    """The supervisor's limits and timings (SI units)."""

    period: float = 0.01  # s, the control period h
    # |dq| per DOF from neutral: surge, sway, heave (m), roll, pitch, yaw (rad).
    pose_limit: tuple = (0.25, 0.25, 0.2, 0.35, 0.35, 0.5)
    velocity_limit: tuple = (0.8, 0.8, 0.8, 1.5, 1.5, 1.5)  # m/s, rad/s
    acceleration_limit: tuple = (8.0, 8.0, 8.0, 15.0, 15.0, 15.0)  # m/s^2, rad/s^2
    soft_start_time: float = 3.0  # s, parked -> neutral
    fade_time: float = 0.35  # s, cue weight 0 -> 1 (telemetry valid)
    # s, the watchdog's return to neutral (a quintic from the frozen pose; module docstring)
    return_time: float = 0.39
    park_time: float = 0.8  # s, pose -> parked
    neutral_timeout: float = 0.1  # s without a valid packet: wash out to neutral
    park_timeout: float = 2.0  # s without a valid packet: park
    park_margin: float = 0.05  # m, parked strokes = stroke_lower + park_margin
    stroke_margin: float = 0.02  # m, the cue keeps every stroke this far inside its limits


def check_params(params: SupervisorParams) -> None:
    """Raise ``ValueError`` naming the first bad field."""
    for name in ("period", "soft_start_time", "fade_time", "return_time", "park_time",
                 "neutral_timeout", "park_timeout"):
        value = getattr(params, name)
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"supervisor.{name}: must be a positive number of s, got {value}")
    for name in ("pose_limit", "velocity_limit", "acceleration_limit"):
        value = np.asarray(getattr(params, name), dtype=float)
        if value.shape != (6,) or not np.all(np.isfinite(value)) or np.any(value <= 0):
            raise ValueError(f"supervisor.{name}: need 6 positive numbers, got {value.tolist()}")
    if params.park_timeout <= params.neutral_timeout:
        raise ValueError(f"supervisor.park_timeout: must exceed neutral_timeout "
                         f"({params.neutral_timeout} s), got {params.park_timeout}")
    for name in ("park_margin", "stroke_margin"):
        if not getattr(params, name) >= 0:
            raise ValueError(f"supervisor.{name}: must be >= 0 m, got {getattr(params, name)}")


@dataclass(frozen=True)
class Intervention:
    """One logged action of the supervisor: the tick's time (s) and the reason."""
    time: float  # s, the tick
    reason: str

    def as_dict(self) -> dict:
        """The intervention as JSON: ``time_s`` and ``reason``."""
        return {"time_s": self.time, "reason": self.reason}


@dataclass(frozen=True)
class SupervisorState:
    """Everything the law carries from tick to tick."""

    mode: int = PARKED
    latched: bool = False  # parked by the watchdog or a park request: no restart
    mode_start: float = 0.0  # s
    blend_from: np.ndarray = field(default_factory=lambda: np.zeros(6))  # dq at mode start
    weight_from: float = 0.0
    weight_to: float = 0.0
    weight_start: float = 0.0  # s
    pose: np.ndarray = field(default_factory=lambda: np.zeros(6))  # dq[k-1]
    rate: np.ndarray = field(default_factory=lambda: np.zeros(6))  # dq'[k-1]
    target: np.ndarray = field(default_factory=lambda: np.zeros(6))  # target[k-1]
    active: tuple = (False,) * len(LIMITERS)  # which limiter acted on the last tick
    returning: bool = False  # the watchdog's return to neutral is on
    return_from: np.ndarray = field(default_factory=lambda: np.zeros(6))  # dq_0, frozen
    return_weight: float = 0.0  # w_0, the cue weight when the return began


STATE_SIZE = 3 + 6 + 3 + 18 + len(LIMITERS) + 8


def state_to_vector(state: SupervisorState) -> np.ndarray:
    """The state as one vector (for a Drake discrete state); :func:`state_from_vector` inverts it."""
    return np.concatenate([[state.mode, float(state.latched), state.mode_start], state.blend_from,
                           [state.weight_from, state.weight_to, state.weight_start], state.pose,
                           state.rate, state.target, np.asarray(state.active, dtype=float),
                           [float(state.returning)], state.return_from, [state.return_weight]])


def state_from_vector(vector) -> SupervisorState:
    """The supervisor state from its discrete-state vector (the inverse of its packing)."""
    v = np.asarray(vector, dtype=float)
    s = v[:12].tolist() + [0.0] * 18 + v[30:].tolist()  # the scalars as Python floats
    return SupervisorState(mode=int(round(s[0])), latched=s[1] > 0.5, mode_start=s[2],
                           blend_from=v[3:9].copy(), weight_from=s[9],
                           weight_to=s[10], weight_start=s[11],
                           pose=v[12:18].copy(), rate=v[18:24].copy(), target=v[24:30].copy(),
                           active=tuple(x > 0.5 for x in s[30:30 + len(LIMITERS)]),
                           returning=s[34] > 0.5, return_from=v[35:41].copy(),
                           return_weight=s[41])


@dataclass(frozen=True)
class SupervisorOutput:
    """The supervised cue of one tick: pose offset (m, rad), rate, acceleration and the cue weight
    w.
    """
    pose: np.ndarray  # dq[k], (6,) m, rad from neutral
    rate: np.ndarray  # (6,) m/s, rad/s
    acceleration: np.ndarray  # (6,) m/s^2, rad/s^2
    weight: float  # the cue weight w
    # The rate and acceleration for the feedforward (:func:`~stewart_fapc.live.motion_limits.feedforward_motion`), (6,) each.
    feedforward_rate: np.ndarray = None  # m/s, rad/s
    feedforward_acceleration: np.ndarray = None  # m/s^2, rad/s^2


def initial_state(parked_offset) -> SupervisorState:
    """At rest at the parked pose offset (6,), mode PARKED, not latched."""
    parked = np.asarray(parked_offset, dtype=float).copy()
    return SupervisorState(pose=parked, target=parked.copy(), blend_from=parked.copy())


def _weight(state: SupervisorState, t: float, params: SupervisorParams) -> float:
    duration = params.return_time if state.returning else params.fade_time
    s, _, _ = quintic((t - state.weight_start) / duration)
    return state.weight_from + (state.weight_to - state.weight_from) * s


def supervise(params: SupervisorParams, state: SupervisorState, t: float, cue,
              telemetry_age: float, run: bool, parked_offset, strokes_of, stroke_limits,
              kernels=None):
    """One tick at time ``t`` (s). ``cue`` (6,) the washout's pose offset (m, rad),
    ``telemetry_age`` (s) since the newest valid packet (inf: none yet), ``run``
    False to park, ``parked_offset`` (6,), ``strokes_of(dq) -> (6,)`` m, and
    ``stroke_limits`` (lower, upper) m. ``kernels``: compiled twins of the stroke test and
    the limiter for ``strokes_of`` (:class:`stewart_fapc.live.kernels.SupervisorKernels`;
    None: the numpy laws of this module). Returns (state, :class:`SupervisorOutput`,
    [:class:`Intervention`])."""
    events = []
    log = events.append
    parked = np.asarray(parked_offset, dtype=float)
    mode = state.mode

    def enter(new_mode, reason, **changes):
        nonlocal state, mode
        log(Intervention(t, reason))
        state = replace(state, mode=new_mode, mode_start=t, blend_from=state.pose.copy(), **changes)
        mode = new_mode

    # Mode changes.
    if not run and mode in (SOFT_START, RUNNING):
        enter(PARKING, "park requested (end of run)", latched=True)
    elif mode == PARKED and run and not state.latched:
        enter(SOFT_START, f"soft start: parked to neutral in {params.soft_start_time:g} s")
    elif mode == SOFT_START and t - state.mode_start >= params.soft_start_time:
        enter(RUNNING, "neutral reached: following the cue when the telemetry is valid",
              weight_from=0.0, weight_to=0.0, weight_start=t)
    if mode == RUNNING:
        # Time without a valid packet, counted from the start of RUNNING at the latest.
        age = min(float(telemetry_age), t - state.mode_start)
        if age > params.park_timeout:
            enter(PARKING, f"watchdog: no valid telemetry for {age:.3f} s (> "
                           f"{params.park_timeout:g} s): park", latched=True)
        else:
            fresh = float(telemetry_age) <= params.neutral_timeout
            wanted = 1.0 if fresh else 0.0
            if wanted != state.weight_to:
                w = _weight(state, t, params)
                if fresh:
                    log(Intervention(t, "telemetry valid: fading the cue in"))
                    state = replace(state, weight_from=w, weight_to=1.0, weight_start=t,
                                    returning=False)
                else:
                    log(Intervention(t, f"watchdog: no valid telemetry for "
                                        f"{float(telemetry_age):.3f} s (> "
                                        f"{params.neutral_timeout:g} s): wash out to neutral "
                                        f"(a return over {params.return_time:g} s)"))
                    state = replace(state, weight_from=w, weight_to=0.0, weight_start=t,
                                    returning=True, return_from=state.target.copy(),
                                    return_weight=w)
    if mode == PARKING and t - state.mode_start >= params.park_time:
        enter(PARKED, "parked")

    # The target of this tick.
    active = [False] * len(LIMITERS)
    weight = 0.0
    # The target's analytic rate and acceleration where it is a known blend (None: the cue).
    target_rate = target_acceleration = None
    if mode == PARKED:
        target = parked
        target_rate, target_acceleration = np.zeros(6), np.zeros(6)
    elif mode == SOFT_START:
        T = params.soft_start_time
        s, ds, dds = quintic((t - state.mode_start) / T)
        target = state.blend_from * (1.0 - s)
        target_rate, target_acceleration = -state.blend_from * (ds / T), -state.blend_from * (
            dds / T**2)
    elif mode == PARKING:
        T = params.park_time
        s, ds, dds = quintic((t - state.mode_start) / T)
        target = state.blend_from + s * (parked - state.blend_from)
        target_rate = (parked - state.blend_from) * (ds / T)
        target_acceleration = (parked - state.blend_from) * (dds / T**2)
    elif state.returning:  # the frozen pose to neutral; the (stale) cue is not used
        weight = _weight(state, t, params)
        ratio = weight / state.return_weight if state.return_weight > 0 else 0.0
        target = ratio * state.return_from
        T = params.return_time
        _, ds, dds = quintic((t - state.weight_start) / T)
        gain = ((state.weight_to - state.weight_from) / state.return_weight
                if state.return_weight > 0 else 0.0)
        target_rate = gain * (ds / T) * state.return_from
        target_acceleration = gain * (dds / T**2) * state.return_from
    else:
        cue = np.asarray(cue, dtype=float)
        limit = np.asarray(params.pose_limit, dtype=float)
        lower, upper = stroke_limits
        lower, upper = lower + params.stroke_margin, upper - params.stroke_margin
        weight = _weight(state, t, params)
        code = -1
        if kernels is not None:  # the common case compiled: a finite cue that fits
            code, target = kernels.running_target(cue, limit, lower, upper, weight)
        if code >= 0 and not code & 2:
            active[0] = bool(code & 1)
        else:
            if not np.isfinite(cue).all():  # cannot come from validated telemetry; never passed on
                log(Intervention(t, "non-finite cue replaced by neutral"))
                cue = np.zeros(6)
            clipped = np.minimum(np.maximum(cue, -limit), limit)  # np.clip, without its wrapper
            active[0] = bool((clipped != cue).any())
            scale, clipped = limit_to_strokes(clipped, strokes_of, lower, upper,
                                              inside=None if kernels is None else kernels.inside)
            active[1] = scale < 1.0
            target = weight * clipped
    v_max = np.asarray(params.velocity_limit, dtype=float)
    a_max = np.asarray(params.acceleration_limit, dtype=float)
    if kernels is None:
        pose, rate, acceleration, active[2], active[3] = rate_acceleration_limit(
            state.pose, state.rate, state.target, target, params.period, v_max, a_max)
        ff_rate, ff_acceleration = feedforward_motion(
            pose, rate, acceleration, target, target_rate, target_acceleration,
            active[2] or active[3])
    else:  # the same two laws compiled
        (pose, rate, acceleration, active[2], active[3], ff_rate,
         ff_acceleration) = kernels.limit_and_follow(
            state.pose, state.rate, state.target, target, params.period, v_max, a_max,
            target_rate, target_acceleration)
    for name, was, now in zip(LIMITERS, state.active, active):
        if now != was:
            detail = ""
            if now and name == "pose limit":
                dofs = np.flatnonzero(np.abs(np.asarray(cue, float)) > np.asarray(params.pose_limit))
                detail = " (" + ", ".join(DOFS[j] for j in dofs) + ")"
            log(Intervention(t, f"{name} {'acting' if now else 'released'}{detail}"))
    state = replace(state, pose=pose, rate=rate, target=np.asarray(target, dtype=float).copy(),
                    active=tuple(active))
    return state, SupervisorOutput(pose=pose, rate=rate, acceleration=acceleration,
                                   weight=weight, feedforward_rate=ff_rate,
                                   feedforward_acceleration=ff_acceleration), events


__all__ = ["DOFS", "LIMITERS", "MODE_NAMES", "PARKED", "PARKING", "RUNNING", "SOFT_START",
           "Intervention", "SupervisorOutput", "SupervisorParams", "SupervisorState",
           "check_params", "initial_state", "state_from_vector", "state_to_vector", "supervise"]
