"""Model-predictive motion cueing: a linear MPC on the vestibular model (Drake + OSQP).

At every MPC step (``MpcParams.period``, 20 Hz by default) over N = horizon / period steps:

    min  sum_k |W_y (y_k - r_k)|^2 + |W_q q_k|^2 + |W_v q'_k|^2 + |W_a q''_k|^2 + |W_u u_k|^2
         + w_T (|q_N|^2 + |q'_N|^2 + |q''_N|^2)            (terminal return to neutral)

(u the pose jerks, :mod:`stewart_fapc.cueing.mpc_model`)
    s.t. x_{k+1} = A x_k + B u_k  (:func:`stewart_fapc.cueing.mpc_model.platform_model`),
         at the steps of :func:`constrained_steps`:
         |q_k,i| <= box_i (the workspace box, inside the strokes: ``mpc_model.check_box``),
         |alpha_k|, |beta_k| <= tilt angle limit, |alpha'_k|, |beta'_k| <= tilt rate limit,

y the platform's sensed [f, omega], r the vehicle's sensed cues over the horizon (preview:
from the recorded drive; no preview: the vehicle's present f, omega held, or decaying to
rest with ``MpcParams.prediction_decay``, :func:`held_prediction`), W_y = weight /
threshold (Reid & Nahon 1985 thresholds). The Hessian is fixed: the QP (condensed on the
inputs, move-blocked: the first ``SINGLE_STEPS`` inputs free, then blocks of
``BLOCK_LENGTH``) is built once. It is block diagonal: with the head above the {P} origin
and diagonal weights, {surge, pitch}, {sway, roll}, {heave} and {yaw} are independent
(:func:`coupled_groups` finds the groups from the Hessian's and the constraints' sparsity),
so it is split into one Drake ``MathematicalProgram`` per group, each with its fixed
``QuadraticCost`` (built once) and a ``LinearCost``; each step updates only the linear
costs' coefficients and the constraints' bounds and solves each program with
``OsqpSolver``, warm started (primal) from the previous plan shifted by one step.
Drake's ``OsqpSolver`` runs ``osqp_setup`` (scaling, KKT factorisation) again on every
``Solve``, so the smaller programs also make that setup cheaper
(``benchmarks/mpc_solve_time.py`` measures both). Each program is posed in the whitened
variables w = U' z of its Hessian H_g = U U' (:mod:`stewart_fapc.cueing.mpc_programs`: the same
QP, z = U'^-1 w): OSQP's ADMM needs fewer iterations on its identity Hessian than on the dense
condensed one, and at the same eps its solutions lie closer to the optimum
(docs/predictive_cueing.md, "Solve time"). The constraints are hard (the QP is
feasible from any state inside the box with rates inside the limit: all-zero inputs hold a
state at rest). With ``MpcParams.stroke_constraint`` "jacobian" the box rows are replaced by
the six strokes through the leg Jacobian at the present pose, re-linearised every step, which
couple all axes into one program (:mod:`stewart_fapc.cueing.mpc_strokes`). A failed solve
(not "solution found", or a non-finite plan) applies :func:`fallback_input` (hold, then a
critically damped return to neutral), counted.

Reference: Drop, Olivari et al., and Khusro et al. (Vehicles 2020) formulate MPC cueing this
way (vestibular model in the prediction model; tilt coordination through gravity).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import OsqpSolver, SolverOptions

from stewart_fapc.config import schema
from stewart_fapc.config.schema_cueing import STROKE_CONSTRAINTS
from stewart_fapc.cueing import mpc_model, mpc_strokes
from stewart_fapc.cueing.mpc_programs import _SubProblem, whitening  # noqa: F401 (mpc.whitening)
from stewart_fapc.cueing.vehicle import VehicleMotion

SINGLE_STEPS = 10  # first inputs each free; the rest held over blocks ...
BLOCK_LENGTH = 5  # ... of this many steps (move blocking: fewer QP variables)
# OSQP settings (measured on braking: eps 1e-6 with polishing took ~10x longer per step;
# checking termination every 5 iterations instead of 25 cut the median iterations 50 -> 30
# on the slalom).
# The jerk weight (MpcParams.input_weight, 1) keeps the loose tolerance from making the
# applied jerk chatter from step to step (at 0.01 it rang the closed loop on a slalom).
OSQP_OPTIONS = {"eps_abs": 1e-3, "eps_rel": 1e-3, "max_iter": 4000, "polishing": 0,
                "check_termination": 5, "adaptive_rho_interval": 25, "warm_starting": 1,
                "verbose": 0}
TILT = (3, 4)  # roll, pitch in the pose


def blocking(steps: int) -> np.ndarray:
    """E (steps, blocks): u_k = z_block(k) (move blocking, module docstring)."""
    owner = [min(k, SINGLE_STEPS) + max(0, k - SINGLE_STEPS) // BLOCK_LENGTH for k in range(steps)]
    E = np.zeros((steps, owner[-1] + 1))
    E[np.arange(steps), owner] = 1.0
    return E


def constrained_steps(steps: int) -> np.ndarray:
    """Indices k (state x_{k+1}) where the constraints apply: each of the first SINGLE_STEPS
    steps, then the end of each block (fewer QP rows; the pose is quadratic inside a block
    and the box keeps a margin to the strokes)."""
    E = blocking(steps)
    ends = [int(np.flatnonzero(E[:, b])[-1]) for b in range(E.shape[1])]
    return np.unique(np.concatenate([np.arange(min(SINGLE_STEPS, steps)), ends]))


def fallback_input(state, params: schema.MpcParams) -> np.ndarray:
    """Pose jerks of the safe reference: u = -(w^3 q + 3 w^2 q' + 3 w q'') (a triple pole at
    -w, w = ``fallback_frequency``: critically damped, it first stops the motion, then returns
    to neutral), limited so that the tilt rates after the step stay within the tilt rate limit
    where one step's jerk can do it."""
    q, v, a = (np.asarray(state[part], float) for part in (mpc_model.POSE, mpc_model.RATE,
                                                          mpc_model.ACCELERATION))
    w = float(params.fallback_frequency)
    u = -(w**3 * q + 3 * w**2 * v + 3 * w * a)
    h, limit = float(params.period), float(params.tilt_rate_limit)
    for i in TILT:
        free = v[i] + a[i] * h  # the rate after the step without jerk; the jerk adds u h^2 / 2
        u[i] = np.clip(u[i], (-limit - free) / (h * h / 2), (limit - free) / (h * h / 2))
    return u


@dataclass
class MpcStep:
    """One solve: the first input (pose accelerations, (6,)), whether OSQP succeeded, s."""

    input: np.ndarray
    success: bool
    solve_time: float
    cpu_time: float = math.nan  # the process's CPU time in the solver calls, s


class CueingMpc:
    """The QP of the module docstring, built once; :meth:`solve` per step.

    ``params`` (schema.MpcParams), ``vestibular`` (schema.VestibularParams), ``head_position``
    (3, m, in {P}), ``gravity`` (m/s^2), ``geometry`` (schema.Geometry: needed by
    ``params.stroke_constraint`` "jacobian", :mod:`stewart_fapc.cueing.mpc_strokes`),
    ``whiten`` (the box programs in whitened variables, ``mpc_programs._SubProblem``; False: in z, as
    before the change, kept to compare).
    """

    def __init__(self, params: schema.MpcParams, vestibular: schema.VestibularParams,
                 head_position, gravity: float, geometry: schema.Geometry | None = None,
                 whiten: bool = True):
        if params.stroke_constraint not in STROKE_CONSTRAINTS:
            raise ValueError(f"reference.mpc.stroke_constraint: unknown value {params.stroke_constraint!r}; "
                             f"choose one of {list(STROKE_CONSTRAINTS)}")
        self.params = params
        h = float(params.period)
        self.steps = N = int(round(float(params.horizon) / h))
        self.model = mpc_model.platform_model(vestibular, head_position, gravity, h)
        self.vehicle = mpc_model.vehicle_model(vestibular, h)
        n, m = self.model.num_states, 6
        Phi, Gamma, Psi, Theta = mpc_model.lifted(self.model, N)
        self.vehicle_lifted = mpc_model.lifted(self.vehicle, N)
        E = np.kron(blocking(N), np.eye(m))
        f_thr = np.asarray(vestibular.specific_force_threshold, float)
        w_thr = np.asarray(vestibular.angular_rate_threshold, float)
        w_y = np.concatenate([np.asarray(params.specific_force_weight, float) / f_thr**2,
                              np.asarray(params.angular_rate_weight, float) / w_thr**2])
        Wy = np.tile(w_y, N)
        w_x = np.zeros(n)
        w_x[mpc_model.POSE], w_x[mpc_model.RATE] = params.pose_weight, params.rate_weight
        w_x[mpc_model.ACCELERATION] = params.acceleration_weight
        Wx = np.tile(w_x, N)
        Wx[-n:-n + 18] += float(params.terminal_weight)
        Wu = np.tile(np.asarray(params.input_weight, float), N)
        # J = (Psi x0 + Theta U - R)' Wy (..) + (Phi x0 + Gamma U)' Wx (..) + U' Wu U, U = E z.
        ThE, GaE = Theta @ E, Gamma @ E
        H = ThE.T @ (Wy[:, None] * ThE) + GaE.T @ (Wx[:, None] * GaE) + E.T @ (Wu[:, None] * E)
        self.H = 2.0 * (H + H.T) / 2.0
        self._g_x = 2.0 * (ThE.T @ (Wy[:, None] * Psi) + GaE.T @ (Wx[:, None] * Phi))
        self._g_r = -2.0 * ThE.T * Wy[None, :]
        # Constraints on q (6) and the tilt rates (2) at x1..xN: S X in [lo, hi].
        rows = list(range(6)) + [6 + i for i in TILT]
        S = np.zeros((len(rows), n))
        S[np.arange(len(rows)), rows] = 1.0
        box = np.array(params.workspace_box, float)
        box[list(TILT)] = np.minimum(box[list(TILT)], params.tilt_angle_limit)
        limit = np.concatenate([box, [params.tilt_rate_limit] * 2])
        self.constrained = constrained_steps(N)
        SN = np.kron(np.eye(N)[self.constrained], S)
        self._con_x = SN @ Phi
        self._limit = np.tile(limit, len(self.constrained))
        self.E = E
        owner = blocking(N).argmax(axis=1)  # the block of each step (blocks are contiguous)
        self._owner, self._starts = owner, np.flatnonzero(np.diff(owner, prepend=-1))
        self._counts = np.diff(np.append(self._starts, N))[:, None]
        self._A = SN @ GaE
        self.groups = coupled_groups(self.H, self._A, m)
        self.solver = OsqpSolver()
        self.options = SolverOptions()
        for key, value in OSQP_OPTIONS.items():
            self.options.SetOption(self.solver.solver_id(), key, value)
        self.coupled = None
        if params.stroke_constraint == "jacobian":  # one coupled program (mpc_strokes)
            self.coupled = mpc_strokes.CoupledStrokeProgram(self.H, GaE, Phi, self.constrained, n,
                                                            params, geometry)
            self.groups = [tuple(range(m))]
        self._parts = ([] if self.coupled else
                       [_SubProblem(self.H, self._A, axes, m, whiten) for axes in self.groups])
        self._guess = np.zeros(E.shape[1])

    def vehicle_reference(self, vehicle_state, vehicle_inputs) -> np.ndarray:
        """The vehicle's sensed cues (N, 6) over the horizon from its vestibular state and its
        inputs [f - g e_z, omega] (N, 6) at the steps."""
        _, _, Psi, Theta = self.vehicle_lifted
        return (Psi @ vehicle_state + Theta @ np.asarray(vehicle_inputs, float).ravel()).reshape(-1, 6)

    def solve(self, state, reference) -> MpcStep:
        """Solve from the model state (n,) for the sensed reference (N, 6); the first input.
        ``solve_time``: the wall time of the solver calls (one per group), s."""
        state = np.asarray(state, float)
        g = self._g_x @ state + self._g_r @ np.asarray(reference, float).ravel()
        offset = self._con_x @ state
        lower, upper = -self._limit - offset, self._limit - offset
        z = np.zeros_like(self._guess)
        elapsed = cpu = 0.0
        if self.coupled is not None:
            z, elapsed, cpu = self.coupled.solve(self.solver, self.options, state, g, self._guess)
            if z is None:
                self._guess = np.zeros_like(self._guess)
                return MpcStep(fallback_input(state, self.params), False, elapsed, cpu)
        for part in self._parts:
            part.update(g, lower, upper)
            guess = part.guess(self._guess)
            start, cpu_start = time.perf_counter(), time.process_time()
            result = self.solver.Solve(part.prog, guess, self.options)
            elapsed += time.perf_counter() - start
            cpu += time.process_time() - cpu_start
            z_part = part.solution(result) if result.is_success() else None
            if z_part is None or not np.all(np.isfinite(z_part)):
                self._guess = np.zeros_like(self._guess)
                return MpcStep(fallback_input(state, self.params), False, elapsed, cpu)
            z[part.columns] = z_part
        # Warm start: the plan shifted by one step (blocks keep their values).
        plan = z.reshape(-1, 6)[self._owner]  # E z
        shifted = np.vstack([plan[1:], plan[-1:]])
        # The least-squares z of the shifted plan: each block's mean (E's pseudo-inverse).
        self._guess = (np.add.reduceat(shifted, self._starts, axis=0) / self._counts).ravel()
        self.last_plan, self.last_z = plan, z
        return MpcStep(plan[0].copy(), True, elapsed, cpu)


def coupled_groups(H, A, inputs: int) -> list[tuple[int, ...]]:
    """The input axes (0..inputs-1) in groups that the QP couples: axes i and j are in one
    group when an entry of the Hessian ``H`` or a constraint row of ``A`` links a variable of
    i to one of j (variables ordered [z_0 (inputs), z_1 (inputs), ...]). With the head above
    the {P} origin and diagonal weights these are {surge, pitch}, {sway, roll}, {heave},
    {yaw}: the QP is block diagonal and splits into independent QPs."""
    axis = np.arange(H.shape[0]) % inputs
    link = np.zeros((inputs, inputs), bool)
    scale = max(float(np.max(np.abs(H))), 1e-300)
    rows, cols = np.nonzero(np.abs(H) > 1e-12 * scale)
    link[axis[rows], axis[cols]] = True
    for row in np.abs(A) > 0:
        used = np.unique(axis[row])
        link[np.ix_(used, used)] = True
    groups, seen = [], set()
    for start in range(inputs):
        if start in seen:
            continue
        group, frontier = {start}, [start]
        while frontier:
            i = frontier.pop()
            for j in np.flatnonzero(link[i]):
                if j not in group:
                    group.add(int(j))
                    frontier.append(int(j))
        seen |= group
        groups.append(tuple(sorted(group)))
    return groups


@dataclass
class MpcResponse:
    """The MPC cueing on a vehicle motion: the pose reference at ``output_period`` and the
    solver's record (``solve_times`` s per step, ``failures`` counted, ``steps``; ``inputs``
    the pose jerks applied, m/s^3 and rad/s^3)."""

    times: np.ndarray  # (M,) s
    pose_offset: np.ndarray  # (M, 6) m, rad
    solve_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    failures: int = 0
    steps: int = 0
    step_times: np.ndarray = field(default_factory=lambda: np.zeros(0))  # MPC step times, s
    inputs: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # pose jerks
    cpu_times: np.ndarray = field(default_factory=lambda: np.zeros(0))  # CPU s per step
    strokes: dict | None = None  # stroke_constraint "jacobian": mpc_strokes' record

    def stats(self) -> dict:
        """Solve-time and failure figures (JSON-safe)."""
        ms = 1e3 * np.asarray(self.solve_times)
        out = {"steps": int(self.steps), "failures": int(self.failures),
               "solve_time_median_ms": float(np.median(ms)) if ms.size else math.nan,
               "solve_time_p99_ms": float(np.percentile(ms, 99)) if ms.size else math.nan,
               "solve_time_max_ms": float(np.max(ms)) if ms.size else math.nan}
        cpu = 1e3 * np.asarray(self.cpu_times)
        if cpu.size:
            out.update(cpu_time_median_ms=float(np.median(cpu)), cpu_time_p99_ms=float(np.percentile(cpu, 99)))
        if self.strokes is not None:
            out.update(self.strokes)
        return out


def _vehicle_inputs(vehicle: VehicleMotion, times, gravity: float) -> np.ndarray:
    f, w = vehicle.sample(times)
    return np.hstack([f - np.array([0.0, 0.0, gravity]), w])


def held_prediction(now, steps: int, period: float, decay: float) -> np.ndarray:
    """The no-preview prediction (steps, 6) of the vehicle's inputs [f - g e_z, omega] from the
    present sample ``now`` (6,): held (``decay`` 0) or u_k = now exp(-k period / decay), a
    return to rest with time constant ``decay`` s (the driver's accelerations are transient)."""
    k = np.arange(int(steps))
    factor = np.ones(len(k)) if decay <= 0 else np.exp(-k * float(period) / float(decay))
    return factor[:, None] * np.asarray(now, float)[None, :]


def run_mpc(reference: schema.WashoutReference, vehicle: VehicleMotion, duration: float,
            mpc: CueingMpc | None = None, geometry: schema.Geometry | None = None) -> MpcResponse:
    """The receding-horizon MPC on ``vehicle`` from rest at home over ``duration`` s.

    The model state advances by the model itself (the cueing runs open loop with respect to
    the plant, as a washout does). Between MPC steps the pose jerks are held, so the pose is
    the model's exact piecewise cubic (C2), sampled at ``output_period``.
    """
    p = reference.mpc
    g = float(reference.washout.gravity)
    mpc = mpc or CueingMpc(p, reference.vestibular, reference.head_position, g, geometry)
    h, N = float(p.period), mpc.steps
    count = int(math.ceil(float(duration) / h - 1e-9)) + 1
    state = np.zeros(mpc.model.num_states)
    vstate = np.zeros(mpc.vehicle.num_states)
    inputs, solve_times, failures = np.zeros((count, 6)), np.zeros(count), 0
    cpu_times = np.zeros(count)
    for k in range(count):
        t = k * h
        now = _vehicle_inputs(vehicle, [t], g)[0]
        future = (_vehicle_inputs(vehicle, t + h * np.arange(N), g) if p.preview
                  else held_prediction(now, N, h, float(p.prediction_decay)))
        step = mpc.solve(state, mpc.vehicle_reference(vstate, future))
        inputs[k], solve_times[k], cpu_times[k] = step.input, step.solve_time, step.cpu_time
        failures += not step.success
        state = mpc.model.A @ state + mpc.model.B @ step.input
        vstate = mpc.vehicle.A @ vstate + mpc.vehicle.B @ now
    times, poses = pose_samples(inputs, h, float(p.output_period))
    record = dict(mpc.coupled.record) if mpc.coupled is not None else None
    return MpcResponse(times, poses, solve_times, failures, count, h * np.arange(count), inputs,
                       cpu_times, record)


def pose_samples(inputs, period: float, output_period: float):
    """(times (M,), pose offsets (M, 6)) of the triple integrator from rest under the pose
    jerks ``inputs`` (K, 6) held over each ``period``:
    q = q_k + v_k s + a_k s^2 / 2 + j_k s^3 / 6."""
    inputs = np.asarray(inputs, float)
    K, h = len(inputs), float(period)
    q, v, a = np.zeros((K + 1, 6)), np.zeros((K + 1, 6)), np.zeros((K + 1, 6))
    for k in range(K):
        j = inputs[k]
        q[k + 1] = q[k] + v[k] * h + a[k] * h**2 / 2 + j * h**3 / 6
        v[k + 1] = v[k] + a[k] * h + j * h**2 / 2
        a[k + 1] = a[k] + j * h
    times = np.arange(0.0, K * h + 0.5 * output_period, output_period)
    k = np.minimum((times / h + 1e-9).astype(int), K - 1)
    s = (times - k * h)[:, None]
    return times, q[k] + v[k] * s + a[k] * s**2 / 2 + inputs[k] * s**3 / 6
