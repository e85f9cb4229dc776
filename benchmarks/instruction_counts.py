"""Instructions per control tick of the closed loop and the bare plant, under callgrind.

Wall-clock ratios on a shared 2-core machine move by 10-20 % between runs;
instruction counts do not. For each variant the script runs the same Python
program under ``valgrind --tool=callgrind`` for two simulated durations and takes
the difference, so start-up, imports and building the diagram cancel out:
instructions per 10 ms tick = (I(t2) - I(t1)) / ((t2 - t1) / h).

Variants (default scenario, default plant steps):

* ``bare``: the Drake plant engine alone with the constant holding command;
* ``playback``: the same Drake engine replaying the valve commands of a closed-loop
  run (a TrajectorySource, zero-order hold at the ticks): the plant moves as in the
  loop, so ``loop / playback`` is the cost of the controller, sensors and loggers alone;
* ``loop``: the closed loop (observer SMC + FAPC+RPC, fused controller, every logger) on Drake;
* ``mujoco``: the same closed loop on the MuJoCo engine.

Needs valgrind (``apt-get install valgrind``); without it the script says so and
exits (status 0, so that ``make benchmark`` goes on). It takes a few minutes.

    .venv/bin/python benchmarks/instruction_counts.py [--durations 0.5 1.5] [--variants ...]
        [--json FILE]
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from stewart_fapc.files import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
PERIOD = 0.01
VARIANTS = ("bare", "playback", "loop", "mujoco")

# One program for every variant: argv = variant, duration, commands.npz, built-for duration
# (the diagram is built for the longer run in both, so that building cancels out too).
PROGRAM = r'''
import sys
import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from stewart_fapc import load_scenario
from stewart_fapc.loop.diagram import build_closed_loop
from stewart_fapc.platform import kinematics, model
from stewart_fapc.platform.engine import add_platform_engine

variant, duration, commands = sys.argv[1], float(sys.argv[2]), sys.argv[3]
built_for = float(sys.argv[4])
scenario = load_scenario()
home = kinematics.home_pose(scenario.geometry)
if variant in ("loop", "mujoco", "record"):
    scenario.plant.engine = "mujoco" if variant == "mujoco" else "drake"
    loop = build_closed_loop(scenario, built_for)
    diagram, setup = loop.diagram, loop.set_initial_state
else:
    builder = DiagramBuilder()
    engine = add_platform_engine(builder, scenario, scenario.control.period)
    if variant == "bare":
        hold = model.static_leg_forces(home, scenario) / scenario.actuator.spool_constant
        source = builder.AddSystem(ConstantVectorSource(hold))
    else:
        data = np.load(commands)
        source = builder.AddSystem(TrajectorySource(
            PiecewisePolynomial.ZeroOrderHold(data["t"], data["u"].T)))
    builder.Connect(source.get_output_port(), engine.input_port)
    diagram = builder.Build()
    setup = lambda context: engine.set_pose(context, home)
simulator = Simulator(diagram)
context = simulator.get_mutable_context()
setup(context)
simulator.Initialize()
simulator.AdvanceTo(duration)
if variant == "record":
    log = loop.loggers["valve_command"].FindLog(context)
    t = np.asarray(log.sample_times())
    u = np.asarray(log.data()).T
    np.savez(commands, t=np.append(t, t[-1] + 1.0), u=np.vstack([u, u[-1]]))
'''


# Numba compiles the controller kernel for the CPU it sees; valgrind shows another CPU than the
# machine's, so without a fixed target the first run under callgrind would compile anew (and the
# two durations would not cancel). "generic" x86-64 code: the same IEEE results, one cache entry
# that the native recording run writes and every callgrind run loads.
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONHASHSEED="0", NUMBA_CPU_NAME="generic")


def instructions(program: Path, variant: str, duration: float, commands: Path,
                 built_for: float) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        result = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/out",
             sys.executable, str(program), variant, str(duration), str(commands), str(built_for)],
            capture_output=True, text=True, env=ENV, cwd=ROOT)
    match = re.search(r"Collected : (\d+)", result.stderr)
    if result.returncode != 0 or match is None:
        raise RuntimeError(f"{variant}, {duration} s under callgrind failed:\n{result.stderr[-2000:]}")
    return int(match.group(1))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--durations", type=float, nargs=2, default=(0.5, 1.5),
                        help="the two simulated durations, s")
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS),
                        help="measure only these (the ratios need all four)")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("valgrind is not installed (apt-get install valgrind): no instruction counts")
        return 0
    t1, t2 = args.durations
    ticks = (t2 - t1) / PERIOD
    with tempfile.TemporaryDirectory() as tmp:
        program, commands = Path(tmp) / "program.py", Path(tmp) / "commands.npz"
        program.write_text(PROGRAM)
        # Records the loop's valve commands (for the playback) and compiles the kernel.
        subprocess.run([sys.executable, str(program), "record", str(t2 + 0.1), str(commands),
                        str(t2 + 0.1)], check=True, cwd=ROOT, env=ENV)
        per_tick = {}
        for variant in args.variants:
            counts = [instructions(program, variant, t, commands, t2) for t in (t1, t2)]
            per_tick[variant] = (counts[1] - counts[0]) / ticks
            print(f"{variant:>9}: {per_tick[variant] / 1e6:8.2f} M instructions per tick", flush=True)
    if set(per_tick) != set(VARIANTS):
        return 0
    ratios = {"bare / loop (Drake; the loop's speed relative to the bare plant)":
              per_tick["bare"] / per_tick["loop"],
              "playback / loop (Drake; the controller, sensors and loggers alone)":
              per_tick["playback"] / per_tick["loop"],
              "bare Drake / MuJoCo loop": per_tick["bare"] / per_tick["mujoco"]}
    for name, value in ratios.items():
        print(f"{value:6.3f}  {name}")
    if args.json:
        atomic_write_text(args.json, json.dumps({
            "durations_s": [t1, t2], "instructions_per_tick": per_tick, "ratios": ratios,
            "scenario": "default", "controller": "observer-smc + fapc+rpc (fused)"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
