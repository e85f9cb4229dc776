"""Actuator identification by the signal compression method (paper §2.2, Table 1).

The numerics (test signal, compression, fit) live in :mod:`stewart_fapc.tsp`;
this module is the pipeline around them:

* :func:`identify_response` / :func:`identify_record` — one or several
  actuators from recorded arrays or a :class:`Record`;
* :func:`read_record_csv` / :func:`write_record_csv` — recorded data files;
* :func:`simulate_second_order_loop` — a synthetic P loop (tests, demos);
* :func:`identify_plant` — every actuator of the Drake plant in a
  proportional position loop (needs :mod:`stewart_fapc.plant`);
* :func:`write_report` — ``identification.json``, ``table1.md``, figures like
  the paper's Figs. 3-6 and the record as CSV;
* :func:`apply_identified_nominal` — a scenario whose nominal model (Eq. 7)
  is the identified M_n, C_n (``Scenario.nominal_source``).

Recorded-data CSV format. A header line, then one row per sample; lines
starting with ``#`` are comments. Columns (case-insensitive):

* ``time`` (s): strictly increasing with a constant step (the sample period h);
* either ``reference`` and ``response`` (one actuator, reported as 1),
* or ``reference`` and ``response_1`` .. ``response_6`` (any subset; one shared
  reference),
* or pairs ``reference_j``, ``response_j`` (j in 1..6, any subset): one
  experiment per actuator on a common time base starting at the first row.

Other columns are ignored.

``reference`` is the position reference r[n] (m) of the proportional loop,
``response`` the measured stroke y[n] (m, any constant offset), sampled at the
instant r[n] is applied (note §10 step 2). The record starts at the start of a
signal period and holds P >= 1 whole periods of N samples (trailing samples
are ignored). With P >= 2 the first period is discarded as the transient and
the others are averaged; with P = 1 the record must start at rest.

The plant experiment (:func:`identify_plant`). Each actuator j is in the loop
``U_A = K_p (r_j - x_j) + U_ff`` (``K_p = K_p K_sv / K_sv``; ``U_ff`` the gravity
feed-forward that holds home, a constant that only sets the operating point).
The P law runs at every plant step (1 ms, like an analog servo amplifier,
:class:`PositionLoop`); the reference is a 10 ms zero-order-hold signal
(:class:`SampledReference`) and y[n] is the stroke at the instant r[n] starts.
So the record matches the ZOH discretisation of the continuous loop, the
fit's ``loop="continuous"`` model. (A P law in the 10 ms computer is the
``"sampled"`` model, for hardware that works that way; fitting it with the
continuous model lowers zeta by about w_n h / 4.) ``excitation="single"`` plays
the signal on one actuator while the five others hold reference 0 (the
issue's protocol); ``"common"`` plays it on all six at once (heave).

What the plant's parameters imply (:func:`implied_loop`): the loops are
coupled by the platform and softened by gravity, so a single actuator's loop is
not second order; the implied values are those of the same experiment and fit
run on the loops linearised about home (``hydraulics.linearised_p_loop``);
for the "common" excitation also the exact heave-mode values.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import math
import os
import re
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from stewart_fapc import config
from stewart_fapc.tsp import (
    Compressed,
    FitParams,
    IdentificationError,
    SecondOrderFit,
    TspParams,
    compress,
    fit_second_order,
    loop_from_nominal,
    make_tsp,
    _finite,
    _positive_finite as _positive,
    validate_fit_params,
    validate_tsp_params,
)

NUM_LEGS = config.NUM_LEGS
# Non-uniform time: a step may differ from the mean step by this fraction.
TIME_STEP_TOLERANCE = 1e-3
# Periodicity check of the reference across recorded periods, fraction of max|r|.
PERIODICITY_TOLERANCE = 1e-3

__all__ = [
    "ActuatorIdentification", "IdentificationError", "IdentificationReport", "PlantExperiment",
    "PositionLoop", "Record", "SampledReference", "apply_identified_nominal", "experiment_references",
    "figures", "identify_csv", "identify_plant", "identify_record", "identify_response", "implied_loop",
    "load_identification", "proportional_valve_command", "read_record_csv", "run_plant_experiment",
    "simulate_linearised_loops", "simulate_second_order_loop", "steady_period", "write_record_csv",
    "write_report", "write_test_signal_csv",
]


# --------------------------------------------------------------------------
# Records
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Record:
    """Recorded experiments on a common time base: row k of ``references`` and
    ``responses`` is actuator ``actuators[k]`` (1-based)."""

    time: np.ndarray  # (L,), s
    references: np.ndarray  # (K, L), m
    responses: np.ndarray  # (K, L), m
    actuators: tuple[int, ...]  # (K,), 1..6
    source: str = ""  # file name or "plant"

    @property
    def sample_period(self) -> float:
        return float((self.time[-1] - self.time[0]) / (self.time.size - 1))

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else ""
        time, refs, resps = (np.asarray(a, dtype=float) for a in
                             (self.time, self.references, self.responses))
        if time.ndim != 1 or time.size < 2:
            raise IdentificationError(f"{where}time: need at least 2 samples, got {time.size}")
        if refs.ndim != 2 or refs.shape != resps.shape or refs.shape[1] != time.size:
            raise IdentificationError(
                f"{where}references {refs.shape} and responses {resps.shape} must both be "
                f"(actuators, {time.size} samples)")
        if len(self.actuators) != refs.shape[0]:
            raise IdentificationError(f"{where}{len(self.actuators)} actuator labels for "
                                      f"{refs.shape[0]} responses")
        for j in self.actuators:
            if int(j) != j or not 1 <= j <= NUM_LEGS:
                raise IdentificationError(f"{where}actuator label {j!r} is not in 1..{NUM_LEGS}")
        if len(set(self.actuators)) != len(self.actuators):
            raise IdentificationError(f"{where}actuator labels repeat: {list(self.actuators)}")
        _check_time(time, where)
        for name, array in (("reference", refs), ("response", resps)):
            for k, j in enumerate(self.actuators):
                bad = np.flatnonzero(~np.isfinite(array[k]))
                if bad.size:
                    n = bad[0]
                    raise IdentificationError(
                        f"{where}{name} of actuator {j}: sample {n} (time {time[n]:.6g} s) is "
                        f"{array[k, n]} (not finite)")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "references", refs)
        object.__setattr__(self, "responses", resps)
        object.__setattr__(self, "actuators", tuple(int(j) for j in self.actuators))


def _check_time(time: np.ndarray, where: str = "", row_offset: int = 0) -> None:
    """Finite, strictly increasing, constant step (row numbers are 0-based + offset)."""
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        raise IdentificationError(f"{where}time: row {bad[0] + row_offset} is {time[bad[0]]} (not finite)")
    steps = np.diff(time)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        n = back[0] + 1
        raise IdentificationError(
            f"{where}time: row {n + row_offset} ({time[n]:.9g} s) is not after the previous row "
            f"({time[n - 1]:.9g} s); time must be strictly increasing")
    h = (time[-1] - time[0]) / (time.size - 1)
    off = np.abs(steps - h) > TIME_STEP_TOLERANCE * h
    if np.any(off):
        n = np.flatnonzero(off)[0] + 1
        raise IdentificationError(
            f"{where}time: non-uniform sampling: the step before row {n + row_offset} "
            f"({time[n]:.9g} s) is {steps[n - 1]:.9g} s but the mean sample period is {h:.9g} s "
            f"(tolerance {TIME_STEP_TOLERANCE:.0e} relative); resample to a constant period")


_COLUMN = re.compile(r"^(reference|response)(?:_(\d+))?$")


def read_record_csv(path: str | os.PathLike) -> Record:
    """Read a recorded-data CSV (format in the module docstring); errors name row and column."""
    path = Path(path)
    where = f"{path}: "
    if not path.is_file():
        raise IdentificationError(f"{where}file does not exist")
    with open(path, newline="") as handle:
        lines = [(number, line) for number, line in enumerate(handle, start=1)
                 if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise IdentificationError(f"{where}empty file (expected a header line and data rows)")
    rows = list(csv.reader(line for _, line in lines))
    line_numbers = [number for number, _ in lines]
    header = [name.strip().lower() for name in rows[0]]
    if len(set(header)) != len(header):
        duplicates = sorted({name for name in header if header.count(name) > 1})
        raise IdentificationError(f"{where}duplicate column(s) {duplicates}")
    if "time" not in header:
        raise IdentificationError(f"{where}missing column 'time' (columns: {header})")
    shared_reference = "reference" in header
    references: dict[int, str] = {}
    responses: dict[int, str] = {}
    for name in header:
        match = _COLUMN.match(name)
        if name == "time" or match is None:
            continue
        kind, index = match.groups()
        label = 1 if index is None else int(index)
        if not 1 <= label <= NUM_LEGS:
            raise IdentificationError(f"{where}column {name!r}: actuator number must be 1..{NUM_LEGS}")
        if index is None and kind == "reference":
            continue
        (references if kind == "reference" else responses)[label] = name
    if "response" in header and any(k for k in responses if responses[k] != "response"):
        raise IdentificationError(f"{where}use either 'response' or 'response_j' columns, not both")
    if not responses:
        raise IdentificationError(
            f"{where}missing column 'response' (or response_1..response_{NUM_LEGS}); columns: {header}")
    for label in responses:
        if label not in references and not shared_reference:
            raise IdentificationError(
                f"{where}column {responses[label]!r} has no 'reference_{label}' and there is no "
                "shared 'reference' column")
    for label in references:
        if label not in responses:
            raise IdentificationError(f"{where}column {references[label]!r} has no "
                                      f"'response_{label}'")
    data = np.empty((len(rows) - 1, len(header)))
    for r, row in enumerate(rows[1:]):
        line = line_numbers[r + 1]
        if len(row) != len(header):
            raise IdentificationError(
                f"{where}line {line}: expected {len(header)} values ({', '.join(header)}), got {len(row)}")
        for c, cell in enumerate(row):
            try:
                data[r, c] = float(cell)
            except ValueError:
                raise IdentificationError(
                    f"{where}line {line}, column {header[c]!r}: {cell.strip()!r} is not a number") from None
            if not math.isfinite(data[r, c]):
                raise IdentificationError(
                    f"{where}line {line}, column {header[c]!r}: {cell.strip()} (NaN or infinite "
                    "values are not allowed)")
    if data.shape[0] < 2:
        raise IdentificationError(f"{where}need at least 2 data rows, got {data.shape[0]}")
    time = data[:, header.index("time")]
    try:
        _check_time(time, where)
    except IdentificationError as error:  # restate the row as a file line
        message = re.sub(r"row (\d+)", lambda m: f"line {line_numbers[int(m.group(1)) + 1]}", str(error))
        raise IdentificationError(message) from None
    labels = sorted(responses)
    refs = np.array([data[:, header.index(references.get(j, "reference"))] for j in labels])
    resps = np.array([data[:, header.index(responses[j])] for j in labels])
    return Record(time=time, references=refs, responses=resps, actuators=tuple(labels), source=str(path))


def write_record_csv(path: str | os.PathLike, record: Record, comment: str = "") -> Path:
    """Write ``record`` as CSV (pairs ``reference_j, response_j``; ``reference, response`` for
    a single actuator 1), atomically."""
    buffer = io.StringIO()
    for line in comment.splitlines():
        buffer.write(f"# {line}\n")
    single = record.actuators == (1,)
    names = ["time"]
    for j in record.actuators:
        names += ["reference", "response"] if single else [f"reference_{j}", f"response_{j}"]
    buffer.write(",".join(names) + "\n")
    columns = [record.time]
    for k in range(len(record.actuators)):
        columns += [record.references[k], record.responses[k]]
    table = np.column_stack(columns)
    for row in table:
        buffer.write(",".join(f"{v:.12g}" for v in row) + "\n")
    path = Path(path)
    config.atomic_write_text(path, buffer.getvalue())
    return path


def write_test_signal_csv(path: str | os.PathLike, params: TspParams | None = None,
                          periods: int = 3) -> Path:
    """Write ``periods`` periods of the test signal as CSV ``time, reference`` (s, m) for hardware."""
    pulse = make_tsp(params)
    reference = pulse.repeated(periods)
    h = pulse.params.sample_period
    buffer = io.StringIO()
    p = pulse.params
    buffer.write(f"# stewart-fapc time-stretched pulse: h = {h} s, N = 2**{p.length_exponent} samples "
                 f"per period, m = {p.stretch}, band edge {p.band_edge} Hz, amplitude {p.amplitude} m, "
                 f"{periods} periods\n")
    buffer.write("time,reference\n")
    for n, value in enumerate(reference):
        buffer.write(f"{n * h:.12g},{value:.12g}\n")
    path = Path(path)
    config.atomic_write_text(path, buffer.getvalue())
    return path


# --------------------------------------------------------------------------
# Identification of one response
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class ActuatorIdentification:
    """The identification of one actuator (a row of Table 1)."""

    actuator: int  # 1..6
    fit: SecondOrderFit
    compressed: Compressed
    reference_period: np.ndarray = field(repr=False)  # one period of r, m
    response_period: np.ndarray = field(repr=False)  # the averaged steady period of y, m
    periods_used: int = 1  # periods averaged

    @property
    def omega_n(self) -> float:
        return self.fit.omega_n

    @property
    def zeta(self) -> float:
        return self.fit.zeta

    @property
    def mass(self) -> float:
        return self.fit.mass

    @property
    def damping(self) -> float:
        return self.fit.damping

    def summary(self) -> dict:
        """The JSON entry: omega_n (rad/s), zeta, cross_correlation, M_n (kg), C_n (N s/m)."""
        f = self.fit
        return {
            "actuator": self.actuator, "omega_n": f.omega_n, "zeta": f.zeta,
            "cross_correlation": f.cross_correlation, "M_n": f.mass, "C_n": f.damping,
            "gain": f.gain, "seed_omega_n": f.seed_omega_n, "seed_zeta": f.seed_zeta,
            "periods_used": self.periods_used,
        }


def steady_period(reference: np.ndarray, response: np.ndarray, period_samples: int,
                  name: str = "") -> tuple[np.ndarray, np.ndarray, int]:
    """(r, y_mean, periods averaged): whole periods from the start; the first one dropped if
    there are two or more. Checks the length and the periodicity of r."""
    r = np.asarray(reference, dtype=float)
    y = np.asarray(response, dtype=float)
    n = int(period_samples)
    where = f"{name}: " if name else ""
    periods = r.size // n
    if periods < 1:
        raise IdentificationError(
            f"{where}the record has {r.size} samples, shorter than one signal period of {n} "
            f"samples; record at least one whole period (or give the right period length)")
    r_periods = r[: periods * n].reshape(periods, n)
    y_periods = y[: periods * n].reshape(periods, n)
    scale = np.max(np.abs(r_periods))
    if periods >= 2:
        mismatch = np.max(np.abs(r_periods[1:] - r_periods[0]))
        if mismatch > PERIODICITY_TOLERANCE * scale:
            raise IdentificationError(
                f"{where}the reference does not repeat with a period of {n} samples (differs by "
                f"{mismatch:.3g} m between periods, max |r| = {scale:.3g} m): wrong period length, "
                "or the record does not start at the start of a period")
        r_periods, y_periods = r_periods[1:], y_periods[1:]
    return r_periods[0].copy(), y_periods.mean(axis=0), r_periods.shape[0]


def identify_response(reference: np.ndarray, response: np.ndarray, sample_period: float,
                      period_samples: int, kp_ksv: float, fit: FitParams | None = None,
                      actuator: int = 1, name: str = "") -> ActuatorIdentification:
    """Identify one actuator from its reference and response (whole record, see :func:`steady_period`).

    ``kp_ksv`` is the loop gain K_p K_sv (N/m) used for M_n, C_n by Eq. 10.
    """
    fit = FitParams() if fit is None else fit
    validate_fit_params(fit)
    r, y, used = steady_period(reference, response, period_samples, name or f"actuator {actuator}")
    compressed = compress(r, y, sample_period, fit.window)
    result = fit_second_order(compressed, kp_ksv, fit)
    return ActuatorIdentification(actuator=actuator, fit=result, compressed=compressed,
                                  reference_period=r, response_period=y, periods_used=used)


def identify_record(record: Record, kp_ksv: float, period_samples: int,
                    fit: FitParams | None = None) -> list[ActuatorIdentification]:
    """Identify every actuator of a record."""
    where = record.source or "record"
    return [
        identify_response(record.references[k], record.responses[k], record.sample_period,
                          period_samples, kp_ksv, fit, actuator=j, name=f"{where}, actuator {j}")
        for k, j in enumerate(record.actuators)
    ]


# --------------------------------------------------------------------------
# Synthetic P loop
# --------------------------------------------------------------------------


def simulate_second_order_loop(reference: np.ndarray, sample_period: float, omega_n: float,
                               zeta: float, kp_ksv: float = 13181.6, coulomb_friction: float = 0.0,
                               friction_velocity: float = 1e-3, substeps: int = 10,
                               noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """y[n] = x(n h) of ``M x'' + C x' + F_c tanh(x'/v_f) = K_p K_sv (r - x)``, r held (ZOH).

    ``M = K_p K_sv / w_n^2`` and ``C = 2 z w_n M`` (Eq. 10); starts at rest at 0;
    RK4 with ``substeps`` steps per sample (independent of the ZOH model of
    :mod:`stewart_fapc.tsp`). ``noise`` adds white measurement noise (m, std).
    """
    mass, damping = kp_ksv / omega_n**2, 2.0 * zeta * omega_n * kp_ksv / omega_n**2
    k_m, c_m, f_m = kp_ksv / mass, damping / mass, coulomb_friction / mass
    v_f = float(friction_velocity)
    dt = sample_period / substeps
    tanh = math.tanh
    x = v = 0.0
    out = np.empty(len(reference))
    for n, r in enumerate(np.asarray(reference, dtype=float).tolist()):
        out[n] = x
        for _ in range(substeps):
            # RK4 of x' = v, v' = k (r - x) - c v - f tanh(v / v_f).
            a1 = k_m * (r - x) - c_m * v - f_m * tanh(v / v_f)
            x2, v2 = x + 0.5 * dt * v, v + 0.5 * dt * a1
            a2 = k_m * (r - x2) - c_m * v2 - f_m * tanh(v2 / v_f)
            x3, v3 = x + 0.5 * dt * v2, v + 0.5 * dt * a2
            a3 = k_m * (r - x3) - c_m * v3 - f_m * tanh(v3 / v_f)
            x4, v4 = x + dt * v3, v + dt * a3
            a4 = k_m * (r - x4) - c_m * v4 - f_m * tanh(v4 / v_f)
            x += dt * (v + 2.0 * v2 + 2.0 * v3 + v4) / 6.0
            v += dt * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
    if noise > 0:
        out = out + noise * np.random.default_rng(seed).standard_normal(out.size)
    return out


# --------------------------------------------------------------------------
# The Drake plant
# --------------------------------------------------------------------------


EXCITATIONS = ("single", "common")


@dataclass
class PlantExperiment:
    """Identification experiment on the simulated platform (paper §2.2)."""

    tsp: TspParams = field(default_factory=TspParams)
    fit: FitParams = field(default_factory=FitParams)
    periods: int = 3  # periods played per experiment; the first is discarded as the transient
    # Loop gain K_p K_sv, N/m; None: the scenario's control.nominal.kp_ksv (Table 1: 13181.6).
    kp_ksv: Optional[float] = None
    # Actuators to identify, 1..6.
    actuators: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
    # "single": one experiment per actuator, the test signal on its reference while the others
    # hold reference 0 in their own P loops (the protocol); "common": one experiment,
    # the same test signal on every reference (a heave excitation at home).
    excitation: str = "single"
    # Time the platform holds home under the P loops before the signal starts, s.
    # (0: it starts in equilibrium, the feed-forward holds home exactly).
    settle_time: float = 0.0


def validate_experiment(experiment: PlantExperiment) -> None:
    validate_tsp_params(experiment.tsp, "tsp")
    validate_fit_params(experiment.fit, "fit")
    if experiment.fit.loop != "continuous":
        raise IdentificationError(
            "fit.loop: the plant experiment runs the P law at the plant rate (an analog-like loop), "
            "so the model must be 'continuous'")
    p = experiment.periods
    if isinstance(p, bool) or int(p) != p or p < 1:
        raise IdentificationError(f"periods: must be an integer >= 1, got {p!r}")
    if experiment.kp_ksv is not None:
        _positive(experiment.kp_ksv, "kp_ksv")
    if not experiment.actuators:
        raise IdentificationError("actuators: give at least one actuator (1..6)")
    for j in experiment.actuators:
        if isinstance(j, bool) or int(j) != j or not 1 <= j <= NUM_LEGS:
            raise IdentificationError(f"actuators: {j!r} is not in 1..{NUM_LEGS}")
    if len(set(experiment.actuators)) != len(experiment.actuators):
        raise IdentificationError(f"actuators: repeated in {list(experiment.actuators)}")
    if experiment.excitation not in EXCITATIONS:
        raise IdentificationError(f"excitation: unknown value {experiment.excitation!r}; choose one "
                                  f"of {list(EXCITATIONS)}")
    settle = _finite(experiment.settle_time, "settle_time")
    if settle < 0:
        raise IdentificationError(f"settle_time: must be >= 0, got {settle}")


def experiment_references(signal: np.ndarray, actuator: Optional[int], excitation: str) -> np.ndarray:
    """(L, 6) reference table: the signal on ``actuator`` (1..6), 0 on the others ("single"),
    or the signal on all six ("common", ``actuator`` ignored)."""
    table = np.zeros((signal.size, NUM_LEGS))
    if excitation == "common":
        table[:] = signal[:, None]
    else:
        table[:, actuator - 1] = signal
    return table


def simulate_linearised_loops(scenario: config.Scenario, references: np.ndarray,
                              sample_period: float, kp_ksv: float) -> np.ndarray:
    """y[n] = x(n h) (L, 6) of the six P loops linearised about home, r held (ZOH), from rest.

    ``M x'' + C x' + K x = K_p K_sv r`` with ``(M, C, K) =
    hydraulics.linearised_p_loop(scenario, kp_ksv)``: the joint-space mass
    matrix (platform, leg swing, rods), C_A, and K_p K_sv I plus gravity's
    stiffness. Exact ZOH discretisation (matrix exponential).
    """
    import scipy.linalg

    from stewart_fapc import hydraulics

    M, C, K = hydraulics.linearised_p_loop(scenario, kp_ksv)
    m_inv = np.linalg.inv(M)
    a = np.zeros((3 * NUM_LEGS, 3 * NUM_LEGS))
    a[:NUM_LEGS, NUM_LEGS:2 * NUM_LEGS] = np.eye(NUM_LEGS)
    a[NUM_LEGS:2 * NUM_LEGS, :NUM_LEGS] = -m_inv @ K
    a[NUM_LEGS:2 * NUM_LEGS, NUM_LEGS:2 * NUM_LEGS] = -m_inv @ C
    a[NUM_LEGS:2 * NUM_LEGS, 2 * NUM_LEGS:] = kp_ksv * m_inv
    block = scipy.linalg.expm(a * sample_period)
    phi, gamma = block[:2 * NUM_LEGS, :2 * NUM_LEGS], block[:2 * NUM_LEGS, 2 * NUM_LEGS:]
    references = np.asarray(references, dtype=float)
    state = np.zeros(2 * NUM_LEGS)
    out = np.empty(references.shape)
    for n in range(references.shape[0]):
        out[n] = state[:NUM_LEGS]
        state = phi @ state + gamma @ references[n]
    return out


def implied_loop(scenario: config.Scenario, experiment: PlantExperiment, kp_ksv: float) -> list[dict]:
    """What the plant's parameters imply for each identified actuator (the reference of the plant check).

    The closed loops are not second order: the platform couples the legs, and
    gravity adds a negative stiffness. So the implied (ω_n, ζ) are computed by
    running the *same experiment* (same signal, excitation, periods, start at
    rest) on the linearised loops of :func:`simulate_linearised_loops` (from
    ``hydraulics.linearised_p_loop``: no Drake) and identifying them with the
    same compression and fit. Comparing the Drake plant's identification with
    these checks the plant, the loop and the recording against the physics;
    the fit itself is checked on exact second-order loops in the tests.

    Each row also has, for reference, ``equivalent_model`` = (ω_n, ζ, M, C)
    of ``hydraulics.equivalent_actuator_model(scenario, excitation)`` and the
    inverse of Eq. 10 (no gravity stiffness; "single" holds the other legs
    rigidly), and for the "common" excitation ``heave_mode``: per leg
    ``m = (M u)_j``, ``c = (C u)_j``, ``k = (K u)_j`` with u = (1, ..., 1),
    ``w_n = sqrt(k / m)``, ``z = c / (2 sqrt(k m))`` (exactly second order when
    u is an eigenvector of M and K, as on the symmetric default platform).
    """
    from stewart_fapc import hydraulics

    pulse = make_tsp(experiment.tsp)
    signal = pulse.repeated(experiment.periods)
    h, n = experiment.tsp.sample_period, experiment.tsp.period_samples
    mass_eq, damping_eq = hydraulics.equivalent_actuator_model(scenario, experiment.excitation)
    M, C, K = hydraulics.linearised_p_loop(scenario, kp_ksv)
    u = np.ones(NUM_LEGS)
    if experiment.excitation == "common":
        y = simulate_linearised_loops(scenario, experiment_references(signal, None, "common"), h, kp_ksv)
    rows = []
    for j in experiment.actuators:
        if experiment.excitation == "single":
            y = simulate_linearised_loops(scenario, experiment_references(signal, j, "single"), h, kp_ksv)
        result = identify_response(signal, y[:, j - 1], h, n, kp_ksv, experiment.fit, actuator=j,
                                   name=f"linearised loop, actuator {j}")
        w_eq, z_eq = loop_from_nominal(float(mass_eq[j - 1]), float(damping_eq[j - 1]), kp_ksv)
        row = {"actuator": j, "omega_n": result.omega_n, "zeta": result.zeta, "M_n": result.mass,
               "C_n": result.damping, "cross_correlation": result.fit.cross_correlation,
               "equivalent_model": {"omega_n": w_eq, "zeta": z_eq, "M": float(mass_eq[j - 1]),
                                    "C": float(damping_eq[j - 1])}}
        if experiment.excitation == "common":
            m, c, k = (float((A @ u)[j - 1]) for A in (M, C, K))
            row["heave_mode"] = {"omega_n": math.sqrt(k / m), "zeta": c / (2.0 * math.sqrt(k * m)),
                                 "m": m, "c": c, "k": k}
        rows.append(row)
    return rows


def identify_plant(scenario: config.Scenario | None = None, experiment: PlantExperiment | None = None,
                   progress: Optional[Callable[[str], None]] = None,
                   with_implied: bool = True) -> IdentificationReport:
    """Identify the actuators of the Drake plant (paper §2.2, the Table 1 analogue).

    Each actuator is in the proportional loop U_A = K_p (r - x_m) + U_ff
    (K_p = K_p K_sv / K_sv; U_ff the gravity feed-forward of the hold). With
    ``excitation="single"`` one experiment per actuator plays the test signal
    on its reference while the others hold reference 0; with "common" one
    experiment plays it on all six. ``progress`` receives one line per
    experiment. ``with_implied`` adds :func:`implied_loop` (a few seconds).
    """
    scenario = config.load_scenario() if scenario is None else scenario
    experiment = PlantExperiment() if experiment is None else experiment
    validate_experiment(experiment)
    config.validate_scenario(scenario)
    kp_ksv = float(scenario.control.nominal.kp_ksv if experiment.kp_ksv is None else experiment.kp_ksv)
    started = _time.perf_counter()
    pulse = make_tsp(experiment.tsp)
    signal = pulse.repeated(experiment.periods)
    h, n = experiment.tsp.sample_period, experiment.tsp.period_samples
    runs = [None] if experiment.excitation == "common" else list(experiment.actuators)
    responses: dict[int, np.ndarray] = {}
    infos = []
    for j in runs:
        table = experiment_references(signal, j, experiment.excitation)
        y, info = run_plant_experiment(scenario, table, h, kp_ksv, experiment.settle_time)
        infos.append(info)
        if info["max_abs_valve_command"] >= info["valve_limit"]:
            raise IdentificationError(
                f"actuator {j or 'all'}: the valve command reached its limit "
                f"{info['valve_limit']} V; lower tsp.amplitude (the loop must stay linear)")
        for k in (experiment.actuators if j is None else [j]):
            responses[k] = y[:, k - 1]
        if progress is not None:
            which = "all actuators" if j is None else f"actuator {j}"
            progress(f"{which}: simulated {info['simulated_time']:.1f} s in {info['wall_time']:.1f} s "
                     f"(real-time factor {info['real_time_factor']:.2f})")
    labels = tuple(experiment.actuators)
    record = Record(time=np.arange(signal.size) * h,
                    references=np.array([signal for _ in labels]),
                    responses=np.array([responses[j] for j in labels]),
                    actuators=labels, source="plant")
    results = identify_record(record, kp_ksv, n, experiment.fit)
    implied = implied_loop(scenario, experiment, kp_ksv) if with_implied else None
    p = experiment.tsp
    settings = {
        "excitation": experiment.excitation, "periods": experiment.periods,
        "length_exponent": p.length_exponent, "sweep_length": p.stretch, "band_edge": p.band_edge,
        "amplitude": p.amplitude, "taper_fraction": p.taper_fraction, "window": experiment.fit.window,
        "loop": experiment.fit.loop, "settle_time": experiment.settle_time,
        "plant_time_step": scenario.plant.time_step, "spool_constant": scenario.actuator.spool_constant,
        "K_p": kp_ksv / scenario.actuator.spool_constant,
        "simulated_time": sum(i["simulated_time"] for i in infos),
        "simulation_wall_time": sum(i["wall_time"] for i in infos),
        "max_abs_valve_command": max(i["max_abs_valve_command"] for i in infos),
    }
    return IdentificationReport(results=results, kp_ksv=kp_ksv, sample_period=h, period_samples=n,
                                source="plant", settings=settings, record=record, implied=implied,
                                wall_time=_time.perf_counter() - started)


# ---- Drake blocks of the experiment (thin LeafSystems over the P law) ----


def proportional_valve_command(reference, stroke, gain: float, feedforward) -> np.ndarray:
    """U_A = K_p (r - x_m) + U_ff (V): the identification loop of Eq. 8 plus a constant
    gravity feed-forward U_ff = F_static(home) / K_sv that only moves the operating point."""
    return gain * (np.asarray(reference) - np.asarray(stroke)) + np.asarray(feedforward)


class SampledReference(LeafSystem):
    """Test-signal reference, zero-order hold at the sample period.

    Output ``reference`` (6, m): ``table[n]`` on ``[t0 + n h, t0 + (n+1) h)``
    (``t0`` = ``start_time``), 0 before ``t0`` and after the table. The
    sample index is computed from the time (with a 1e-6-sample guard), so
    the plant step that starts at ``t0 + n h`` already sees r[n] (note §10
    step 2: y[n] = x(t0 + n h) is recorded before r[n] acts).
    """

    def __init__(self, table: np.ndarray, sample_period: float, start_time: float):
        super().__init__()
        self._table = np.asarray(table, dtype=float)  # (L, 6)
        if self._table.ndim != 2 or self._table.shape[1] != NUM_LEGS:
            raise IdentificationError(f"SampledReference: table must be (samples, {NUM_LEGS}), "
                                      f"got {self._table.shape}")
        if not np.all(np.isfinite(self._table)):
            raise IdentificationError("SampledReference: the table has non-finite values")
        self._h = float(sample_period)
        self._t0 = float(start_time)
        self.DeclareVectorOutputPort(name="reference", size=NUM_LEGS, calc=self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        n = math.floor((context.get_time() - self._t0) / self._h + 1e-6)
        if 0 <= n < self._table.shape[0]:
            output.SetFromVector(self._table[n])
        else:
            output.SetFromVector(np.zeros(NUM_LEGS))


class PositionLoop(LeafSystem):
    """Proportional position loop per actuator (:func:`proportional_valve_command`).

    Input ``reference`` (6, m); input ``stroke`` (6, m, from mid-stroke).
    Output ``valve_command`` (6, V). Direct feedthrough, evaluated at every
    plant step (like an analog servo amplifier): the closed loop is the
    continuous Eq. 8 and only r is sampled.
    """

    def __init__(self, gain: float, feedforward: np.ndarray):
        super().__init__()
        self._gain = float(gain)
        self._feedforward = np.asarray(feedforward, dtype=float)
        self._reference = self.DeclareVectorInputPort(name="reference", size=NUM_LEGS)
        self._stroke = self.DeclareVectorInputPort(name="stroke", size=NUM_LEGS)
        self.DeclareVectorOutputPort(name="valve_command", size=NUM_LEGS, calc=self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(proportional_valve_command(
            self._reference.Eval(context), self._stroke.Eval(context), self._gain, self._feedforward))


def run_plant_experiment(scenario: config.Scenario, references: np.ndarray, sample_period: float,
                         kp_ksv: float, settle_time: float = 0.0) -> tuple[np.ndarray, dict]:
    """Play ``references`` (L, 6), m, on the P loops of the Drake plant; record the strokes.

    The platform starts at rest at home with the gravity feed-forward
    (``model.static_leg_forces``), holds for ``settle_time`` and then plays the
    references; returns ``(y (L, 6), info)`` with ``y[n] = x(t0 + n h)`` (the
    plant state at the instant r[n] is applied) plus the scenario's LVDT noise
    and quantisation (``scenario.sensors``), and ``info`` with the wall time,
    the real-time factor and the largest |valve command| reached.
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from stewart_fapc import kinematics, model
    from stewart_fapc.hydraulics import HydraulicActuator
    from stewart_fapc.plant import add_leg_sensor, add_stewart_platform, set_platform_pose

    references = np.asarray(references, dtype=float)
    h = _positive(sample_period, "sample_period")
    step = float(scenario.plant.time_step)
    ratio = h / step
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise IdentificationError(f"sample_period: {h} s must be a whole multiple of the plant time "
                                  f"step {step} s")
    settle = round(float(settle_time) / h) * h  # a whole number of samples
    builder = DiagramBuilder()
    platform = add_stewart_platform(builder, scenario)
    sensor = add_leg_sensor(builder, platform)
    spool = float(scenario.actuator.spool_constant)
    feedforward = model.static_leg_forces(kinematics.home_pose(scenario.geometry), scenario) / spool
    source = builder.AddNamedSystem("test_signal", SampledReference(references, h, settle))
    loop = builder.AddNamedSystem("position_loop", PositionLoop(kp_ksv / spool, feedforward))
    actuator = builder.AddNamedSystem("hydraulic_actuator", HydraulicActuator(scenario.actuator))
    builder.Connect(source.GetOutputPort("reference"), loop.GetInputPort("reference"))
    builder.Connect(sensor.GetOutputPort("stroke"), loop.GetInputPort("stroke"))
    builder.Connect(loop.GetOutputPort("valve_command"), actuator.GetInputPort("valve_command"))
    builder.Connect(sensor.GetOutputPort("stroke_rate"), actuator.GetInputPort("stroke_rate"))
    builder.Connect(actuator.GetOutputPort("actuator_force"), platform.actuation_input_port)
    # Logged at every plant step (the state x(t_k) after the step to t_k); the samples at
    # t0 + n h are picked below. (A periodic 10 ms publish can coincide with a plant step
    # within rounding and be dropped, cf. RobotLocomotion/drake#10443.)
    stroke_log = LogVectorOutput(sensor.GetOutputPort("stroke"), builder)
    valve_log = LogVectorOutput(loop.GetOutputPort("valve_command"), builder)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    set_platform_pose(platform, platform.plant.GetMyMutableContextFromRoot(context),
                      kinematics.home_pose(scenario.geometry))
    simulator.Initialize()
    started = _time.perf_counter()
    duration = settle + references.shape[0] * h
    simulator.AdvanceTo(duration)
    wall = _time.perf_counter() - started
    log = stroke_log.FindLog(context)
    times, strokes = log.sample_times(), log.data().T
    n_samples = references.shape[0]
    expected = settle + np.arange(n_samples) * h
    index = np.searchsorted(times, expected - 0.25 * step)
    if index[-1] >= times.size or np.max(np.abs(times[index] - expected)) > 0.25 * step:
        raise RuntimeError("run_plant_experiment: the plant steps do not fall on t0 + n h")
    y = strokes[index].copy()
    bad = np.argwhere(~np.isfinite(y))
    if bad.size:
        n, j = bad[0]
        raise RuntimeError(f"run_plant_experiment: stroke of actuator {j + 1} is {y[n, j]} at "
                           f"t = {expected[n]:.3f} s")
    sensors = scenario.sensors
    if sensors.stroke_noise > 0:
        y = y + sensors.stroke_noise * np.random.default_rng(int(sensors.seed)).standard_normal(y.shape)
    if sensors.stroke_resolution > 0:
        y = sensors.stroke_resolution * np.round(y / sensors.stroke_resolution)
    valve = valve_log.FindLog(context).data()
    info = {"wall_time": wall, "simulated_time": duration, "real_time_factor": duration / wall,
            "max_abs_valve_command": float(np.max(np.abs(valve))),
            "valve_limit": float(scenario.actuator.valve_limit)}
    return y, info


# --------------------------------------------------------------------------
# Report: identification.json, table1.md, figures
# --------------------------------------------------------------------------


@dataclass
class IdentificationReport:
    """Everything one identification produced (the Table 1 analogue and its data)."""

    results: list[ActuatorIdentification]
    kp_ksv: float  # N/m, used in Eq. 10
    sample_period: float  # h, s
    period_samples: int  # N
    source: str  # "plant" or the CSV path
    settings: dict = field(default_factory=dict)
    record: Optional[Record] = None
    # Per identified actuator what the plant's parameters imply (plant runs only), see implied_loop.
    implied: Optional[list[dict]] = None
    wall_time: float = float("nan")  # s

    def to_dict(self) -> dict:
        actuators = []
        implied = {row["actuator"]: row for row in (self.implied or [])}
        for result in self.results:
            entry = result.summary()
            if result.actuator in implied:
                ref = implied[result.actuator]
                entry["implied"] = ref
                entry["omega_n_error"] = result.omega_n / ref["omega_n"] - 1.0
                entry["zeta_error"] = result.zeta / ref["zeta"] - 1.0
            actuators.append(entry)
        settings = {"kp_ksv": self.kp_ksv, "sample_period": self.sample_period,
                    "period_samples": self.period_samples, "source": self.source, **self.settings}
        return {"actuators": actuators, "settings": settings, "wall_time": self.wall_time}

    def table_markdown(self) -> str:
        """Table 1 analogue (Markdown)."""
        implied = {row["actuator"]: row for row in (self.implied or [])}
        head = "| Actuator | ω_n [rad/s] | ζ | Cross-correlation | M_n [kg] | C_n [kg/s] |"
        rule = "|---|---|---|---|---|---|"
        if implied:
            head += " implied ω_n | implied ζ | ω_n error | ζ error |"
            rule += "---|---|---|---|"
        excitation = self.settings.get("excitation")
        lines = [f"Estimation results by the signal compression method (source: {self.source}"
                 + (f", excitation: {excitation}" if excitation else "")
                 + f"; K_p K_sv = {self.kp_ksv:g} N/m, h = {self.sample_period:g} s, "
                 f"N = {self.period_samples} samples per period).", "", head, rule]
        for r in self.results:
            line = (f"| {r.actuator} | {r.omega_n:.3f} | {r.zeta:.3f} | {r.fit.cross_correlation:.4f} | "
                    f"{r.mass:.1f} | {r.damping:.1f} |")
            if r.actuator in implied:
                ref = implied[r.actuator]
                line += (f" {ref['omega_n']:.3f} | {ref['zeta']:.3f} | "
                         f"{100 * (r.omega_n / ref['omega_n'] - 1):+.2f} % | "
                         f"{100 * (r.zeta / ref['zeta'] - 1):+.2f} % |")
            lines.append(line)
        if implied:
            lines += ["", "Implied: the same experiment and fit on the P loops linearised about home "
                          "(hydraulics.linearised_p_loop: joint-space mass matrix, C_A, K_p K_sv I + "
                          "gravity stiffness); see identification.implied_loop."]
        return "\n".join(lines) + "\n"


def _json_safe(value):
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _save_png(figure, path: Path) -> Path:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(figure)
    return config.atomic_write_bytes(path, buffer.getvalue())


def _panels(count: int):
    import matplotlib.pyplot as plt

    cols = 1 if count == 1 else 2
    rows = math.ceil(count / cols)
    figure, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 2.6 * rows), squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[count:]:
        ax.set_visible(False)
    return figure, flat[:count]


def figures(report: IdentificationReport) -> dict:
    """matplotlib Figures like the paper's Figs. 3-6, by name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h, n = report.sample_period, report.period_samples
    first = report.results[0]
    out = {}

    figure, (ax_t, ax_f) = plt.subplots(2, 1, figsize=(7.5, 5.0))
    t = np.arange(n) * h
    ax_t.plot(t, 1e3 * first.reference_period, lw=0.6)
    ax_t.set(xlabel="time [s]", ylabel="reference [mm]", title="Fig. 3 analogue: test signal (one period)")
    spectrum = np.abs(np.fft.rfft(first.reference_period))
    freq = np.fft.rfftfreq(n, h)
    ax_f.plot(freq, 20 * np.log10(np.maximum(spectrum / spectrum.max(), 1e-6)), lw=0.8)
    ax_f.set(xlabel="frequency [Hz]", ylabel="|R| [dB re max]", ylim=(-80, 5),
             title="amplitude spectrum: flat up to the band edge")
    for ax in (ax_t, ax_f):
        ax.grid(alpha=0.3)
    figure.tight_layout()
    out["fig3_test_signal"] = figure

    figure, axes = _panels(len(report.results))
    for ax, r in zip(axes, report.results):
        ax.plot(t, 1e3 * (r.reference_period - r.reference_period.mean()), lw=0.5, label="reference")
        ax.plot(t, 1e3 * (r.response_period - r.response_period.mean()), lw=0.5,
                label=f"response (mean of {r.periods_used} period(s))")
        ax.set(title=f"actuator {r.actuator}", xlabel="time [s]", ylabel="[mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    figure.suptitle("Fig. 4 analogue: output signal (analysed period, mean removed)")
    figure.tight_layout()
    out["fig4_response"] = figure

    figure, axes = _panels(len(report.results))
    for ax, r in zip(axes, report.results):
        c = r.compressed
        lead = min(c.window_samples, n // 4)
        # At most one period of lags: a long window on a short period must not overrun it.
        lags = np.arange(-lead, min(2 * c.window_samples, n - lead))
        raw = np.roll(c.raw, lead)[: lags.size]
        ax.plot(lags * h, raw / h, color="0.6", lw=0.8, label="compressed (nonlinear part at lag < 0)")
        ax.plot(r.fit.lag, r.fit.impulse_response / h, lw=1.2, label="equivalent impulse response")
        ax.plot(r.fit.lag, r.fit.gain * r.fit.model_impulse_response / h, "--", lw=1.0,
                label=f"model ω_n={r.omega_n:.2f}, ζ={r.zeta:.3f} x gain {r.fit.gain:.3g} "
                      f"(ρ={r.fit.cross_correlation:.4f})")
        ax.axvspan(0, c.window_samples * h, color="C2", alpha=0.07)
        ax.set(title=f"actuator {r.actuator}", xlabel="lag [s]", ylabel="g_eq / h [1/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper right")
    figure.suptitle("Fig. 5 analogue: equivalent impulse response (shaded: kept window)")
    figure.tight_layout()
    out["fig5_equivalent_impulse_response"] = figure

    figure, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    for k, r in enumerate(report.results):
        b = r.fit.bode
        colour = f"C{k % 10}"
        ax_m.semilogx(b.frequency, b.magnitude_db(b.measured), ".", ms=2, color=colour, alpha=0.5)
        ax_m.semilogx(b.frequency, b.magnitude_db(r.fit.gain * b.model), "-", lw=1.0, color=colour,
                      label=f"actuator {r.actuator}")
        ax_p.semilogx(b.frequency, b.phase_deg(b.measured), ".", ms=2, color=colour, alpha=0.5)
        ax_p.semilogx(b.frequency, b.phase_deg(b.model), "-", lw=1.0, color=colour)
    ax_m.set(ylabel="gain [dB]",
             title="Fig. 6 analogue: Bode plot (dots: measured, lines: model x fitted gain)")
    ax_p.set(xlabel="ω [rad/s]", ylabel="phase [deg]")
    for ax in (ax_m, ax_p):
        ax.grid(alpha=0.3, which="both")
    ax_m.legend(fontsize=7, ncol=3)
    figure.tight_layout()
    out["fig6_bode"] = figure
    return out


def write_report(report: IdentificationReport, out_dir: str | os.PathLike,
                 with_figures: bool = True) -> dict[str, Path]:
    """Write ``identification.json``, ``table1.md``, ``record.csv`` (plant runs) and the
    figures ``fig3..fig6*.png`` into ``out_dir``, each atomically. Returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    paths["json"] = out / "identification.json"
    config.atomic_write_text(paths["json"], json.dumps(_json_safe(report.to_dict()), indent=2,
                                                       allow_nan=False) + "\n")
    paths["table"] = out / "table1.md"
    config.atomic_write_text(paths["table"], report.table_markdown())
    if report.record is not None and report.source == "plant":
        paths["record"] = write_record_csv(
            out / "record.csv", report.record,
            comment=f"stewart-fapc identify on the simulated plant; K_p K_sv = {report.kp_ksv} N/m; "
                    f"period N = {report.period_samples} samples")
    if with_figures:
        for name, figure in figures(report).items():
            paths[name] = _save_png(figure, out / f"{name}.png")
    return paths


def identify_csv(path: str | os.PathLike, kp_ksv: float, period_samples: int,
                 fit: FitParams | None = None) -> IdentificationReport:
    """The recorded-data path: read, validate, identify every actuator of the file."""
    started = _time.perf_counter()
    kp_ksv = _positive(kp_ksv, "kp_ksv")
    record = read_record_csv(path)
    fit = FitParams() if fit is None else fit
    results = identify_record(record, kp_ksv, period_samples, fit)
    return IdentificationReport(
        results=results, kp_ksv=kp_ksv, sample_period=record.sample_period,
        period_samples=int(period_samples), source=str(path), record=record,
        settings={"window": fit.window, "loop": fit.loop},
        wall_time=_time.perf_counter() - started)


# --------------------------------------------------------------------------
# Closing the loop: identified nominal model in a scenario
# --------------------------------------------------------------------------


def load_identification(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, float]:
    """(M_n (6,), C_n (6,), K_p K_sv) from an ``identification.json`` with all six actuators."""
    path = Path(path)
    where = f"{path}: "
    if not path.is_file():
        raise IdentificationError(f"{where}identification file does not exist")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise IdentificationError(f"{where}not valid JSON: {error}") from None
    if not isinstance(data, dict) or not isinstance(data.get("actuators"), list):
        raise IdentificationError(f"{where}expected an object with a list 'actuators'")
    mass, damping = np.full(NUM_LEGS, np.nan), np.full(NUM_LEGS, np.nan)
    for k, entry in enumerate(data["actuators"]):
        if not isinstance(entry, dict):
            raise IdentificationError(f"{where}actuators[{k}]: expected an object")
        label = entry.get("actuator", k + 1)
        if isinstance(label, bool) or not isinstance(label, int) or not 1 <= label <= NUM_LEGS:
            raise IdentificationError(f"{where}actuators[{k}].actuator: {label!r} is not in 1..{NUM_LEGS}")
        if not np.isnan(mass[label - 1]):
            raise IdentificationError(f"{where}actuators[{k}]: actuator {label} appears twice")
        for name, target, allow_zero in (("M_n", mass, False), ("C_n", damping, True)):
            value = entry.get(name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise IdentificationError(f"{where}actuators[{k}].{name}: expected a finite number, "
                                          f"got {value!r}")
            if value < 0 or (value == 0 and not allow_zero):
                raise IdentificationError(f"{where}actuators[{k}].{name}: must be "
                                          f"{'>= 0' if allow_zero else '> 0'}, got {value}")
            target[label - 1] = value
    missing = [j + 1 for j in range(NUM_LEGS) if np.isnan(mass[j])]
    if missing:
        raise IdentificationError(f"{where}no entry for actuator(s) {missing}; the nominal model "
                                  f"needs all {NUM_LEGS}")
    settings = data.get("settings")
    kp_ksv = settings.get("kp_ksv") if isinstance(settings, dict) else None
    if kp_ksv is not None and not (isinstance(kp_ksv, (int, float)) and not isinstance(kp_ksv, bool)
                                   and math.isfinite(kp_ksv) and kp_ksv > 0):
        raise IdentificationError(f"{where}settings.kp_ksv: expected a number > 0, got {kp_ksv!r}")
    return mass, damping, float(kp_ksv) if kp_ksv is not None else float("nan")


def apply_identified_nominal(scenario: config.Scenario, path: str | os.PathLike) -> config.Scenario:
    """A copy of ``scenario`` whose nominal model (Eq. 7, ``control.nominal``) is the
    identified M_n, C_n of ``path`` (an ``identification.json``); ``nominal_source``
    records the path. The controllers then run with the identified values
    instead of Table 1."""
    mass, damping, kp_ksv = load_identification(path)
    result = copy.deepcopy(scenario)
    result.control.nominal.mass = [float(v) for v in mass]
    result.control.nominal.damping = [float(v) for v in damping]
    if math.isfinite(kp_ksv):
        result.control.nominal.kp_ksv = kp_ksv
    if hasattr(result, "nominal_source"):
        result.nominal_source = str(path)
    return result
