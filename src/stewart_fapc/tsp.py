"""Signal compression method (TSP) for actuator identification: the numerics.

Pure numpy/scipy, no Drake. The paper's §2.2 (Figs. 3-6, Table 1, Eq. 8-10)
with the recipe of the implementation note §10:

1. :func:`make_tsp` — a band-limited time-stretched pulse (a linear up-sweep
   with a flat power spectrum up to ``band_edge``), the test signal (Fig. 3).
2. :func:`compress` — FFT of one steady period of the response, the inverse
   phase filter ``S*`` of the reference, IFFT: the equivalent impulse response
   (Fig. 5), windowed to ``[0, T_w)`` to remove the contributions of the
   nonlinear elements (note §10 step 4).
3. :func:`fit_second_order` — ω_n and ζ of a zero-order-hold discretised
   second-order closed loop (Eq. 8) maximising the normalised
   cross-correlation with the equivalent impulse response: Bode seed, grid,
   then Nelder-Mead; M_n and C_n by Eq. 10 (Fig. 6 data included).

Conventions. ``h`` is the sample period (s). One period has ``N`` samples.
``r[n]`` is applied (held) over ``[n h, (n+1) h)`` and ``y[n] = x(n h)`` is
sampled at the instant ``r[n]`` is applied, before it acts (note §10 step 2):
the record then matches the ZOH model, which has an inherent one-sample delay.

Compression is written for any periodic reference, not only the generated
one: with ``S = DFT(r)`` and ``Y = DFT(y)`` over one period,
``G_eq = Y S* / max|S|^2 = G W`` with the band weight ``W = |S|^2 / max|S|^2``
(``W = |H|^2``: 1 in band, a cosine taper at the edge, 0 above). The model
is weighted by the same ``W`` and windowed the same way, so nothing is divided
by a small number and a constant offset of either signal (DC bin, ``W[0] = 0``)
does not matter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import scipy.optimize

LOOPS = ("continuous", "sampled")


class IdentificationError(ValueError):
    """Bad identification input or settings; the message names what is wrong."""


# --------------------------------------------------------------------------
# 1. Test signal
# --------------------------------------------------------------------------


@dataclass
class TspParams:
    """Band-limited time-stretched pulse (note §10 step 1, §14.17)."""

    sample_period: float = 0.01  # h, s (the paper's 10 ms sampling)
    length_exponent: int = 13  # one period has N = 2**p samples (2**13 at 10 ms: 81.92 s)
    # Stretch m of note §10 in samples: the sweep lasts 2 m samples; None: N/4.
    sweep_length: Optional[int] = None
    band_edge: float = 10.0  # f_max: the sweep rises linearly from 0 to f_max, Hz
    amplitude: float = 0.005  # peak |r|, m (a low amplitude: 5 mm)
    # Width of the cosine taper just below the band edge, fraction of the band.
    taper_fraction: float = 0.05

    @property
    def period_samples(self) -> int:
        return 2 ** int(self.length_exponent)

    @property
    def stretch(self) -> int:
        """m of note §10 (samples)."""
        return self.period_samples // 4 if self.sweep_length is None else int(self.sweep_length)

    @property
    def band_edge_bin(self) -> int:
        """k_max = f_max N h (rounded)."""
        return int(round(self.band_edge * self.period_samples * self.sample_period))


def validate_tsp_params(params: TspParams, prefix: str = "tsp") -> None:
    """Raise :class:`IdentificationError` naming the first bad field."""
    h = _positive_finite(params.sample_period, f"{prefix}.sample_period")
    p = params.length_exponent
    if isinstance(p, bool) or int(p) != p or not 6 <= p <= 24:
        raise IdentificationError(
            f"{prefix}.length_exponent: must be an integer in [6, 24] (N = 2**p samples), got {p!r}")
    n = params.period_samples
    if params.sweep_length is not None:
        m = params.sweep_length
        if isinstance(m, bool) or int(m) != m or not 1 <= m <= n // 2:
            raise IdentificationError(
                f"{prefix}.sweep_length: must be an integer in [1, N/2 = {n // 2}] "
                f"(the sweep lasts 2 m samples), got {m!r}")
    f_max = _positive_finite(params.band_edge, f"{prefix}.band_edge")
    nyquist = 0.5 / h
    if f_max >= nyquist:
        raise IdentificationError(
            f"{prefix}.band_edge: {f_max} Hz must be below the Nyquist frequency {nyquist:g} Hz")
    if params.band_edge_bin < 8:
        raise IdentificationError(
            f"{prefix}.band_edge: {f_max} Hz is only {params.band_edge_bin} frequency bins of "
            f"{1.0 / (n * h):.4g} Hz; use a longer signal or a higher band edge")
    _positive_finite(params.amplitude, f"{prefix}.amplitude")
    taper = _finite(params.taper_fraction, f"{prefix}.taper_fraction")
    if not 0.0 <= taper < 0.5:
        raise IdentificationError(f"{prefix}.taper_fraction: must be in [0, 0.5), got {taper}")


@dataclass(frozen=True)
class StretchedPulse:
    """One period of the test signal and what compression needs to know of it."""

    params: TspParams
    reference: np.ndarray  # r[n], n = 0..N-1, m (peak |r| = amplitude)
    spectrum: np.ndarray  # H[k], k = 0..N/2 (rfft half), unit modulus in band
    shift: int  # circular shift applied to centre the sweep in the period, samples

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.reference.size) * self.params.sample_period

    def repeated(self, periods: int) -> np.ndarray:
        """The reference for ``periods`` back-to-back periods (what is played)."""
        if int(periods) != periods or periods < 1:
            raise IdentificationError(f"periods: must be an integer >= 1, got {periods!r}")
        return np.tile(self.reference, int(periods))


def make_tsp(params: TspParams | None = None) -> StretchedPulse:
    """Band-limited up-sweep TSP of note §10 step 1.

    ``H[k] = exp(-j 2 pi m k^2 / (N k_max))`` for ``1 <= k <= k_max`` (group
    delay ``2 m k / k_max`` samples: the frequency rises linearly from 0 to
    ``f_max`` over ``2 m`` samples), a half-cosine taper over the top
    ``taper_fraction`` of the band, 0 above ``k_max`` and at DC (zero mean).
    The sweep is circularly shifted by ``(N - 2m) / 2`` to centre it, so each
    period starts and ends quiet; then scaled to peak ``amplitude``.
    """
    params = TspParams() if params is None else params
    validate_tsp_params(params)
    n, m, k_max = params.period_samples, params.stretch, params.band_edge_bin
    k = np.arange(n // 2 + 1, dtype=float)
    spectrum = np.exp(-2j * np.pi * m * k**2 / (n * k_max))
    spectrum[0] = 0.0
    spectrum[k > k_max] = 0.0
    k_taper = params.taper_fraction * k_max
    if k_taper > 0:
        edge = (k > k_max - k_taper) & (k <= k_max)
        spectrum[edge] *= 0.5 * (1.0 + np.cos(np.pi * (k[edge] - (k_max - k_taper)) / k_taper))
    shift = (n - 2 * m) // 2
    spectrum = spectrum * np.exp(-2j * np.pi * k * shift / n)
    signal = np.fft.irfft(spectrum, n)
    reference = params.amplitude * signal / np.max(np.abs(signal))
    return StretchedPulse(params=params, reference=reference, spectrum=spectrum, shift=shift)


# --------------------------------------------------------------------------
# 2. Compression
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Compressed:
    """Equivalent impulse response of one period (note §10 steps 3-4)."""

    sample_period: float  # h, s
    raw: np.ndarray  # g_eq over the whole period (N,), before the window, 1/sample
    weight: np.ndarray  # W[k] = |S|^2 / max|S|^2, k = 0..N/2
    window_samples: int  # n_w = T_w / h: g_eq is kept on n in [0, n_w)

    @property
    def windowed(self) -> np.ndarray:
        """g_eq[n], n in [0, n_w): the nonlinear contributions removed (Fig. 5)."""
        return self.raw[: self.window_samples]

    @property
    def period_samples(self) -> int:
        return self.raw.size


def check_window(window: float, sample_period: float, period_samples: int) -> int:
    """Window length in samples; raises unless 2 <= T_w / h <= N / 2 (checked before a run)."""
    window_samples = int(round(_positive_finite(window, "window") / sample_period))
    if not 2 <= window_samples <= period_samples // 2:
        raise IdentificationError(
            f"window: T_w = {window} s is {window_samples} samples; need 2..N/2 = "
            f"{period_samples // 2}")
    return window_samples


def compress(reference: np.ndarray, response: np.ndarray, sample_period: float,
             window: float = 3.0) -> Compressed:
    """Compress one steady period of ``response`` to r into ``g_eq`` (note §10 steps 3-4).

    ``reference`` and ``response`` are one period each (same length N, any
    constant offset). ``window`` is T_w in s (2-3 s for ω_n ≈ 8, ζ ≈ 0.7):
    for an up-sweep the harmonic and intermodulation products of a nonlinear
    element compress to negative lags (they wrap to the end of the frame), so
    keeping ``[0, T_w)`` removes them.
    """
    r = np.asarray(reference, dtype=float)
    y = np.asarray(response, dtype=float)
    if r.ndim != 1 or r.shape != y.shape:
        raise IdentificationError(
            f"compress: reference and response must be 1-D of one length, got {r.shape} and {y.shape}")
    h = _positive_finite(sample_period, "sample_period")
    _check_finite(r, "reference")
    _check_finite(y, "response")
    n = r.size
    window_samples = check_window(window, h, n)
    spectrum_r = np.fft.rfft(r - r.mean())
    spectrum_y = np.fft.rfft(y - y.mean())
    power = np.abs(spectrum_r) ** 2
    peak = power.max()
    if not peak > 0:
        raise IdentificationError("reference: the reference is constant; nothing to identify")
    weight = power / peak
    weight[0] = 0.0
    g_eq = np.fft.irfft(spectrum_y * np.conj(spectrum_r) / peak, n)
    return Compressed(sample_period=h, raw=g_eq, weight=weight, window_samples=window_samples)


# --------------------------------------------------------------------------
# 3. Model: ZOH-discretised second-order closed loop (Eq. 8)
# --------------------------------------------------------------------------


def discrete_model(omega_n, zeta, sample_period: float,
                   loop: str = "continuous") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State-space (Phi, Gamma, C) of the sampled P loop, state [x, x_dot].

    ``loop="continuous"``: the P law acts continuously (analog, or at the
    plant rate); only r is a ZOH signal. The model is the ZOH discretisation
    of Eq. 8, ``w^2 / (s^2 + 2 z w s + w^2)``.
    ``loop="sampled"``: the P law itself runs at the sample period and holds
    the valve command: the ZOH discretisation of the open loop
    ``w^2 / (s (s + 2 z w))`` (Eq. 5 with K_p K_sv / M_n = w^2, C_n / M_n = 2 z w)
    closed by ``u[n] = r[n] - y[n]``.

    ``omega_n`` and ``zeta`` may be arrays of one shape S: then Phi is
    S + (2, 2) and Gamma S + (2,). Closed form (checked against
    ``scipy.linalg.expm`` in the tests): ``exp(A h) = exp(mu h) [cosh(delta h) I
    + sinh(delta h) / delta (A - mu I)]`` with ``mu = -z w``,
    ``delta^2 = w^2 (z^2 - 1)``; ``Gamma = A^-1 (Phi - I) B``.
    """
    if loop not in LOOPS:
        raise IdentificationError(f"loop: unknown value {loop!r}; choose one of {list(LOOPS)}")
    w = np.asarray(omega_n, dtype=float)
    z = np.asarray(zeta, dtype=float)
    w, z = np.broadcast_arrays(w, z)
    h = float(sample_period)
    d = 2.0 * z * w
    phi = np.empty(w.shape + (2, 2))
    gamma = np.empty(w.shape + (2,))
    if loop == "continuous":
        mu = -z * w
        delta2 = w * w * (z * z - 1.0)
        root = np.sqrt(np.abs(delta2))
        x = root * h
        small = x < 1e-4
        safe = np.where(small, 1.0, root)
        # ch = cosh(delta h), sh = sinh(delta h) / delta, real on both sides of z = 1.
        ch = np.where(delta2 >= 0, np.cosh(x), np.cos(x))
        sh = np.where(delta2 >= 0, np.sinh(x), np.sin(x)) / safe
        sh = np.where(small, h * (1.0 + np.sign(delta2) * x * x / 6.0), sh)
        e = np.exp(mu * h)
        phi[..., 0, 0] = e * (ch - mu * sh)
        phi[..., 0, 1] = e * sh
        phi[..., 1, 0] = -e * w * w * sh
        phi[..., 1, 1] = e * (ch + (-d - mu) * sh)
        gamma[..., 0] = 1.0 - phi[..., 1, 1] - d * phi[..., 0, 1]
        gamma[..., 1] = w * w * phi[..., 0, 1]
    else:
        decay = np.exp(-d * h)
        lag = -np.expm1(-d * h) / d  # (1 - exp(-d h)) / d
        phi[..., 0, 0] = 1.0
        phi[..., 0, 1] = lag
        phi[..., 1, 0] = 0.0
        phi[..., 1, 1] = decay
        gamma[..., 0] = w * w * (h - lag) / d
        gamma[..., 1] = w * w * lag
        phi[..., :, 0] -= gamma  # close the loop: u[n] = r[n] - x[n]
    return phi, gamma, np.array([1.0, 0.0])


def _frequency_response(phi: np.ndarray, gamma: np.ndarray, n: int) -> np.ndarray:
    """C (zI - Phi)^-1 Gamma at z = exp(j 2 pi k / n), k = 0..n/2, by the adjugate (C = [1, 0])."""
    z = np.exp(2j * np.pi * np.arange(n // 2 + 1) / n)
    p = phi[..., None, :, :]
    g = gamma[..., None, :]
    det = (z - p[..., 0, 0]) * (z - p[..., 1, 1]) - p[..., 0, 1] * p[..., 1, 0]
    return ((z - p[..., 1, 1]) * g[..., 0] + p[..., 0, 1] * g[..., 1]) / det


def model_frequency_response(omega_n: float, zeta: float, sample_period: float, n: int,
                             loop: str = "continuous") -> np.ndarray:
    """``G_m(z)`` at ``z = exp(j 2 pi k / n)``, k = 0..n/2 (rfft bins)."""
    phi, gamma, _ = discrete_model(omega_n, zeta, sample_period, loop)
    return _frequency_response(phi, gamma, n)


def model_impulse_response(omega_n: float, zeta: float, compressed: Compressed,
                           loop: str = "continuous") -> np.ndarray:
    """The model's equivalent impulse response, weighted and windowed like g_eq (note §10 step 5)."""
    n = compressed.period_samples
    g = model_frequency_response(omega_n, zeta, compressed.sample_period, n, loop)
    return np.fft.irfft(g * compressed.weight, n)[: compressed.window_samples]


def normalised_cross_correlation(a: np.ndarray, b: np.ndarray) -> float:
    """rho = sum a b / sqrt(sum a^2 sum b^2) (note §10 step 6)."""
    denominator = math.sqrt(float(np.dot(a, a)) * float(np.dot(b, b)))
    return float(np.dot(a, b)) / denominator if denominator > 0 else 0.0


# --------------------------------------------------------------------------
# 4. Fit
# --------------------------------------------------------------------------


@dataclass
class FitParams:
    """Cross-correlation fit of ω_n, ζ (note §10 steps 5-6)."""

    window: float = 3.0  # T_w, s: g_eq kept on [0, T_w) (nonlinear contributions removed)
    loop: str = "continuous"  # model: "continuous" P loop or "sampled" (P law at h), see discrete_model
    # Grid: omega_n over [lo, hi] x the Bode seed, log-spaced; zeta over [lo, hi], log-spaced.
    omega_span: tuple[float, float] = (0.5, 2.0)
    zeta_range: tuple[float, float] = (0.05, 3.0)
    grid_points: int = 41  # per axis
    # Bode bins used for the seed and the plot: where the band weight W >= this.
    band_weight: float = 0.5


def validate_fit_params(params: FitParams, prefix: str = "fit") -> None:
    _positive_finite(params.window, f"{prefix}.window")
    if params.loop not in LOOPS:
        raise IdentificationError(f"{prefix}.loop: unknown value {params.loop!r}; choose one of {list(LOOPS)}")
    for name in ("omega_span", "zeta_range"):
        lo, hi = (_positive_finite(v, f"{prefix}.{name}") for v in getattr(params, name))
        if not lo < hi:
            raise IdentificationError(f"{prefix}.{name}: need lower < upper, got ({lo}, {hi})")
    if int(params.grid_points) != params.grid_points or params.grid_points < 3:
        raise IdentificationError(f"{prefix}.grid_points: must be an integer >= 3, got {params.grid_points!r}")
    if not 0.0 < params.band_weight <= 1.0:
        raise IdentificationError(f"{prefix}.band_weight: must be in (0, 1], got {params.band_weight}")


@dataclass(frozen=True)
class Bode:
    """Bode data of the measured equivalent impulse response and of the fitted model (Fig. 6)."""

    frequency: np.ndarray  # rad/s, the in-band bins
    measured: np.ndarray  # complex: DFT of g_eq divided by W (= Y / R), see measured_bode
    model: np.ndarray  # complex: G_m(exp(j w h)) of the fit

    @staticmethod
    def magnitude_db(g: np.ndarray) -> np.ndarray:
        return 20.0 * np.log10(np.abs(g))

    @staticmethod
    def phase_deg(g: np.ndarray) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(g)))


@dataclass(frozen=True)
class SecondOrderFit:
    """Result for one actuator: Eq. 8-10 and the data of Figs. 5-6."""

    omega_n: float  # rad/s
    zeta: float  # 1
    cross_correlation: float  # rho at the optimum
    kp_ksv: float  # K_p K_sv used in Eq. 10, N/m
    seed_omega_n: float  # Bode seed, rad/s
    seed_zeta: float
    grid_omega_n: float  # best grid point
    grid_zeta: float
    # Least-squares scale of the model on g_eq: the loop's static gain relative to Eq. 8's 1
    # (rho ignores it; < 1 e.g. when gravity softens the loop, friction, or a wrong K_p K_sv).
    gain: float
    lag: np.ndarray = field(repr=False)  # s, n h for n in [0, n_w)
    impulse_response: np.ndarray = field(repr=False)  # g_eq windowed, 1/sample
    model_impulse_response: np.ndarray = field(repr=False)  # g_m windowed, 1/sample
    bode: Bode = field(repr=False)

    @property
    def mass(self) -> float:
        """M_n = K_p K_sv / w_n^2, Eq. 10, kg."""
        return nominal_from_loop(self.omega_n, self.zeta, self.kp_ksv)[0]

    @property
    def damping(self) -> float:
        """C_n = 2 z w_n M_n, Eq. 10, N s/m."""
        return nominal_from_loop(self.omega_n, self.zeta, self.kp_ksv)[1]


def nominal_from_loop(omega_n: float, zeta: float, kp_ksv: float) -> tuple[float, float]:
    """Eq. 10: ``M_n = K_p K_sv / w_n^2``, ``C_n = 2 z sqrt(K_p K_sv M_n) = 2 z w_n M_n``."""
    mass = kp_ksv / omega_n**2
    return mass, 2.0 * zeta * omega_n * mass


def loop_from_nominal(mass: float, damping: float, kp_ksv: float) -> tuple[float, float]:
    """Inverse of Eq. 10: ``w_n = sqrt(K_p K_sv / M)``, ``z = C / (2 sqrt(K_p K_sv M))``."""
    return math.sqrt(kp_ksv / mass), damping / (2.0 * math.sqrt(kp_ksv * mass))


def measured_bode(compressed: Compressed, band_weight: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """(omega rad/s, G) measured: ``DFT(g_eq) / W = Y / R`` on the bins with ``W >= band_weight``.

    From the whole compressed frame: the window would cut the two-sided
    band-limited pulse and bias the low frequencies (the fit windows the model
    the same way, so it is not affected). With a nonlinear element this
    includes the harmonic contributions.
    """
    n, h = compressed.period_samples, compressed.sample_period
    bins = np.flatnonzero(compressed.weight >= band_weight)
    g = np.fft.rfft(compressed.raw)[bins] / compressed.weight[bins]
    return 2.0 * np.pi * bins / (n * h), g


def bode_seed(omega: np.ndarray, g: np.ndarray, sample_period: float,
              loop: str = "continuous") -> tuple[Optional[float], Optional[float]]:
    """Seed from the Bode plot (paper Fig. 6, note §10 step 6).

    The phase of Eq. 8 is -90 deg at w_n and |G(j w_n)| = 1 / (2 z). The ZOH
    and the sampling add about -w h / 2 of phase, removed first (for the
    "sampled" loop the P law's hold adds about as much again inside the loop;
    the seed is only a seed). Returns (None, None) if the phase does not reach
    -90 deg in the band.
    """
    phase = np.unwrap(np.angle(g)) + omega * sample_period / 2.0
    # Unwrap may start at -2 pi k: bring the first bin near 0.
    phase -= 2.0 * np.pi * np.round(phase[0] / (2.0 * np.pi))
    below = np.flatnonzero(phase <= -np.pi / 2.0)
    if below.size == 0 or below[0] == 0:
        return None, None
    i = below[0]
    t = (phase[i - 1] + np.pi / 2.0) / (phase[i - 1] - phase[i])
    omega_seed = omega[i - 1] + t * (omega[i] - omega[i - 1])
    magnitude = abs(g[i - 1]) + t * (abs(g[i]) - abs(g[i - 1]))
    return float(omega_seed), float(0.5 / magnitude) if magnitude > 0 else None


def fit_second_order(compressed: Compressed, kp_ksv: float,
                     params: FitParams | None = None) -> SecondOrderFit:
    """ω_n, ζ maximising the cross-correlation rho of g_eq and g_m; M_n, C_n by Eq. 10.

    Seeded from the Bode plot, then a log-spaced grid (ω_n over
    ``omega_span`` x seed, ζ over ``zeta_range``), then Nelder-Mead on
    (ln ω_n, ln ζ) from the best grid point.
    """
    params = FitParams() if params is None else params
    validate_fit_params(params)
    kp_ksv = _positive_finite(kp_ksv, "kp_ksv")
    h, n = compressed.sample_period, compressed.period_samples
    target = compressed.windowed
    if not np.any(target):
        raise IdentificationError("response: the equivalent impulse response is zero (no response?)")
    omega, g = measured_bode(compressed, params.band_weight)
    if omega.size < 4:
        raise IdentificationError(
            f"reference: only {omega.size} frequency bins carry the signal; not a broadband test signal")
    seed_omega, seed_zeta = bode_seed(omega, g, h, params.loop)
    band_top = float(omega[-1])
    if seed_omega is None:  # no -90 deg crossing in band: search the whole band and above
        grid_omega = np.geomspace(band_top / 50.0, 2.0 * band_top, params.grid_points)
    else:
        grid_omega = seed_omega * np.geomspace(*params.omega_span, params.grid_points)
    grid_omega = grid_omega[grid_omega < 0.9 * np.pi / h]  # below Nyquist
    if grid_omega.size == 0:
        raise IdentificationError(f"fit: the Bode seed w_n = {seed_omega:.4g} rad/s is above the "
                                  f"Nyquist frequency {np.pi / h:.4g} rad/s; sample faster")
    grid_zeta = np.geomspace(*params.zeta_range, params.grid_points)

    target_norm = math.sqrt(float(np.dot(target, target)))

    def rho_row(w: float) -> np.ndarray:
        # rho for one omega_n and every zeta of the grid, batched through one irfft.
        phi, gamma, _ = discrete_model(w, grid_zeta, h, params.loop)
        responses = _frequency_response(phi, gamma, n)
        models = np.fft.irfft(responses * compressed.weight, n, axis=1)[:, : compressed.window_samples]
        norms = np.linalg.norm(models, axis=1) * target_norm
        return np.where(norms > 0, models @ target / np.where(norms > 0, norms, 1.0), -1.0)

    table = np.array([rho_row(w) for w in grid_omega])
    if not np.all(np.isfinite(table)):
        raise IdentificationError("fit: the cross-correlation is not finite on the grid")
    i, j = np.unravel_index(np.argmax(table), table.shape)

    def cost(theta: np.ndarray) -> float:
        w, zeta = np.exp(theta)
        if not (w < 0.95 * np.pi / h and 1e-4 < zeta < 50.0):
            return 2.0
        return -normalised_cross_correlation(target, model_impulse_response(w, zeta, compressed, params.loop))

    result = scipy.optimize.minimize(
        cost, np.log([grid_omega[i], grid_zeta[j]]), method="Nelder-Mead",
        options={"xatol": 1e-9, "fatol": 1e-14, "maxiter": 2000},
    )
    omega_n, zeta = (float(v) for v in np.exp(result.x))
    rho = -float(result.fun)
    if not (math.isfinite(omega_n) and math.isfinite(zeta) and -1.0 <= rho <= 1.0 + 1e-12):
        raise IdentificationError(f"fit: did not converge (omega_n={omega_n}, zeta={zeta}, rho={rho})")
    model_g = model_impulse_response(omega_n, zeta, compressed, params.loop)
    model_bode = model_frequency_response(omega_n, zeta, h, n, params.loop)
    bins = np.rint(omega * n * h / (2.0 * np.pi)).astype(int)
    return SecondOrderFit(
        omega_n=omega_n, zeta=zeta, cross_correlation=rho, kp_ksv=kp_ksv,
        seed_omega_n=float("nan") if seed_omega is None else seed_omega,
        seed_zeta=float("nan") if seed_zeta is None else seed_zeta,
        grid_omega_n=float(grid_omega[i]), grid_zeta=float(grid_zeta[j]),
        gain=float(np.dot(target, model_g) / np.dot(model_g, model_g)),
        lag=np.arange(compressed.window_samples) * h,
        impulse_response=target.copy(), model_impulse_response=model_g,
        bode=Bode(frequency=omega, measured=g, model=model_bode[bins]),
    )


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def _finite(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise IdentificationError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(value):
        raise IdentificationError(f"{name}: must be finite, got {value}")
    return value


def _positive_finite(value, name: str) -> float:
    value = _finite(value, name)
    if value <= 0:
        raise IdentificationError(f"{name}: must be > 0, got {value}")
    return value


def _check_finite(array: np.ndarray, name: str) -> None:
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise IdentificationError(f"{name}: sample {bad[0]} is {array[bad[0]]} (not finite)")
