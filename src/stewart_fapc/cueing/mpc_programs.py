"""The box programs of the MPC cueing (:class:`stewart_fapc.cueing.mpc.CueingMpc`), one Drake
``MathematicalProgram`` per independent group of inputs (:func:`stewart_fapc.cueing.mpc.coupled_groups`),
posed in whitened variables.

For a group with Hessian H_g (positive definite), linear term g, constraint rows A_g and bounds
[l, u] (the condensed QP min z'H_g z / 2 + g'z, l <= A_g z <= u), let H_g = U U' with U upper
triangular (:func:`whitening`) and w = U' z, T = U'^-1:

    min  w'w / 2 + (T' g)' w   s.t.  l <= (A_g T) w <= u,      z = T w,

the same QP (a bijective linear change of variables: the same optimum and the same constraint
rows and bounds). Its Hessian is the identity, whatever the weights: OSQP's ADMM (Stellato et al.,
Math. Prog. Comp. 2020), whose convergence depends on the problem's conditioning and whose Ruiz
scaling is only diagonal, needs fewer iterations on it than on the dense condensed Hessian
(``benchmarks/mpc_solve_time.py``; ``benchmarks/mpc_whitening.py``: at the same eps its solutions
also lie closer to the optimum).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from pydrake.solvers import MathematicalProgram


class _SubProblem:
    """One independent QP of :func:`coupled_groups`: a Drake ``MathematicalProgram`` with the
    fixed Hessian (a ``QuadraticCost`` built once), a ``LinearCost`` whose coefficients are
    updated at every step and the constraint rows of its variables (bounds updated).

    ``whiten``: the program is posed in the whitened variables w = U' z of the group's Hessian
    H_g = U U' (:func:`whitening`): cost w'w / 2 + (T' g)' w, constraints A_g T w, z = T w,
    T = U'^-1. The same QP (a bijective change of variables: same optimum, same constraint
    rows and bounds, so OSQP's primal residual is in the same units); its Hessian is the
    identity, so OSQP's ADMM needs fewer iterations (module docstring). A group whose Hessian is
    not positive definite keeps z (``to_z`` None)."""

    def __init__(self, H, A, axes, inputs: int, whiten: bool = True):
        self.columns = np.flatnonzero(np.isin(np.arange(H.shape[0]) % inputs, axes))
        touched = np.abs(A[:, self.columns]).sum(axis=1) > 0
        self.rows = np.flatnonzero(touched)
        Hg = H[np.ix_(self.columns, self.columns)]
        Ag = A[np.ix_(self.rows, self.columns)]
        self.to_z = self.to_w = None
        if whiten:
            self.to_z, self.to_w = whitening(Hg)
            if self.to_z is not None:
                Hg, Ag = np.eye(len(self.columns)), Ag @ self.to_z
        self.prog = MathematicalProgram()
        self.z = self.prog.NewContinuousVariables(len(self.columns), "w" if self.to_z is not None else "z")
        self.prog.AddQuadraticCost(Hg, np.zeros(len(self.columns)), self.z, is_convex=True)
        self.linear = self.prog.AddLinearCost(np.zeros(len(self.columns)), 0.0, self.z)
        limit = np.full(len(self.rows), np.inf)
        self.constraint = self.prog.AddLinearConstraint(Ag, -limit, limit, self.z)

    def update(self, g, lower, upper) -> None:
        """Set the step's linear term (``g`` of all the QP's variables) and bounds (all rows)."""
        g = g[self.columns]
        self.linear.evaluator().UpdateCoefficients(g if self.to_z is None else self.to_z.T @ g)
        self.constraint.evaluator().set_bounds(lower[self.rows], upper[self.rows])

    def guess(self, z) -> np.ndarray:
        """The program's initial guess from a guess ``z`` of all the QP's variables."""
        z = z[self.columns]
        return z if self.to_w is None else self.to_w @ z

    def solution(self, result) -> np.ndarray:
        """This group's z from a ``MathematicalProgramResult`` of :attr:`prog` (whose only
        decision variables are :attr:`z`, so ``GetSolution()`` is in their order)."""
        x = result.GetSolution()
        return x if self.to_z is None else self.to_z @ x


def whitening(H) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(T, U') with H = U U', U upper triangular (the Cholesky factor of H in reversed variable
    order), T = U'^-1 lower triangular: T' H T = I. (None, None) if H is not positive definite.
    Lower triangular T keeps the condensed constraints' causal sparsity (a constraint at step k
    involves the inputs up to k): A T is zero where A is, to the right of each row's last input."""
    J = np.arange(len(H))[::-1]
    try:
        L = np.linalg.cholesky(H[np.ix_(J, J)])
    except np.linalg.LinAlgError:
        return None, None
    Ut = L[np.ix_(J, J)].T  # U' (lower triangular)
    T = scipy.linalg.solve_triangular(Ut, np.eye(len(H)), lower=True)
    return T, Ut
