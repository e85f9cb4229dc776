"""Why the MPC misses issue 20's targets on some cells: one factor changed at a time, open loop.

Runs the tuned classical washout (from ``--tuned-json``) and the MPC (preview with the default
weights; no preview with :data:`stewart_fapc.cueing.mpc_tuning.LIVE`) open loop
(:func:`stewart_fapc.cueing.evaluation.open_loop`: what the driver would sense if the platform
followed the poses exactly) on ``--drives``, then the MPC with one factor changed:

- the angular-rate weights scaled (the trade between the specific force and the canal's sensing
  of the tilt-coordination rate): the front of (f, omega) changes against the washout;
- the tilt angle limit (4.5, 6 deg) and the tilt rate limit (2 deg/s instead of 3);
- the horizon (5 s instead of 3);
- the workspace: the yaw box x 3 and the translational box x 2 (diagnostic only: these boxes
  are NOT inside the strokes, the MPC runs without its box check here);
- no preview against preview (the prediction).

Compare the closed loop's figures (docs/predictive_cueing.md) with the open loop's "MPC" rows to
see the model mismatch. Writes the figures as JSON.

    PYTHONPATH=src .venv/bin/python benchmarks/mpc_diagnosis.py [--drives braking city-stop-and-go]
        [--tuned-json docs/benchmarks/predictive_cueing.json] [--json docs/benchmarks/mpc_diagnosis.json]
"""

import argparse
import copy
import json
import math
import os
from pathlib import Path

from stewart_fapc.config import loader, schema
from stewart_fapc.cueing import drives, evaluation, mpc, mpc_tuning, washout_tuning
from stewart_fapc.files import atomic_write_text, json_safe

BOX = schema.MpcParams().workspace_box
CASES = {
    "preview": (True, {}),
    **{f"preview, omega weight x{s}": (True, {"angular_rate_weight": [float(s)] * 3})
       for s in (10, 30, 50, 70, 100, 300)},
    "preview, tilt angle <= 4.5 deg": (True, {"tilt_angle_limit": math.radians(4.5)}),
    "preview, tilt angle <= 6 deg": (True, {"tilt_angle_limit": math.radians(6.0)}),
    "preview, tilt rate <= 2 deg/s": (True, {"tilt_rate_limit": math.radians(2.0)}),
    "preview, horizon 5 s": (True, {"horizon": 5.0}),
    "preview, omega weight x50, horizon 5 s": (True, {"angular_rate_weight": [50.0] * 3, "horizon": 5.0}),
    "preview, yaw box x3 (not inside the strokes)": (True, {"workspace_box": BOX[:5] + [3 * BOX[5]]}),
    "preview, translational box x2 (not inside the strokes)": (True, {"workspace_box": [2 * b for b in BOX[:3]] + BOX[3:]}),
    "no preview (LIVE)": (False, {}),
    **{f"no preview (LIVE), omega weight x{s}": (False, {"angular_rate_weight": "x%g" % s}) for s in (3, 10)},
    "no preview (LIVE), horizon 5 s": (False, {"horizon": 5.0}),
}


def summary(metrics) -> dict:
    f, w = metrics["specific_force_m_s2"], metrics["angular_rate_deg_s"]
    return {"f": f["rms_error_total"], "omega": w["rms_error_total"], "omega_axes": w["rms_error"],
            "objective": metrics["objective"], "stroke_use": metrics["stroke_use"], "box_use": metrics["box_use"]}


def run_case(drive, preview, changes, geometry) -> dict:
    vehicle = drives.drive(drive)
    reference = schema.WashoutReference(vehicle=drives.drive_source(drive), cueing="mpc")
    reference.mpc = schema.MpcParams() if preview else mpc_tuning.live_params()
    for key, value in changes.items():
        if isinstance(value, str):  # "x3": a factor on the row's own weights
            value = [float(value[1:]) * w for w in getattr(reference.mpc, key)]
        setattr(reference.mpc, key, copy.deepcopy(value))
    response = mpc.run_mpc(reference, vehicle, vehicle.end_time + 0.05)  # no box check (module docstring)
    return summary(evaluation.open_loop(reference, vehicle, vehicle.end_time, geometry, response))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drives", nargs="+", default=["braking", "city-stop-and-go"], choices=drives.DRIVES)
    parser.add_argument("--tuned-json", default="docs/benchmarks/predictive_cueing.json")
    parser.add_argument("--json", default="docs/benchmarks/mpc_diagnosis.json")
    args = parser.parse_args(argv)
    geometry = loader.load_scenario().geometry
    washout = washout_tuning.with_mpc_limits(schema.WashoutReference())
    washout.washout = schema.WashoutParams(**json.loads(Path(args.tuned_json).read_text())["tuned_washout"])
    washout.washout.period = 0.01  # the tuning's search period (a coarser ZOH of the same filters)
    out = {"load_average_before": list(os.getloadavg()), "rows": []}
    for drive in args.drives:
        vehicle = drives.drive(drive)
        base = summary(evaluation.open_loop(washout, vehicle, vehicle.end_time, geometry))
        out["rows"].append({"drive": drive, "case": "classical (tuned)", **base})
        print(f"{drive:18s} {'classical (tuned)':55s} f {base['f']:.3f} omega {base['omega']:.3f} "
              f"stroke {base['stroke_use']:.3f}", flush=True)
        for name, (preview, changes) in CASES.items():
            s = run_case(drive, preview, changes, geometry)
            s["f_change"], s["omega_change"] = s["f"] / base["f"] - 1, s["omega"] / base["omega"] - 1
            out["rows"].append({"drive": drive, "case": name, **s})
            print(f"{drive:18s} {name:55s} f {s['f']:.3f} ({100 * s['f_change']:+.1f} %) omega "
                  f"{s['omega']:.3f} ({100 * s['omega_change']:+.1f} %; x/y/z "
                  + " / ".join(f"{v:.2f}" for v in s["omega_axes"].values())
                  + f") stroke {s['stroke_use']:.3f}", flush=True)
    out["load_average_after"] = list(os.getloadavg())
    atomic_write_text(args.json, json.dumps(json_safe(out), indent=1))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
