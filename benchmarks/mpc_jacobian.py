"""The preview MPC's workspace constraint: the box against the strokes through the Jacobian
(``MpcParams.stroke_constraint``, issue 20), through the closed loop.

Both rows use the shipped preview weights (:data:`stewart_fapc.cueing.mpc_preview.PREVIEW`, not
re-tuned) and the same rule for the workspace, fitted per drive to the tuned washout's open-loop
stroke use (the limit; the tuned washout from ``--tuned-json``):

- box: :func:`stewart_fapc.cueing.mpc_preview.fit_box_scale` (the largest box factor whose poses
  use no more stroke than the limit);
- jacobian: the largest factor c in [0, 1] (bisection, same tolerance) on
  ``stroke_use_limit`` = c x the limit whose poses use no more stroke than the limit (the
  linearisation error is what c < 1 absorbs).

``--jacobian-weights``: the jacobian row's weights from a ``benchmarks/mpc_preview_tuning.py
--stroke-constraint jacobian`` JSON (tuned with the same budget) instead of PREVIEW.

Then each row runs through the closed loop on ``--engine`` (:func:`comparison.run_row`); the
tuned washout's closed-loop row is read from ``--tuned-json`` (deterministic, same code). Prints
and writes JSON (solve wall and CPU times per MPC step, the load average; the machine is shared).

    PYTHONPATH=src .venv/bin/python benchmarks/mpc_jacobian.py [--drives ...]
        [--tuned-json docs/benchmarks/predictive_cueing.json] [--json docs/benchmarks/mpc_jacobian.json]
"""

import argparse
import copy
import json
import os
import platform
import time
from pathlib import Path

from stewart_fapc.config import loader, schema
from stewart_fapc.cueing import algorithms, comparison, drives, mpc_preview
from stewart_fapc.cueing.workspace import pose_stroke_use
from stewart_fapc.files import atomic_write_text, json_safe

ROW = "MPC (preview, tuned)"


def open_loop(params, vehicle, geometry):
    reference = schema.WashoutReference(cueing="mpc", mpc=params)
    response = algorithms.cueing_response(reference, vehicle, vehicle.end_time, geometry)
    return pose_stroke_use(response.pose_offset, geometry), response.stats()


def fit_stroke_limit(params, vehicle, geometry, limit, tolerance=0.01):
    """(c, stroke use, stats): the largest c (to ``tolerance``) with stroke_use_limit = c limit
    whose open-loop poses use at most ``limit`` of the stroke (0 if none tried fits)."""

    def use(c):
        p = copy.deepcopy(params)
        p.stroke_use_limit = c * limit
        return open_loop(p, vehicle, geometry)

    full, stats = use(1.0)
    if full <= limit:
        return 1.0, full, stats
    low, low_use, low_stats, high = 0.0, 0.0, None, 1.0
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        used, stats = use(middle)
        if used <= limit:
            low, low_use, low_stats = middle, used, stats
        else:
            high = middle
    return low, low_use, low_stats


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", nargs="+", default=list(drives.DRIVES), choices=drives.DRIVES)
    parser.add_argument("--engine", default="mujoco", choices=schema.ENGINES)
    parser.add_argument("--tuned-json", default="docs/benchmarks/predictive_cueing.json")
    parser.add_argument("--json", default="docs/benchmarks/mpc_jacobian.json")
    parser.add_argument("--jacobian-weights", default=None,
                        help="a mpc_preview_tuning.py JSON: its trial values for the jacobian row")
    args = parser.parse_args(argv)
    geometry = loader.load_scenario().geometry
    earlier = json.loads(Path(args.tuned_json).read_text())
    tuned = schema.WashoutParams(**earlier["tuned_washout"])
    on = {name: drives.drive(name) for name in args.drives}
    limits = mpc_preview.washout_stroke_use(tuned, on, geometry)
    out = {"machine": platform.node(), "engine": args.engine, "weights": mpc_preview.PREVIEW,
           "load_average_before": list(os.getloadavg()), "fits": {}, "rows": []}
    base = mpc_preview.preview_params(mpc_preview.PREVIEW)
    jac_values = (json.loads(Path(args.jacobian_weights).read_text())["values"] if args.jacobian_weights
                  else mpc_preview.PREVIEW)
    out["jacobian_weights"] = jac_values
    for drive, vehicle in on.items():
        washout_row = next(r for r in earlier["rows"] if r["drive"] == drive and r["row"] == "classical (tuned)")
        out["rows"].append(washout_row)
        t0 = time.perf_counter()
        box_scale, box_use = mpc_preview.fit_box_scale(base, vehicle, geometry, limits[drive])
        jac = mpc_preview.preview_params(jac_values)
        jac.stroke_constraint = "jacobian"
        c, jac_use, jac_stats = fit_stroke_limit(jac, vehicle, geometry, limits[drive])
        jac.stroke_use_limit = c * limits[drive]
        out["fits"][drive] = {"stroke_limit": limits[drive], "box_scale": box_scale, "box_stroke_use": box_use,
                              "jacobian_factor": c, "jacobian_stroke_use_limit": jac.stroke_use_limit,
                              "jacobian_stroke_use": jac_use, "jacobian_open_loop_stats": jac_stats,
                              "fit_wall_s": time.perf_counter() - t0}
        print(f"{drive}: fits {out['fits'][drive]}", flush=True)
        for name, params in (("box", mpc_preview.preview_params(mpc_preview.PREVIEW, box_scale)), ("jacobian", jac)):
            t0, load = time.perf_counter(), os.getloadavg()
            figures = comparison.run_row(ROW, drive, tuned, engine=args.engine, preview_mpc=params)
            figures.update(row=f"{ROW}, {name}", stroke_constraint=name, wall_s=time.perf_counter() - t0,
                           load_average=list(load))
            out["rows"].append(figures)
            print(f"{drive:18s} {name:9s} f {figures['sensed_rms_specific_force_total_m_s2']:.3f} "
                  f"w {figures['sensed_rms_angular_rate_total_deg_s']:.3f} false {figures['false_cue_time_s']:.2f} "
                  f"stroke {figures['stroke_use']:.3f} (washout {washout_row['stroke_use']:.3f}) mpc {figures['mpc']}",
                  flush=True)
    out["load_average_after"] = list(os.getloadavg())
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.json, json.dumps(json_safe(out), indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
