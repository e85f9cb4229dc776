"""Tune the MPC with preview as the classical washout was tuned (same optimiser, budget, seed,
drives and objective, plus the penalty for using more stroke than the tuned washout), then fit
its workspace box to the tuned washout's stroke use per drive (:mod:`stewart_fapc.cueing.mpc_preview`).
Prints the trial values to ship as ``mpc_preview.PREVIEW`` and writes everything as JSON.

    PYTHONPATH=src .venv/bin/python benchmarks/mpc_preview_tuning.py [--trials 20] [--seed 0]
        [--tuned-json docs/benchmarks/predictive_cueing.json] [--json docs/benchmarks/mpc_preview_tuning.json]
"""

import argparse
import json
import os
import time
from dataclasses import asdict
from pathlib import Path

from stewart_fapc.config import loader, schema
from stewart_fapc.config.schema_cueing import STROKE_CONSTRAINTS
from stewart_fapc.cueing import drives, mpc_preview
from stewart_fapc.files import atomic_write_text, json_safe


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--drives", nargs="+", default=list(drives.DRIVES), choices=drives.DRIVES)
    parser.add_argument("--tuned-json", default="docs/benchmarks/predictive_cueing.json",
                        help="the tuned washout of an earlier benchmarks/predictive_cueing.py run")
    parser.add_argument("--json", default="docs/benchmarks/mpc_preview_tuning.json")
    parser.add_argument("--stroke-constraint", default="box", choices=STROKE_CONSTRAINTS,
                        help="the MPC's workspace constraint while tuning (jacobian: at the default "
                             "stroke_use_limit; no box fit then, benchmarks/mpc_jacobian.py fits it)")
    args = parser.parse_args(argv)
    geometry = loader.load_scenario().geometry
    washout = schema.WashoutParams(**json.loads(Path(args.tuned_json).read_text())["tuned_washout"])
    on = {name: drives.drive(name) for name in args.drives}
    start, load = time.perf_counter(), os.getloadavg()
    limits = mpc_preview.washout_stroke_use(washout, on, geometry)
    print(f"tuned washout's stroke use (open loop): {limits}", flush=True)
    base = schema.MpcParams(stroke_constraint=args.stroke_constraint)
    outcome = mpc_preview.tune(args.trials, on, geometry, limits, args.seed, base=base)
    tuned_wall = time.perf_counter() - start
    print(f"{outcome.trials} trials in {tuned_wall:.0f} s: objective {outcome.value:.3f} "
          f"(defaults: {outcome.default_value:.3f}); values {outcome.values}", flush=True)
    fit = (mpc_preview.box_scales(outcome.values, on, geometry, limits) if args.stroke_constraint == "box"
           else None)
    print(f"box scales: {fit}")
    payload = {**asdict(outcome), "seed": args.seed, "tuning_wall_s": tuned_wall,
               "wall_s": time.perf_counter() - start, "load_average_before": list(load),
               "load_average_after": list(os.getloadavg()), "drives": list(on),
               "washout_stroke_use": limits, "box_fit": fit, "tuned_json": args.tuned_json,
               "stroke_constraint": args.stroke_constraint}
    atomic_write_text(args.json, json.dumps(json_safe(payload), indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
