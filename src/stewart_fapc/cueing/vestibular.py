"""Vestibular perception: otolith and semicircular-canal models, per axis of the head.

Transfer functions (:class:`~stewart_fapc.config.schema.VestibularParams`):

    otolith   f_hat / f = K (tau_a s + 1) / ((tau_L s + 1)(tau_s s + 1)),
              K = 0.4, tau_a = 13.2 s, tau_L = 5.33 s, tau_s = 0.66 s
              (DC gain 0.4, about 1 between 1/tau_a and 1/tau_s);
    canal     w_hat / w = tau_L tau_a s^2 / ((tau_a s + 1)(tau_L s + 1)(tau_s s + 1)),
              tau_L = 5.73 s, tau_s = 0.005 s, tau_a = 80 s.

Sources, and what could be checked (issue 20, item a; searched in the stored pages, docs
and code corpora):

- Otolith: the form and the four constants are the Young & Meiry (1968) model as the
  motion-cueing literature uses it (Telban & Cardullo 2005, NASA/CR-2005-213747). The
  report itself was not found in the corpora; the constants K = 0.4, tau_a = 13.2 s,
  tau_L = 5.33 s, tau_s = 0.66 s are the same in an independent open implementation
  (StewardPlatformEvaluation, Z. Miklosic 2021, ``human_perception.py``, taken from the
  Chalmers Vehicle Simulator washout-tuning thesis). Verified against that copy only.
- Canal: the cupula's 5.7 s and the 80 s adaptation are those of the observer model in
  Rader, Oman & Merfeld 2009 (J. Neurophysiol. 102, Table 4: 5.7 s, 80 s); tau_s = 0.005 s
  is Ormsby's short canal constant (as in the open OMSF code, M. Katliar, MPI Tuebingen,
  ``ormsby_model.py``: tau_S = 0.005). The 5.73 s figure (rather than 5.7) is Telban &
  Cardullo's as remembered, not checked against the report. (Reid & Nahon's per-axis
  canal constants, 6.1 / 5.3 / 10.2 s with tau_s = 0.1 s and tau_a = 30 s, found in the same
  open implementation, are a different, older parameter set; not used.)
- Thresholds (Reid & Nahon 1985, UTIAS Report 307, as the cueing literature quotes them):
  0.17, 0.17, 0.28 m/s^2 (x, y, z specific force) and 3.0, 3.6, 2.6 deg/s (roll, pitch, yaw
  rate). NOT verified: the report and a table quoting these numbers were not found in the
  corpora; they are the commonly cited values, written from memory.

The otolith runs on the deviation of the specific force from rest, f - g e_z (the
model is linear, so an error between two sensed signals is the same; the state starts
at zero, the rest equilibrium). :func:`otolith_system` and :func:`canal_system` are Drake
``LinearSystem`` s (three axes each, continuous or ZOH-discrete);
:func:`sensed` filters sampled signals with the same models (ZOH, exact at the samples).
"""

from __future__ import annotations

import numpy as np

from stewart_fapc.config import schema
from stewart_fapc.cueing import filters

AXES = ("x", "y", "z")


def otolith_transfer(params: schema.VestibularParams) -> tuple[np.ndarray, np.ndarray]:
    """(numerator, denominator) of the otolith f_hat / f, highest power first."""
    k, ta, tl, ts = (float(params.otolith_gain), float(params.otolith_lead),
                     float(params.otolith_long), float(params.otolith_short))
    return np.array([k * ta, k]), np.polymul([tl, 1.0], [ts, 1.0])


def canal_transfer(params: schema.VestibularParams) -> tuple[np.ndarray, np.ndarray]:
    """(numerator, denominator) of the canal w_hat / w (with adaptation)."""
    tl, ts, ta = float(params.canal_long), float(params.canal_short), float(params.canal_adaptation)
    return np.array([tl * ta, 0.0, 0.0]), np.polymul(np.polymul([ta, 1.0], [tl, 1.0]), [ts, 1.0])


def state_space(transfer) -> filters.StateSpace:
    """A SISO transfer function (num, den) as a :class:`~stewart_fapc.cueing.filters.StateSpace`."""
    import scipy.signal  # here, not at import: scipy.signal costs ~1.7 s to import

    A, B, C, D = scipy.signal.tf2ss(*transfer)
    return filters.StateSpace(np.asarray(A, float), np.asarray(B, float), np.asarray(C, float),
                              np.asarray(D, float), ("sensed",))


def otolith_state_space(params: schema.VestibularParams, axes: int = 3) -> filters.StateSpace:
    """The otolith on ``axes`` independent axes (input j -> output j), m/s^2 -> m/s^2."""
    return filters.block_diagonal([state_space(otolith_transfer(params))] * axes)


def canal_state_space(params: schema.VestibularParams, axes: int = 3) -> filters.StateSpace:
    """The canals on ``axes`` independent axes, rad/s -> rad/s."""
    return filters.block_diagonal([state_space(canal_transfer(params))] * axes)


def otolith_system(params: schema.VestibularParams, period: float | None = None):
    """Drake ``LinearSystem``: input specific force deviation f - g e_z (3, m/s^2, head
    frame), output sensed specific force (3, m/s^2); ZOH-discrete at ``period`` s."""
    return filters.filter_system(otolith_state_space(params), period)


def canal_system(params: schema.VestibularParams, period: float | None = None):
    """Drake ``LinearSystem``: input angular rate (3, rad/s, head frame), output sensed
    angular rate (3, rad/s)."""
    return filters.filter_system(canal_state_space(params), period)


def _check_times(times) -> tuple[np.ndarray, float]:
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"times: need (N,) with N >= 2 samples, got shape {t.shape}")
    steps = np.diff(t)
    h = float(np.median(steps))
    if not (h > 0 and np.allclose(steps, h, rtol=1e-6, atol=1e-12)):
        raise ValueError("times: the sensed signals need a uniform sample grid")
    return t, h


def _filter(transfer, h: float, u: np.ndarray) -> np.ndarray:
    import scipy.signal

    b, a, _ = scipy.signal.cont2discrete(transfer, h, method="zoh")
    return scipy.signal.lfilter(np.ravel(b), np.ravel(a), u, axis=0)


def sensed(times, specific_force, angular_rate, params: schema.VestibularParams,
           gravity: float) -> tuple[np.ndarray, np.ndarray]:
    """(sensed specific force (N, 3) m/s^2, sensed angular rate (N, 3) rad/s) from the
    head's specific force f (N, 3, f_z = g at rest) and angular rate (N, 3) on a uniform
    grid ``times`` (N,) s, from rest: each axis through the ZOH-discrete otolith and canal
    (module docstring); the otolith on f - g e_z."""
    _, h = _check_times(times)
    f = np.asarray(specific_force, dtype=float) - np.array([0.0, 0.0, float(gravity)])
    w = np.asarray(angular_rate, dtype=float)
    return _filter(otolith_transfer(params), h, f), _filter(canal_transfer(params), h, w)


def thresholds(params: schema.VestibularParams) -> tuple[np.ndarray, np.ndarray]:
    """(specific force thresholds (3,) m/s^2, angular rate thresholds (3,) rad/s)."""
    return (np.asarray(params.specific_force_threshold, float),
            np.asarray(params.angular_rate_threshold, float))


def channel_metrics(times, vehicle, platform, threshold) -> dict:
    """Per axis of (N, 3) sensed signals: RMS error (platform - vehicle), Pearson
    correlation (NaN where either is constant) and false-cue time, s: the time during which
    the platform's sensed cue is above ``threshold`` (3,) and of the opposite sign of the
    vehicle's (which may itself be below threshold: the driver feels a wrong direction)."""
    t = np.asarray(times, dtype=float)
    v, p = np.asarray(vehicle, float), np.asarray(platform, float)
    dt = np.gradient(t) if len(t) > 1 else np.zeros_like(t)
    out = {"rms_error": {}, "correlation": {}, "false_cue_time_s": {}}
    for k, axis in enumerate(AXES):
        e = p[:, k] - v[:, k]
        out["rms_error"][axis] = float(np.sqrt(np.mean(e**2)))
        if np.std(v[:, k]) > 0 and np.std(p[:, k]) > 0:
            out["correlation"][axis] = float(np.corrcoef(v[:, k], p[:, k])[0, 1])
        else:
            out["correlation"][axis] = float("nan")
        false = (np.abs(p[:, k]) > threshold[k]) & (np.sign(p[:, k]) == -np.sign(v[:, k]))
        out["false_cue_time_s"][axis] = float(np.sum(dt[false]))
    return out


def sensed_metrics(times, vehicle_force, vehicle_rate, platform_force, platform_rate,
                   params: schema.VestibularParams) -> dict:
    """:func:`channel_metrics` of the sensed specific force (m/s^2) and angular rate
    (reported in deg/s), the totals over the axes (RMS: root of the sum of squares), and
    ``objective``: sum over the six channels of RMS error / threshold (-), what the tuned
    classical washout minimises."""
    f_threshold, w_threshold = thresholds(params)
    force = channel_metrics(times, vehicle_force, platform_force, f_threshold)
    scale = 180.0 / np.pi
    rate = channel_metrics(times, np.asarray(vehicle_rate) * scale, np.asarray(platform_rate) * scale,
                           w_threshold * scale)
    objective = sum(force["rms_error"][a] / f_threshold[k] + rate["rms_error"][a] / (w_threshold[k] * scale)
                    for k, a in enumerate(AXES))
    for part in (force, rate):
        part["rms_error_total"] = float(np.sqrt(sum(v**2 for v in part["rms_error"].values())))
        part["false_cue_time_total_s"] = float(sum(part["false_cue_time_s"].values()))
    return {"specific_force_m_s2": force, "angular_rate_deg_s": rate, "objective": float(objective)}
