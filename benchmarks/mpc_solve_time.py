"""Solve time per MPC step of the predictive cueing (issue 20's target: p99 <= 5 ms).

Runs the MPC (preview with the default weights; preview with the tuned weights,
:data:`stewart_fapc.cueing.mpc_preview.PREVIEW`, and the drive's box factor from
``--box-fit-json``; no preview with the tuned live parameters,
:data:`stewart_fapc.cueing.mpc_tuning.LIVE`) on each drive and reports, per MPC step, median and
p99 of:
- ``solve``: the wall time of the ``OsqpSolver.Solve`` calls of the step (one per
  independent QP, :func:`stewart_fapc.cueing.mpc.coupled_groups`; what the MPC records);
- ``cpu``: the same calls' thread CPU time (``time.thread_time``): what the solve costs
  when the machine is not shared (wall time minus the time the thread waited for a core);
- ``osqp``: OSQP's own setup + solve + polish time from the solver details. Drake's
  ``OsqpSolver`` runs ``osqp_setup`` (scaling and the KKT factorisation) and
  ``osqp_cleanup`` on every ``Solve``: ``osqp_setup_ms`` is that part;
- ``step``: the whole :meth:`CueingMpc.solve` (the linear term and bounds of the step
  included), wall time; ``step_cpu``: its thread CPU time;
- ``iterations``: OSQP's ADMM iterations summed over the step's programs (deterministic: the
  same on a loaded and a quiet machine, so what explains a p99 measured under load).
The load average before and after each row is recorded (the machine's load is not controlled).

    PYTHONPATH=src .venv/bin/python benchmarks/mpc_solve_time.py [--drives braking ...]
        [--modes ...] [--no-whiten] [--json docs/benchmarks/mpc_solve_time.json]
"""

import argparse
import json
import os
import time

import numpy as np

from stewart_fapc.config import schema
from stewart_fapc.cueing import drives, mpc, mpc_preview, mpc_tuning
from stewart_fapc.files import atomic_write_text


class Recording:
    """OsqpSolver that records every call: wall, thread CPU, OSQP setup and total, s."""

    def __init__(self):
        self.inner = mpc.OsqpSolver()
        self.calls = []

    def solver_id(self):
        return self.inner.solver_id()

    def Solve(self, prog, guess, options):
        wall, cpu = time.perf_counter(), time.thread_time()
        result = self.inner.Solve(prog, guess, options)
        wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
        d = result.get_solver_details()
        self.calls.append((wall, cpu, d.setup_time, d.setup_time + d.solve_time + d.polish_time, d.iter))
        return result


def _stats(name, values_ms) -> dict:
    v = np.asarray(values_ms, float)
    return {f"{name}_median_ms": float(np.median(v)), f"{name}_p99_ms": float(np.percentile(v, 99)),
            f"{name}_max_ms": float(np.max(v))}


MODES = ("no preview (tuned)", "preview", "preview (tuned)")
# Diagnostic modes (``--modes``, not run by default): which of the no-preview row's two
# differences from "preview" (the prediction, the LIVE weights) costs the iterations.
DIAGNOSTIC_MODES = ("no preview (default weights, LIVE decay)", "preview (LIVE weights)")


def mode_params(mode: str, box_scale: float = 1.0) -> schema.MpcParams:
    """The MPC parameters of ``mode`` (:data:`MODES`, :data:`DIAGNOSTIC_MODES`)."""
    if mode == "no preview (tuned)":
        return mpc_tuning.live_params()
    if mode == "preview":
        return schema.MpcParams()
    if mode == "preview (tuned)":
        return mpc_preview.preview_params(mpc_preview.PREVIEW, box_scale)
    if mode == "no preview (default weights, LIVE decay)":
        return schema.MpcParams(preview=False, prediction_decay=mpc_tuning.live_params().prediction_decay)
    if mode == "preview (LIVE weights)":
        p = mpc_tuning.live_params()
        p.preview = True
        return p
    raise ValueError(f"mode: unknown {mode!r}")


def measure(drive: str, mode: str, box_scale: float = 1.0, whiten: bool = True) -> dict:
    """One drive, one mode (:data:`MODES`): the per-step figures (module docstring);
    ``whiten`` False: the programs in the unwhitened variables (to compare)."""
    load_before = os.getloadavg()[0]
    vehicle = drives.drive(drive)
    reference = schema.WashoutReference(vehicle=drives.drive_source(drive), cueing="mpc")
    # The comparison's rows "MPC (no preview)", "MPC (preview)" and "MPC (preview, tuned)".
    reference.mpc = mode_params(mode, box_scale)
    preview = bool(reference.mpc.preview)
    dut = mpc.CueingMpc(reference.mpc, reference.vestibular, reference.head_position, 9.81,
                        **({} if whiten else {"whiten": False}))
    dut.solver = Recording()
    per_step, solve = [], dut.solve

    def timed(state, ref):
        first, start, cpu = len(dut.solver.calls), time.perf_counter(), time.thread_time()
        out = solve(state, ref)
        step, cpu = time.perf_counter() - start, time.thread_time() - cpu
        per_step.append(np.concatenate([np.sum(dut.solver.calls[first:], axis=0), [step, cpu]]))
        return out

    dut.solve = timed
    start = time.perf_counter()
    response = mpc.run_mpc(reference, vehicle, vehicle.end_time, dut)
    wall = time.perf_counter() - start
    per_step = np.array(per_step)
    ms = 1e3 * per_step
    row = {"drive": drive, "mode": mode, "preview": preview, "box_scale": box_scale, "steps": response.steps,
           "failures": response.failures,
           "qp_groups": [list(g) for g in dut.groups], "run_wall_s": wall, "whiten": whiten,
           "load_1min_before": load_before, "load_1min_after": os.getloadavg()[0]}
    for k, name in ((0, "solve"), (1, "cpu"), (2, "osqp_setup"), (3, "osqp"), (5, "step"), (6, "step_cpu")):
        row.update(_stats(name, ms[:, k]))
    iterations = per_step[:, 4]
    row.update(iterations_median=float(np.median(iterations)), iterations_p99=float(np.percentile(iterations, 99)),
               iterations_max=int(np.max(iterations)))
    return row


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", nargs="+", default=list(drives.DRIVES), choices=drives.DRIVES)
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES + DIAGNOSTIC_MODES)
    parser.add_argument("--no-whiten", action="store_true",
                        help="the box programs in the unwhitened variables (mpc.CueingMpc whiten=False)")
    parser.add_argument("--json", default="docs/benchmarks/mpc_solve_time.json")
    parser.add_argument("--box-fit-json", default="docs/benchmarks/predictive_cueing.json",
                        help="a predictive_cueing.py JSON whose preview_box_fit gives the tuned preview's "
                             "box factor per drive (1 where it has none)")
    args = parser.parse_args(argv)
    fit = {}
    if os.path.exists(args.box_fit_json):
        with open(args.box_fit_json) as stream:
            fit = json.load(stream).get("preview_box_fit", {})
    load_before = os.getloadavg()
    out = []
    for drive in args.drives:
        for mode in args.modes:
            row = measure(drive, mode, float(fit.get(drive, {}).get("box_scale", 1.0)), not args.no_whiten)
            out.append(row)
            print(f"{drive:18s} {mode:18s} steps {row['steps']:5d} failures {row['failures']} "
                  f"solve median {row['solve_median_ms']:.2f} p99 {row['solve_p99_ms']:.2f} ms; "
                  f"cpu median {row['cpu_median_ms']:.2f} p99 {row['cpu_p99_ms']:.2f} ms; "
                  f"osqp setup median {row['osqp_setup_median_ms']:.2f} ms, osqp total median "
                  f"{row['osqp_median_ms']:.2f} ms; step p99 {row['step_p99_ms']:.2f} ms (cpu "
                  f"{row['step_cpu_p99_ms']:.2f}); iterations median {row['iterations_median']:.0f} p99 "
                  f"{row['iterations_p99']:.0f}; load {row['load_1min_before']:.2f}", flush=True)
    payload = {"load_average_before": list(load_before), "load_average_after": list(os.getloadavg()),
               "cores": os.cpu_count(), "osqp_options": mpc.OSQP_OPTIONS, "rows": out}
    print(f"load average (1, 5, 15 min) before {np.round(load_before, 2).tolist()}, after "
          f"{np.round(payload['load_average_after'], 2).tolist()} on {os.cpu_count()} cores")
    atomic_write_text(args.json, json.dumps(payload, indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
