"""The MPC's box programs in whitened variables (mpc._SubProblem, mpc.whitening): the factor by
hand, the same QP (the solution of the programs in z, both solved tightly, on random feasible
problems), and the programs built once and updated give what freshly built ones give."""

import numpy as np
import pytest
from pydrake.solvers import SolverOptions

from stewart_fapc.config import schema
from stewart_fapc.cueing import mpc, mpc_tuning

G = 9.81
V = schema.VestibularParams()
HEAD = [0.0, 0.0, 0.9]


def _tight(dut):
    options = SolverOptions()
    for key, value in {**mpc.OSQP_OPTIONS, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 200000}.items():
        options.SetOption(dut.solver.solver_id(), key, value)
    dut.options = options
    return dut


def _problem(rng, dut, params):
    """A random feasible problem: a state inside the box with tilt rates inside the limit, a
    random sensed reference (as test_mpc's random problems)."""
    box = np.array(params.workspace_box)
    box[3:5] = np.minimum(box[3:5], params.tilt_angle_limit)
    state = np.zeros(dut.model.num_states)
    state[:6] = rng.uniform(-0.8, 0.8, 6) * box
    state[6:12] = rng.uniform(-0.05, 0.05, 6)
    state[9:11] = rng.uniform(-0.8, 0.8, 2) * params.tilt_rate_limit
    state[12:18] = rng.uniform(-0.02, 0.02, 6)
    reference = rng.normal(scale=[2, 2, 1, 0.1, 0.1, 0.1], size=(dut.steps, 6))
    return state, reference


def test_the_whitening_factor_by_hand():
    H = np.array([[4.0, 2.0], [2.0, 3.0]])
    T, Ut = mpc.whitening(H)
    # Reversed order: [[3, 2], [2, 4]] = L L', L = [[sqrt 3, 0], [2 / sqrt 3, sqrt(8 / 3)]];
    # U' = L reversed back, transposed: [[sqrt(8 / 3), 0], [2 / sqrt 3, sqrt 3]].
    np.testing.assert_allclose(Ut, [[np.sqrt(8 / 3), 0.0], [2 / np.sqrt(3), np.sqrt(3)]], rtol=1e-14)
    np.testing.assert_allclose(T.T @ H @ T, np.eye(2), atol=1e-14)
    np.testing.assert_allclose(T @ Ut, np.eye(2), atol=1e-14)
    assert T[0, 1] == 0.0 and Ut[0, 1] == 0.0  # lower triangular, exactly
    assert mpc.whitening(np.array([[1.0, 1.0], [1.0, 1.0]])) == (None, None)  # singular: keep z


def test_whitening_keeps_the_causal_sparsity_of_the_constraints():
    params = schema.MpcParams(horizon=1.0)
    dut = mpc.CueingMpc(params, V, HEAD, G)
    for part in dut._parts:
        A = dut._A[np.ix_(part.rows, part.columns)]
        Aw = part.constraint.evaluator().GetDenseA()
        np.testing.assert_allclose(Aw, A @ part.to_z, atol=1e-12 * np.max(np.abs(Aw)))
        # Row r involves the inputs up to its last nonzero column, and so does its whitened row.
        last = [np.flatnonzero(row)[-1] for row in A != 0]
        for r, k in enumerate(last):
            assert np.all(Aw[r, k + 1:] == 0.0)
        np.testing.assert_array_equal(part.prog.quadratic_costs()[0].evaluator().Q(), np.eye(len(part.columns)))


@pytest.mark.parametrize("params", [schema.MpcParams(horizon=1.0),
                                    mpc_tuning.live_params(schema.MpcParams(horizon=1.0))],
                         ids=["default", "live"])
def test_the_whitened_programs_solve_the_same_qp(params):
    whitened = _tight(mpc.CueingMpc(params, V, HEAD, G))
    plain = _tight(mpc.CueingMpc(params, V, HEAD, G, whiten=False))
    assert all(part.to_z is not None for part in whitened._parts)
    assert all(part.to_z is None for part in plain._parts)
    rng = np.random.default_rng(5)
    for trial in range(6):
        state, reference = _problem(rng, whitened, params)
        assert whitened.solve(state, reference).success and plain.solve(state, reference).success, trial
        np.testing.assert_allclose(whitened.last_z, plain.last_z, atol=1e-5 * np.max(np.abs(plain.last_z)),
                                   err_msg=f"trial {trial}")


def test_the_programs_built_once_give_what_fresh_programs_give():
    params = mpc_tuning.live_params(schema.MpcParams(horizon=1.0))
    reused = mpc.CueingMpc(params, V, HEAD, G)
    rng = np.random.default_rng(9)
    for trial in range(5):
        state, reference = _problem(rng, reused, params)
        guess = reused._guess.copy()
        step = reused.solve(state, reference)  # the programs' costs and bounds updated in place
        fresh = mpc.CueingMpc(params, V, HEAD, G)
        fresh._guess = guess
        again = fresh.solve(state, reference)
        assert step.success and again.success, trial
        # Drake's OsqpSolver sets OSQP up from the program on every Solve: identical results.
        np.testing.assert_array_equal(reused.last_z, fresh.last_z, err_msg=f"trial {trial}")
        np.testing.assert_array_equal(step.input, again.input)
