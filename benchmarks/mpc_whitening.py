"""How close the MPC's OSQP solutions lie to the QP's optimum, in z and in whitened variables.

The box programs of :class:`stewart_fapc.cueing.mpc.CueingMpc` are posed in whitened variables
(``mpc._SubProblem``: the same QP, its Hessian the identity). At OSQP's shipped tolerance
(``mpc.OSQP_OPTIONS``, eps 1e-3) the two formulations stop at different points near the optimum;
this script measures which is closer. On each drive and mode it records the problems (state,
sensed reference, warm start) of a run in z (``whiten=False``), then solves every recorded
problem from the same warm start (a) in z and (b) whitened at the shipped settings, and (c) in z
tightly (eps 1e-8, the reference optimum), and reports per step:

- ``input_error``: max |u0 - u0*| of the applied first input (pose jerks, m/s^3 and rad/s^3),
  and the same relative to the run's largest |u0*| (-);
- ``cost_gap``: J - J* of the QP's cost (its terms that depend on z; negative where the
  solution violates a constraint by up to the tolerance);
- ``violation``: the largest constraint violation relative to its limit (-);
- ``iterations``: OSQP's ADMM iterations, summed over the step's programs.
Deterministic (no timing): the machine's load does not matter.

    PYTHONPATH=src .venv/bin/python benchmarks/mpc_whitening.py [--drives braking slalom]
        [--json docs/benchmarks/mpc_whitening.json]
"""

import argparse
import json

import numpy as np
from pydrake.solvers import SolverOptions

from stewart_fapc.config import schema
from stewart_fapc.cueing import drives, mpc, mpc_tuning
from stewart_fapc.files import atomic_write_text

MODES = {"no preview (tuned)": mpc_tuning.live_params, "preview": schema.MpcParams}
TIGHT = {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 400000}


class Counting:
    """OsqpSolver that adds up the ADMM iterations of its calls."""

    def __init__(self):
        self.inner, self.iterations = mpc.OsqpSolver(), 0

    def solver_id(self):
        return self.inner.solver_id()

    def Solve(self, prog, guess, options):
        result = self.inner.Solve(prog, guess, options)
        self.iterations += result.get_solver_details().iter
        return result


def _mpc(params, whiten, options=None):
    reference = schema.WashoutReference(cueing="mpc", mpc=params)
    dut = mpc.CueingMpc(params, reference.vestibular, reference.head_position, 9.81, whiten=whiten)
    dut.solver = Counting()
    if options:
        dut.options = SolverOptions()
        for key, value in {**mpc.OSQP_OPTIONS, **options}.items():
            dut.options.SetOption(dut.solver.solver_id(), key, value)
    return dut


def record(drive: str, params) -> list:
    """The (state, sensed reference, warm start) of every step of a run in z."""
    vehicle = drives.drive(drive)
    reference = schema.WashoutReference(vehicle=drives.drive_source(drive), cueing="mpc", mpc=params)
    dut = _mpc(params, whiten=False)
    problems, solve = [], dut.solve

    def recording(state, ref):
        problems.append((np.array(state, float), np.array(ref, float), dut._guess.copy()))
        return solve(state, ref)

    dut.solve = recording
    mpc.run_mpc(reference, vehicle, vehicle.end_time, dut)
    return problems


def _solve(dut, state, ref, guess):
    dut._guess, before = guess.copy(), dut.solver.iterations
    step = dut.solve(state, ref)
    return step, dut.last_z if step.success else None, dut.solver.iterations - before


def compare(drive: str, mode: str) -> dict:
    """The figures of the module docstring for one drive and mode (JSON-safe)."""
    params = MODES[mode]()
    problems = record(drive, params)
    duts = {"z": _mpc(params, False), "whitened": _mpc(params, True)}
    tight = _mpc(params, False, TIGHT)
    per = {name: [] for name in duts}
    skipped, scale = 0, 0.0
    for state, ref, guess in problems:
        best, z_best, _ = _solve(tight, state, ref, guess)
        if not best.success:
            skipped += 1
            continue
        scale = max(scale, float(np.max(np.abs(best.input))))
        g = tight._g_x @ state + tight._g_r @ ref.ravel()
        cost = lambda z: 0.5 * z @ tight.H @ z + g @ z  # noqa: E731
        offset = tight._con_x @ state
        for name, dut in duts.items():
            step, z, iterations = _solve(dut, state, ref, guess)
            if not step.success:
                per[name].append((np.nan, np.nan, np.nan, iterations))
                continue
            violation = max(0.0, float(np.max(np.abs(tight._A @ z + offset) / tight._limit - 1.0)))
            per[name].append((float(np.max(np.abs(step.input - best.input))), cost(z) - cost(z_best),
                              violation, iterations))
    row = {"drive": drive, "mode": mode, "problems": len(problems), "tight_failed": skipped,
           "input_scale": scale}
    for name, values in per.items():
        v = np.array(values, float)
        failed = int(np.sum(~np.isfinite(v[:, 0])))
        v = v[np.isfinite(v[:, 0])]
        row[name] = {"failures": failed,
                     "input_error_median": float(np.median(v[:, 0])), "input_error_p99": float(np.percentile(v[:, 0], 99)),
                     "input_error_max": float(np.max(v[:, 0])),
                     "input_error_max_relative": float(np.max(v[:, 0]) / scale),
                     "cost_gap_median": float(np.median(v[:, 1])), "cost_gap_p99": float(np.percentile(v[:, 1], 99)),
                     "violation_max": float(np.max(v[:, 2])),
                     "iterations_median": float(np.median(v[:, 3])), "iterations_p99": float(np.percentile(v[:, 3], 99))}
    return row


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", nargs="+", default=["braking", "lane-change", "slalom"], choices=drives.DRIVES)
    parser.add_argument("--json", default="docs/benchmarks/mpc_whitening.json")
    args = parser.parse_args(argv)
    rows = []
    for drive in args.drives:
        for mode in MODES:
            row = compare(drive, mode)
            rows.append(row)
            for name in ("z", "whitened"):
                r = row[name]
                print(f"{drive:12s} {mode:19s} {name:8s} |u0 - u0*| median {r['input_error_median']:.3g} p99 "
                      f"{r['input_error_p99']:.3g} max {r['input_error_max']:.3g} ({100 * r['input_error_max_relative']:.1f} % "
                      f"of {row['input_scale']:.3g}); J - J* median {r['cost_gap_median']:.3g} p99 {r['cost_gap_p99']:.3g}; "
                      f"violation {100 * r['violation_max']:.2f} % of the limit; iterations median "
                      f"{r['iterations_median']:.0f} p99 {r['iterations_p99']:.0f}; failures {r['failures']} "
                      f"(tight failed on {row['tight_failed']} of {row['problems']})", flush=True)
    payload = {"osqp_options": mpc.OSQP_OPTIONS, "tight": TIGHT, "rows": rows}
    atomic_write_text(args.json, json.dumps(payload, indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
