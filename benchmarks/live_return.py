"""Lost telemetry, unpaced: how soon after the last packet the strokes are at neutral.

The live diagram (``stewart_fapc.live.diagram.build_live_loop``, UDP over loopback, the
simulated plant in process) stepped tick by tick without pacing, so the figures do not
depend on the machine's load: a soft start of 1 s, then the benchmark's drive
(``live_pacing._drive``: braking, lane-change, slalom) one packet per tick, stopped after
each of ``--stops`` s, then ``--after`` s of silence (the watchdog's return to neutral,
then the park 2 s after the last packet). Per stop, from the tick that read the last
packet:

* ``command_s``: the commanded strokes x_d within ``--tolerance`` (5 mm) of the home
  stroke, and staying so for 0.1 s (10 ticks), before the park;
* ``strokes_s``: the same for the true strokes (``live_pacing.py``'s lost_telemetry
  criterion);
* ``error_mm``: the largest |x - x_d| of any leg from the last packet to the park;
  ``error_before_mm`` the largest during the drive.

Configurations (``--configs``, comma-separated, each ``PRESET[+ff][@CONTROLLER][:limiter]``):
the preset; ``+ff`` sets ``control.feedforward: inverse-dynamics``; ``@arc`` another
controller (the baselines with compensator none; ``robust@arc`` is the scenario
``robust``'s controller and preset); ``:limiter`` feeds the
feedforward the limiter's backward-difference rate and acceleration instead of the
supervisor's analytic ones. Each for every ``--return-times``.

    PYTHONPATH=src nice -n 10 .venv/bin/python benchmarks/live_return.py \\
        --configs tuned,tuned+ff,robust --return-times 0.39,0.6 --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

H = 0.01
HOLD = 10  # ticks the condition must hold (0.1 s)


def scenario_of(config: str, engine: str):
    """The washout-braking scenario with the configuration's preset and feedforward."""
    from stewart_fapc.config import loader
    from stewart_fapc.config.variants import variant_scenario

    name, _, controller = config.split(":")[0].partition("@")
    preset, _, extra = name.partition("+")
    scenario = loader.load_scenario("washout-braking")
    scenario.plant.engine = engine
    compensator = "none" if controller in ("adrc", "arc") else scenario.compensator
    scenario = variant_scenario(scenario, controller or scenario.controller, compensator, preset)
    if extra == "ff":
        scenario.control.feedforward = "inverse-dynamics"
    elif extra:
        raise SystemExit(f"--configs: unknown suffix {extra!r} in {config!r} (only +ff)")
    return scenario


def first_holding(mask, t, t_last):
    """Seconds from t_last to the first tick from which ``mask`` holds for HOLD ticks."""
    for i in np.flatnonzero(mask):
        if np.all(mask[i:i + HOLD]) and i + HOLD <= len(mask):
            return round(float(t[i] - t_last), 3)
    return None


def run_stop(config: str, stop: float, return_time: float, engine: str, after: float,
             tolerance: float) -> dict:
    """One run: the drive stopped after ``stop`` s; the figures of the module docstring."""
    from pydrake.systems.analysis import Simulator

    from live_pacing import _drive
    from stewart_fapc.control.blocks.timing import DEFAULT_LEAD
    from stewart_fapc.live import packets
    from stewart_fapc.live.diagram import build_live_loop
    from stewart_fapc.live.endpoints import UdpEndpoint
    from stewart_fapc.live.replay import telemetry_samples
    from stewart_fapc.live.supervisor_law import PARKED, PARKING, SupervisorParams

    scenario = scenario_of(config, engine)
    derivatives = "limiter" if config.endswith(":limiter") else "analytic"
    sequence, times, values = telemetry_samples(_drive(stop), 1.0 / H, stop)
    receiver = UdpEndpoint()
    sender = UdpEndpoint(peer=receiver.address)
    soft = 1.0
    try:
        loop = build_live_loop(scenario, receiver, supervisor=SupervisorParams(
            period=H, soft_start_time=soft, return_time=return_time),
            feedforward_derivatives=derivatives)
        simulator = Simulator(loop.diagram)
        context = simulator.get_mutable_context()
        loop.diagram.GetInputPort("run_request").FixValue(context, [1.0])
        loop.set_initial_state(context)
        simulator.Initialize()
        start = int(round(soft / H)) + 1
        ticks = start + len(times) + int(round(after / H))
        wall = time.perf_counter()
        for k in range(1, ticks + 1):
            j = k - start
            if 0 <= j < len(times):
                sender.send(packets.encode(packets.TELEMETRY, int(sequence[j]), float(times[j]),
                                           values[j]))
                if not receiver.wait(1.0):
                    raise RuntimeError(f"packet {j} did not arrive")
            simulator.AdvanceTo(k * H - DEFAULT_LEAD / 8)
        simulator.AdvanceTo(ticks * H + DEFAULT_LEAD)
        wall = time.perf_counter() - wall
        logs = {name: np.asarray(loop.loggers[name].FindLog(context).data()).T
                for name in ("true_stroke", "desired_stroke", "supervisor_mode",
                             "telemetry_sequence")}
        t = np.asarray(loop.loggers["true_stroke"].FindLog(context).sample_times())
    finally:
        receiver.close()
        sender.close()
    x, xd = logs["true_stroke"], logs["desired_stroke"]
    mode = logs["supervisor_mode"][:, 0]
    seq = logs["telemetry_sequence"][:, 0]
    last = int(np.max(seq))
    t_last = float(t[int(np.argmax(seq == last))])  # the tick that read the last packet
    after_mask = t >= t_last
    running = (mode != PARKED) & (mode != PARKING)
    error = np.abs(x - xd)
    window = after_mask & running
    drive = (t >= soft + 0.5) & (t < t_last)
    return {"config": config, "stop_s": stop, "return_time_s": return_time,
            "command_s": first_holding(window & np.all(np.abs(xd) < tolerance, axis=1), t, t_last),
            "strokes_s": first_holding(window & np.all(np.abs(x) < tolerance, axis=1), t, t_last),
            "error_mm": round(float(np.max(error[window])) * 1e3, 2),
            "error_before_mm": round(float(np.max(error[drive])) * 1e3, 2) if np.any(drive)
            else None,
            "stroke_min_m": round(float(np.min(x)), 4), "stroke_max_m": round(float(np.max(x)), 4),
            "wall_s": round(wall, 1)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", default="tuned,tuned+ff")
    parser.add_argument("--stops", default="2,4,6,8,10", help="s of drive before the silence")
    parser.add_argument("--return-times", default="0.39,0.6", help="s, the supervisor's")
    parser.add_argument("--engine", default="mujoco")
    parser.add_argument("--after", type=float, default=3.5, help="s of silence after the stop")
    parser.add_argument("--tolerance", type=float, default=0.005, help="m")
    parser.add_argument("--json", help="write the rows as JSON here (after every run)")
    args = parser.parse_args()
    rows = []
    for config in args.configs.split(","):
        for return_time in (float(v) for v in args.return_times.split(",")):
            for stop in (float(v) for v in args.stops.split(",")):
                try:
                    row = run_stop(config, stop, return_time, args.engine, args.after,
                                   args.tolerance)
                except (RuntimeError, ValueError) as error:
                    row = {"config": config, "stop_s": stop, "return_time_s": return_time,
                           "error": str(error)}
                rows.append(row)
                print(json.dumps(row), flush=True)
                if args.json:
                    Path(args.json).write_text(json.dumps(
                        {"engine": args.engine, "tolerance_m": args.tolerance, "rows": rows},
                        indent=1))


if __name__ == "__main__":
    main()
