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
- ``iterations``: OSQP's ADMM iterations, summed over the step's programs (deterministic);
- ``step_cpu`` / ``step_wall``: the thread CPU and wall time of the whole ``CueingMpc.solve`` of
  each (a) and (b), ms, solved one after the other on the same problem (the order alternating
  from problem to problem), so both meet the same load: a comparison on a shared machine,
  not the absolute figure (``benchmarks/mpc_solve_time.py``).

    PYTHONPATH=src .venv/bin/python benchmarks/mpc_whitening.py [--drives braking slalom]
        [--previous-live] [--json docs/benchmarks/mpc_whitening.json]
"""

import argparse
import json
import os
import time

import numpy as np
from pydrake.solvers import SolverOptions

from stewart_fapc.config import schema
from stewart_fapc.cueing import drives, mpc, mpc_tuning
from stewart_fapc.files import atomic_write_text

MODES = {"no preview (tuned)": mpc_tuning.live_params, "preview": schema.MpcParams}
# mpc_tuning.LIVE before its re-tuning with the whitened programs (``--previous-live``: the
# values docs/benchmarks/mpc_whitening.json was measured with).
PREVIOUS_LIVE = {"decay": 1.1152507577023845, "pose": 0.6079855077837337, "rate": 0.20474629751235282,
                 "terminal": 21.036546041166286, "omega": 2.2247845043026246}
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
    dut.solver, dut.timings = Counting(), []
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
    wall, cpu = time.perf_counter(), time.thread_time()
    step = dut.solve(state, ref)
    wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
    dut.timings.append((1e3 * cpu, 1e3 * wall))
    return step, dut.last_z if step.success else None, dut.solver.iterations - before


def compare(drive: str, mode: str) -> dict:
    """The figures of the module docstring for one drive and mode (JSON-safe)."""
    params = MODES[mode]()
    problems = record(drive, params)
    duts = {"z": _mpc(params, False), "whitened": _mpc(params, True)}
    tight = _mpc(params, False, TIGHT)
    per = {name: [] for name in duts}
    skipped, scale = 0, 0.0
    for k, (state, ref, guess) in enumerate(problems):
        best, z_best, _ = _solve(tight, state, ref, guess)
        if not best.success:
            skipped += 1
            continue
        scale = max(scale, float(np.max(np.abs(best.input))))
        g = tight._g_x @ state + tight._g_r @ ref.ravel()
        cost = lambda z: 0.5 * z @ tight.H @ z + g @ z  # noqa: E731
        offset = tight._con_x @ state
        for name in (list(duts) if k % 2 else list(duts)[::-1]):
            dut = duts[name]
            step, z, iterations = _solve(dut, state, ref, guess)
            if not step.success:
                per[name].append((np.nan, np.nan, np.nan, iterations))
                continue
            violation = max(0.0, float(np.max(np.abs(tight._A @ z + offset) / tight._limit - 1.0)))
            per[name].append((float(np.max(np.abs(step.input - best.input))), cost(z) - cost(z_best),
                              violation, iterations))
    row = {"drive": drive, "mode": mode, "problems": len(problems), "tight_failed": skipped,
           "input_scale": scale, "load_1min": os.getloadavg()[0]}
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
        times = np.array(duts[name].timings)
        for j, kind in enumerate(("step_cpu", "step_wall")):
            row[name].update({f"{kind}_median_ms": float(np.median(times[:, j])),
                              f"{kind}_p99_ms": float(np.percentile(times[:, j], 99))})
    return row


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", nargs="+", default=["braking", "lane-change", "slalom"], choices=drives.DRIVES)
    parser.add_argument("--previous-live", action="store_true",
                        help="the no-preview mode with PREVIOUS_LIVE instead of mpc_tuning.LIVE")
    parser.add_argument("--json", default="docs/benchmarks/mpc_whitening.json")
    args = parser.parse_args(argv)
    if args.previous_live:
        MODES["no preview (tuned)"] = lambda: mpc_tuning.LiveTuning(dict(PREVIOUS_LIVE), 0.0, 0.0, 0).params()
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
                      f"{r['iterations_median']:.0f} p99 {r['iterations_p99']:.0f}; step cpu median "
                      f"{r['step_cpu_median_ms']:.2f} p99 {r['step_cpu_p99_ms']:.2f} ms, wall median "
                      f"{r['step_wall_median_ms']:.2f} p99 {r['step_wall_p99_ms']:.2f} ms; failures {r['failures']} "
                      f"(tight failed on {row['tight_failed']} of {row['problems']}; load {row['load_1min']:.2f})",
                      flush=True)
    payload = {"osqp_options": mpc.OSQP_OPTIONS, "tight": TIGHT, "cores": os.cpu_count(),
               "live": PREVIOUS_LIVE if args.previous_live else mpc_tuning.LIVE, "rows": rows}
    atomic_write_text(args.json, json.dumps(payload, indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
