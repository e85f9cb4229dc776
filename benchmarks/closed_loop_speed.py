"""Speed of the closed loop against the bare plant, ratios measured in the same run.

For each engine and plant step, the real-time factor (simulated time / wall time)
and the CPU-time real-time factor of

* the bare plant: the plant engine alone with a constant input (the static
  holding command at home), nothing else in the diagram (Drake: the
  MultibodyPlant with C_A as joint damping, as the loop uses it);
* the playback: the same plant engine alone replaying the valve commands of a
  closed-loop run (zero-order hold at the ticks), so that it moves as in the loop
  (a moving platform costs SAP more per step than a held one);
* the closed loop of ``stewart_fapc.loop.diagram`` (observer SMC + FAPC + RPC,
  every logger): the default fused controller and, with ``--chain``, the block chain;

and the ratios loop / bare plant and loop / playback of the same engine, and loop /
bare Drake plant at the reference step (``--reference-step``, 0.5 ms). Runs alternate and the best of
``--repeats`` is kept, so the ratios are robust to a shared, noisy machine.

    .venv/bin/python benchmarks/closed_loop_speed.py [--duration 4] [--repeats 3]
        [--drake-steps 0.0005 0.001] [--mujoco-steps 0.005] [--chain] [--json FILE]
"""

import argparse
import copy
import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.files import atomic_write_text
from stewart_fapc.loop.diagram import build_closed_loop
from stewart_fapc.platform import kinematics, model
from stewart_fapc.platform.engine import add_platform_engine


def _timed(diagram, setup, duration):
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    setup(context)
    simulator.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - wall), duration / (time.process_time() - cpu)


def bare_plant_rtf(scenario, duration, commands=None):
    """(wall RTF, CPU RTF) of the engine from home under the static command, or replaying
    ``commands`` ((times, values): valve commands held from each time)."""
    home = kinematics.home_pose(scenario.geometry)
    builder = DiagramBuilder()
    engine = add_platform_engine(builder, scenario, scenario.control.period)
    if commands is None:
        command = model.static_leg_forces(home, scenario) / scenario.actuator.spool_constant
        source = builder.AddSystem(ConstantVectorSource(command))
    else:
        source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(*commands)))
    builder.Connect(source.get_output_port(), engine.input_port)
    return _timed(builder.Build(), lambda context: engine.set_pose(context, home), duration)


def loop_commands(scenario, duration):
    """The valve commands of a closed-loop run: (times, values (6, N)), one past the end."""
    loop = build_closed_loop(scenario, duration)
    simulator = Simulator(loop.diagram)
    loop.set_initial_state(simulator.get_mutable_context())
    simulator.AdvanceTo(duration)
    log = loop.loggers["valve_command"].FindLog(simulator.get_context())
    times, values = np.asarray(log.sample_times()), np.asarray(log.data())
    return np.append(times, times[-1] + 1.0), np.hstack([values, values[:, -1:]])


def closed_loop_rtf(scenario, duration, fused=True):
    loop = build_closed_loop(scenario, duration, fused=fused)
    return _timed(loop.diagram, loop.set_initial_state, duration)


def measure(base, engine, step, args):
    scenario = copy.deepcopy(base)
    scenario.plant.engine, scenario.plant.time_step = engine, step
    runs = {"bare": [], "playback": [], "loop": []} | ({"chain": []} if args.chain else {})
    commands = loop_commands(scenario, args.duration)
    for _ in range(args.repeats):
        runs["bare"].append(bare_plant_rtf(scenario, args.duration))
        runs["playback"].append(bare_plant_rtf(scenario, args.duration, commands))
        runs["loop"].append(closed_loop_rtf(scenario, args.duration))
        if args.chain:
            runs["chain"].append(closed_loop_rtf(scenario, args.duration, fused=False))
    best = {name: (max(r[0] for r in values), max(r[1] for r in values))
            for name, values in runs.items()}
    return {"engine": engine, "step_s": step, **{f"{name}_rtf": b[0] for name, b in best.items()},
            **{f"{name}_cpu_rtf": b[1] for name, b in best.items()}}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time per run, s")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--drake-steps", type=float, nargs="*", default=[5e-4, 1e-3])
    parser.add_argument("--mujoco-steps", type=float, nargs="*", default=[5e-3])
    parser.add_argument("--reference-step", type=float, default=5e-4,
                        help="the bare Drake plant step the other loops are compared with, s")
    parser.add_argument("--chain", action="store_true", help="also time the block chain")
    parser.add_argument("--json", help="write the rows as JSON to this file")
    args = parser.parse_args()
    base = load_scenario()
    rows = []
    reference = measure(base, "drake", args.reference_step, args)
    for engine, steps in (("drake", args.drake_steps), ("mujoco", args.mujoco_steps)):
        for step in steps:
            row = reference if (engine, step) == ("drake", args.reference_step) else \
                measure(base, engine, step, args)
            row["loop_over_bare"] = row["loop_rtf"] / row["bare_rtf"]
            row["loop_over_playback"] = row["loop_rtf"] / row["playback_rtf"]
            row["loop_over_drake_bare_at_reference"] = row["loop_rtf"] / reference["bare_rtf"]
            rows.append(row)
    print(f"{'engine':>7} {'step ms':>8} {'bare RTF':>9} {'playback':>9} {'loop RTF':>9} "
          f"{'loop/bare':>10} {'loop/playback':>14} "
          f"{'loop/Drake bare ' + format(1e3 * args.reference_step, 'g') + ' ms':>24}"
          + (f" {'chain RTF':>10}" if args.chain else ""))
    for row in rows:
        print(f"{row['engine']:>7} {1e3 * row['step_s']:8.2f} {row['bare_rtf']:9.2f} "
              f"{row['playback_rtf']:9.2f} {row['loop_rtf']:9.2f} {row['loop_over_bare']:10.2f} "
              f"{row['loop_over_playback']:14.2f} "
              f"{row['loop_over_drake_bare_at_reference']:24.2f}"
              + (f" {row['chain_rtf']:10.2f}" if args.chain else ""))
    if args.json:
        atomic_write_text(args.json, json.dumps({"duration_s": args.duration, "repeats": args.repeats,
                                                 "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
