"""The MPC's workspace constraint through the leg Jacobian (``MpcParams.stroke_constraint``
"jacobian", issue 20: "strokes within limits through the Jacobian, re-linearised as the
pose moves").

At every MPC step, with q0 = home + the model's present pose offset, the strokes of the
planned poses q_k (at the steps of :func:`stewart_fapc.cueing.mpc.constrained_steps`) are
linearised at q0 (paper §2.3, J = dL/dq of :func:`stewart_fapc.platform.kinematics.jacobian`):

    x(q_k) ~ x(q0) + J(q0) (q_k - q0),
    c x_lower <= x(q0) + J(q0) (q_k - q0) <= c x_upper,      c = ``stroke_use_limit``,

with q_k = [Phi x0 + Gamma E z]_pose (:mod:`stewart_fapc.cueing.mpc`). The legs couple all
six DOFs, so the four decoupled programs of the box become one ``MathematicalProgram``
(the same fixed ``QuadraticCost``; the leg rows' coefficients and all bounds updated each
step through ``UpdateCoefficients``; OSQP, warm started). The tilt angle and tilt rate
limits stay as in the box mode; ``workspace_box`` is not applied.

The linearisation error is not bounded a priori: (1 - c) of the stroke is kept as margin
for it, and every plan's poses are checked through the inverse kinematics
(``CoupledStrokeProgram.record``: the largest true stroke use of the planned poses and
the largest |x(q_k) - linearised| seen), so a run reports by how much the margin held.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.solvers import MathematicalProgram

from stewart_fapc.config import schema
from stewart_fapc.cueing import mpc_model
from stewart_fapc.platform import kinematics

TILT = (3, 4)


class CoupledStrokeProgram:
    """The coupled QP of the module docstring for the condensed MPC of
    :class:`stewart_fapc.cueing.mpc.CueingMpc` (its Hessian ``H``, ``GaE`` = Gamma E,
    ``Phi``, the ``constrained`` steps, the model's state size ``n``)."""

    def __init__(self, H, GaE, Phi, constrained, n: int, params: schema.MpcParams,
                 geometry: schema.Geometry):
        if geometry is None:
            raise ValueError("reference.mpc.stroke_constraint: 'jacobian' needs the platform geometry "
                             "(pass geometry to CueingMpc / run_mpc)")
        self.geometry = geometry
        self.home = kinematics.home_pose(geometry)
        c = float(params.stroke_use_limit)
        self.lower, self.upper = c * float(geometry.stroke_lower), c * float(geometry.stroke_upper)
        N = Phi.shape[0] // n
        self.count = len(constrained)
        pick = np.eye(N)[constrained]
        S_pose = np.eye(n)[:6]
        P = np.kron(pick, S_pose)
        self.G_pose = (P @ GaE).reshape(self.count, 6, -1)  # planned pose offsets: F x0 + G z
        self.F_pose = (P @ Phi).reshape(self.count, 6, n)
        tilt_rows = [TILT[0], TILT[1], 6 + TILT[0], 6 + TILT[1]]
        St = np.kron(pick, np.eye(n)[tilt_rows])
        self.A_tilt, self.tilt_x = St @ GaE, St @ Phi
        limit = [params.tilt_angle_limit] * 2 + [params.tilt_rate_limit] * 2
        self.tilt_limit = np.tile(np.asarray(limit, float), self.count)
        nz = GaE.shape[1]
        self.prog = MathematicalProgram()
        self.z = self.prog.NewContinuousVariables(nz, "z")
        self.prog.AddQuadraticCost(H, np.zeros(nz), self.z, is_convex=True)
        self.linear = self.prog.AddLinearCost(np.zeros(nz), 0.0, self.z)
        J0 = kinematics.jacobian(self.home, geometry)
        self.A_legs = np.einsum("ij,kjz->kiz", J0, self.G_pose).reshape(6 * self.count, nz)
        inf = np.full(6 * self.count, np.inf)
        self.legs = self.prog.AddLinearConstraint(self.A_legs, -inf, inf, self.z)
        inf = np.full(len(self.tilt_limit), np.inf)
        self.tilt = self.prog.AddLinearConstraint(self.A_tilt, -inf, inf, self.z)
        self.record = {"planned_stroke_use_max": 0.0, "linearisation_error_max_m": 0.0}

    def update(self, state, g) -> None:
        """Linearise at the present pose of ``state`` and set the costs' and constraints' data
        (``g`` the linear cost's coefficients)."""
        state = np.asarray(state, float)
        offset = state[mpc_model.POSE]
        q0 = self.home + offset
        x0 = kinematics.strokes(q0, self.geometry, check=False)
        J = kinematics.jacobian(q0, self.geometry, check=False)
        self.A_legs = np.einsum("ij,kjz->kiz", J, self.G_pose).reshape(6 * self.count, -1)
        free = self.F_pose @ state - offset  # (count, 6): q_k - q0 without inputs
        constant = (x0[None, :] + free @ J.T).ravel()
        self._linearised = (x0, J, offset)
        self.linear.evaluator().UpdateCoefficients(g)
        self.legs.evaluator().UpdateCoefficients(self.A_legs, self.lower - constant, self.upper - constant)
        tilt = self.tilt_x @ state
        self.tilt.evaluator().set_bounds(-self.tilt_limit - tilt, self.tilt_limit - tilt)

    def solve(self, solver, options, state, g, guess):
        """(z or None on failure, wall time s, CPU time s) of one solve from ``state``."""
        self.update(state, g)
        start, cpu = time.perf_counter(), time.process_time()
        result = solver.Solve(self.prog, guess, options)
        elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
        z = result.GetSolution(self.z) if result.is_success() else None
        if z is not None and np.all(np.isfinite(z)):
            self._check(state, z)
            return z, elapsed, cpu
        return None, elapsed, cpu

    def planned_poses(self, state, z) -> np.ndarray:
        """The planned pose offsets (count, 6) at the constrained steps."""
        return self.F_pose @ np.asarray(state, float) + self.G_pose @ np.asarray(z, float)

    def linearised_strokes(self, state, z) -> np.ndarray:
        """The linearised strokes (count, 6), m, of the plan ``z`` (at the last update's pose)."""
        x0, J, offset = self._linearised
        return x0[None, :] + (self.planned_poses(state, z) - offset) @ J.T

    def _check(self, state, z) -> None:
        poses = self.planned_poses(state, z)
        true = kinematics.strokes(self.home + poses, self.geometry, check=False)
        use = np.where(true >= 0, true / self.geometry.stroke_upper, true / self.geometry.stroke_lower)
        error = np.abs(true - self.linearised_strokes(state, z))
        self.record["planned_stroke_use_max"] = max(self.record["planned_stroke_use_max"], float(np.max(use)))
        self.record["linearisation_error_max_m"] = max(self.record["linearisation_error_max_m"],
                                                       float(np.max(error)))
