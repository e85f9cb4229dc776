"""Wall time of the long commands, each in a fresh process (as a user runs them).

* ``stewart-fapc reproduce --engine mujoco`` on the issue's 28 runs (the
  ``simulation`` and ``experiment-like`` scenarios, the presets ``default`` and
  ``paper``, 7 variants, 10 s each, figures and claims; no engine cross-check),
  and the same with the ``tuned`` preset too (42 runs);
* the full default ``stewart-fapc reproduce`` (every shipped scenario of the
  reproduction, the Drake cross-check run, the sensitivity ensembles), and ``make
  reproduce``'s command (the same with ``--animation`` and the default ``--jobs``, the cores);
* ``stewart-fapc ablate --engine mujoco --jobs 2`` (7 x 10 s).

Before each run, the machine's speed: the bare MuJoCo model of the reproduction (RK4 at
5 ms, relay-like forcing of +-3 kN per leg, the median of 5 runs of 2000 steps, in this
process) in microseconds per step, ``mujoco_step_us`` per row (drake-facts measured 39-54 us on the machine of the
issue's round; this shared VM's speed drifts by 20-30 % within a session), so a wall time can
be read against the speed of the machine that gave it.

Best of ``--repeats``; prints a table (with the CPU time, user + system, of the
command and its worker processes: a loaded machine stretches the wall time more)
and writes ``--json FILE`` (with the 1-minute load average before and after each run, so a
figure taken on a shared machine can be judged); ``--only TEXT`` runs the rows whose label
contains it.

    .venv/bin/python benchmarks/command_wall.py [--repeats 2] [--only TEXT] [--json FILE]
        [--keep DIR] [--against OTHER/src]

``--against``: each run alternates with the same command on another revision's source tree
(imported by PYTHONPATH: e.g. a ``git worktree`` of the revision before a change), and the
rows give both and their ratios run by run: like with like on the same machine state.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from stewart_fapc.files import atomic_write_text

COMMANDS = {
    # The 28 runs: two scenarios x the two presets of the paper x 7 variants.
    "reproduce, 28 runs (mujoco)": ["reproduce", "--engine", "mujoco", "--jobs", "2", "--scenario",
                                    "simulation", "--scenario", "experiment-like", "--preset",
                                    "default", "--preset", "paper", "--no-cross-check"],
    # The same with the tuned preset too (42 runs).
    "reproduce, 42 runs (mujoco, + tuned)": ["reproduce", "--engine", "mujoco", "--jobs", "2",
                                             "--scenario", "simulation", "--scenario",
                                             "experiment-like", "--no-cross-check"],
    "reproduce, default (all scenarios, cross-check)": ["reproduce", "--jobs", "2"],
    # make reproduce (Makefile): the same with the animation, on every core.
    "make reproduce (reproduce --animation)": ["reproduce", "--animation"],
    "ablate --engine mujoco --jobs 2": ["ablate", "--engine", "mujoco", "--jobs", "2"],
}


def mujoco_step_us(steps: int = 2000, repeats: int = 5) -> float:
    """Microseconds per RK4 step of the reproduction's bare MuJoCo model (see the docstring):
    the median of ``repeats`` runs of ``steps`` steps (one run of 0.1-0.4 s is as noisy as
    the machine)."""
    import statistics

    return statistics.median(_mujoco_step_us(steps) for _ in range(repeats))


def _mujoco_step_us(steps: int) -> float:
    import mujoco
    import numpy as np

    from stewart_fapc.config import loader
    from stewart_fapc.platform.mjcf import platform_mjcf

    scenario = loader.load_scenario("simulation")
    scenario.plant.engine = "mujoco"
    model = mujoco.MjModel.from_xml_string(platform_mjcf(scenario))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    signs = np.random.default_rng(0).choice([-3e3, 3e3], (steps // 2, model.nu))
    start = time.perf_counter()
    for row in signs:
        data.ctrl[:] = row
        mujoco.mj_step(model, data, 2)
    return (time.perf_counter() - start) / steps * 1e6


def _run(executable: Path, command: list, label: str, keep, source=None) -> dict:
    """One timed run of ``command`` (fresh process; ``source``: a source tree to import the
    package from instead, by PYTHONPATH) with the machine's speed before it."""
    speed = mujoco_step_us()
    load_before = os.getloadavg()[0]
    environment = dict(os.environ)
    if source is not None:
        environment["PYTHONPATH"] = str(Path(source).resolve())
    with tempfile.TemporaryDirectory() as out:
        if keep:
            out = str(Path(keep) / label.replace(" ", "_").replace("/", "_"))
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([str(executable), *command, "--out", out], check=True,
                       capture_output=True, env=environment)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall": wall, "cpu": after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime,
            "load": [load_before, os.getloadavg()[0]], "speed": speed}


def _row(command: list, label: str, runs: list) -> dict:
    walls, cpus = [r["wall"] for r in runs], [r["cpu"] for r in runs]
    loads, speeds = [r["load"] for r in runs], [r["speed"] for r in runs]
    print(f"{label:50s} {min(walls):6.1f} s wall (runs: "
          f"{', '.join(f'{w:.1f}' for w in walls)}; CPU {', '.join(f'{c:.1f}' for c in cpus)}"
          f" s; load {', '.join(f'{a:.1f}-{b:.1f}' for a, b in loads)}; MuJoCo step "
          f"{', '.join(f'{u:.0f}' for u in speeds)} us)", flush=True)
    return {"command": "stewart-fapc " + " ".join(command), "label": label,
            "best_wall_s": min(walls), "walls_s": walls, "cpu_s": cpus,
            "load_1min_before_after": loads, "mujoco_step_us": speeds}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--json", help="write the figures as JSON to this file")
    parser.add_argument("--only", default="", help="run only the rows whose label contains this")
    parser.add_argument("--keep", help="write the (last) outputs of each row into this folder "
                                       "(a subfolder per row) instead of a temporary one")
    parser.add_argument("--against", help="a source tree (its src/ folder) of another revision: "
                                          "each run alternates with the same command on it, so "
                                          "the two are compared on the same machine state")
    args = parser.parse_args()
    executable = Path(sys.executable).with_name("stewart-fapc")
    rows = []
    for label, command in COMMANDS.items():
        if args.only not in label:
            continue
        runs, others = [], []
        for _ in range(args.repeats):
            if args.against:
                others.append(_run(executable, command, label, None, args.against))
            runs.append(_run(executable, command, label, args.keep))
        rows.append(_row(command, label, runs))
        if args.against:
            row = _row(command, f"{label} [against]", others)
            row["source"] = str(Path(args.against).resolve())
            row["wall_ratio_this_over_against"] = [a["wall"] / b["wall"] for a, b in zip(runs, others)]
            row["cpu_ratio_this_over_against"] = [a["cpu"] / b["cpu"] for a, b in zip(runs, others)]
            print(f"{'':50s} this / against: wall "
                  f"{', '.join(f'{r:.3f}' for r in row['wall_ratio_this_over_against'])}, CPU "
                  f"{', '.join(f'{r:.3f}' for r in row['cpu_ratio_this_over_against'])}", flush=True)
            rows.append(row)
    if args.json:
        atomic_write_text(args.json, json.dumps({"load_average": os.getloadavg(), "rows": rows},
                                                indent=2) + "\n")


if __name__ == "__main__":
    main()
