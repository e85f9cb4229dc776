"""The closed loop's answer to a fast return to neutral (the live watchdog's wash-out, offline).

Each run: ``simulate`` on a pose table of :mod:`stewart_fapc.loop.fast_return` (a slow rise
over 1.5 s to a held pose, from t = 2.5 s a quintic back to neutral over ``--return-time``,
6 s in all) as a ``CsvPoseReference``, with a scheme (the scenario ``robust``: ARC + the
feedforward, the predictor and the payload estimate; ``robust`` without the estimate's
acceleration normalisation, as shipped before it; the ``default`` scenario's FAPC+RPC with
the presets ``default`` and ``tuned``; and, as ablations, FAPC+RPC ``default`` with the
inverse-dynamics feedforward). Per run: the largest |e| before the return and in windows
after it, the time after the return's start until |e| stays within 5 mm and 1 mm, the
largest observer estimate error |x^1 - x_m| (FAPC+RPC) and the payload estimate's range
(robust). Wall times are of a shared, loaded machine.

    PYTHONPATH=src python benchmarks/fast_return.py [--case surge-pitch ...] [--scheme NAME ...]
        [--return-time 0.39 --return-time 0.6] [--engine mujoco] [--point NAME ...] [--json FILE]

``--point``: the robustness study's point (payload, nominal scale, delay, servo valve, valve
limit) applied to the scheme's scenario; the centre by default.
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from stewart_fapc.config import schema
from stewart_fapc.config.loader import load_scenario
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.files import atomic_write_text, json_safe
from stewart_fapc.loop import fast_return
from stewart_fapc.loop.simulation import simulate
from stewart_fapc.studies.sweeps.spec import apply_point

CASES = {"surge-pitch": fast_return.FAST_RETURN_POSE,  # 0.15 m surge, 0.2 rad pitch
         "heave": (0.0, 0.0, 0.15, 0.0, 0.0, 0.0), "yaw": (0.0, 0.0, 0.0, 0.0, 0.0, 0.3)}
# name -> (scenario, controller, compensator, preset or None, control options)
SCHEMES = {
    "robust": ("robust", None, None, None, {}),
    "robust, estimate not normalised": ("robust", None, None, None,
                                        {"payload_estimate.acceleration_scale": None}),
    "robust, no payload estimate": ("robust", None, None, None,
                                    {"payload_estimate.method": "none"}),
    "default": ("default", None, None, None, {}),
    "default + feedforward": ("default", None, None, None,
                              {"feedforward": "inverse-dynamics"}),
    "tuned": ("default", "observer-smc", "fapc+rpc", "tuned", {}),
}
WINDOWS = ((0.0, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.5))  # s after the return's start
# The robustness study's points off the centre (studies.sweeps.spec.apply_point), --point.
POINTS = {"centre": {}, "payload 0 kg": {"payload": 0.0}, "payload 1000 kg": {"payload": 1000.0},
          "nominal x 0.5": {"nominal_scale": 0.5}, "nominal x 1.5": {"nominal_scale": 1.5},
          "extra delay 1 tick": {"extra_delay_ticks": 1}, "servo valve": {"servo_valve": 1},
          "valve limit 5 V": {"actuator.valve_limit": 5.0}}


def _set(control, path, value):
    *parents, last = path.split(".")
    for part in parents:
        control = getattr(control, part)
    setattr(control, last, value)


def _settle_time(t, e, start, limit):
    """Seconds after ``start`` from which max_leg |e| stays <= limit (None: never)."""
    after = t >= start
    outside = np.flatnonzero(after & (e > limit))
    if len(outside) == 0:
        return 0.0
    last = outside[-1]
    return None if last == len(t) - 1 else float(t[last + 1] - start)


def run(scheme: str, case: str, return_time: float, engine: str, folder: Path,
        point: str = "centre") -> dict:
    name, controller, compensator, preset, options = SCHEMES[scheme]
    path = folder / f"{case}-{return_time:g}.csv"
    if not path.exists():
        fast_return.write_fast_return_csv(path, pose=CASES[case], return_time=return_time)
    scenario = load_scenario(name)
    if preset is not None:
        scenario = variant_scenario(scenario, controller, compensator, preset)
    scenario.plant.engine = engine
    scenario.reference = schema.CsvPoseReference(path=str(path), hold_last=True)
    scenario = apply_point(scenario, POINTS[point])
    for key, value in options.items():
        _set(scenario.control, key, value)
    start = time.perf_counter()
    result = simulate(scenario, duration=fast_return.DURATION, stop_on_divergence=True)
    t = result.times("tracking_error")
    e = 1e3 * np.abs(np.asarray(result["tracking_error"])).max(axis=1)
    t0 = fast_return.RETURN_START
    row = {"scheme": scheme, "case": case, "return_time_s": return_time, "engine": engine,
           "point": point,
           "status": result.status,
           **{k: result.metrics[k] for k in ("max_peak_error_mm", "mean_settled_rms_error_mm",
                                             "mean_chattering_N")},
           "before_return_mm": float(e[t < t0].max()),
           "after_return_mm": {f"{a}-{b} s": float(e[(t >= t0 + a) & (t < t0 + b)].max())
                               for a, b in WINDOWS if np.any((t >= t0 + a) & (t < t0 + b))},
           "within_5mm_after_s": _settle_time(t, e, t0, 5.0),
           "within_1mm_after_s": _settle_time(t, e, t0, 1.0),
           "wall_s": time.perf_counter() - start}
    if "stroke_estimate_error" in result.signals:
        x1 = 1e3 * np.abs(np.asarray(result["stroke_estimate_error"])).max(axis=1)
        row["observer_error_mm"] = {"before": float(x1[t < t0].max()),
                                    "after": float(x1[t >= t0].max())}
    if "payload_estimate" in result.signals:
        m = np.asarray(result["payload_estimate"])[:, 0]
        row["payload_estimate_kg"] = {"min": float(m.min()), "max": float(m.max()),
                                      "final": float(m[-1])}
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", action="append", choices=sorted(CASES))
    parser.add_argument("--scheme", action="append", choices=list(SCHEMES))
    parser.add_argument("--return-time", type=float, action="append")
    parser.add_argument("--engine", action="append", choices=["mujoco", "drake"])
    parser.add_argument("--point", action="append", choices=list(POINTS))
    parser.add_argument("--json", help="write the rows here")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for engine in args.engine or ["mujoco"]:
            for case in args.case or list(CASES):
                for return_time in args.return_time or [fast_return.RETURN_TIME]:
                    for point in args.point or ["centre"]:
                        for scheme in args.scheme or list(SCHEMES):
                            row = run(scheme, case, return_time, engine, Path(folder), point)
                            rows.append(row)
                            print(json.dumps(json_safe(row)), flush=True)
                            if args.json:
                                atomic_write_text(args.json, json.dumps(
                                    json_safe({"rows": rows}), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
