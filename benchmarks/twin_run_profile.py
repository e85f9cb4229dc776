"""Where a warm twin run of the reproduction spends its time, outside MuJoCo's steps.

For a few runs of the reproduction (``ensemble._task(scenario, False, "all")``: the twin,
its post-processing, metrics and figures, as ``make reproduce`` runs them; the
``simulation`` scenario's paper preset, member 2, three variants, and one servo-valve run
of ``experiment-hydraulic``), cProfile over
``--runs`` warm runs (after one run that compiles and checks the reference): ms per run in
all, in the compiled calls (MuJoCo's plant periods and the controller's ticks:
``twin_tick._ticks``, or ``_advance`` and ``control`` in older versions) and in everything
else (Python and numpy: the post-processing, the set-up, the per-tick dispatch), with the top
functions by cumulative time.
cProfile's own overhead is in these figures (per Python call), so they overstate the
Python parts; compare them with each other, not with wall times.

With ``--cpu``, the CPU time of each warm run without the profiler instead (min, median).

    .venv/bin/python benchmarks/twin_run_profile.py [--runs 12] [--cpu] [--json FILE]
"""

import argparse
import cProfile
import io
import json
import pstats
import statistics
import time

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.files import atomic_write_text
from stewart_fapc.loop.trajectories import reuse_validation
from stewart_fapc.studies import ensemble

CASES = (("simulation", "paper", "observer-smc", "fapc+rpc"),
         ("simulation", "paper", "conventional-smc", "none"),
         ("simulation", "paper", "observer-smc", "tdc"),
         ("experiment-hydraulic", "paper", "conventional-smc", "none"))
MEMBER = 2
# The compiled calls: the plant periods (MuJoCo) and the controller's ticks, whether one call
# per run or per tick (twin_tick._ticks) or two per tick (_advance, control: before issue 19's
# one-call loop); the rest is Python and numpy.
COMPILED = ("_advance", "_linear_period", "_ticks", "advance", "control", "sense")


def scenario_of(name, preset, controller, compensator, member=MEMBER):
    base = load_scenario(name)
    base.plant.engine = "mujoco"
    return ensemble.member_scenario(variant_scenario(base, controller, compensator, preset),
                                    member)


def profile(scenario, runs: int, top: int = 12) -> dict:
    ensemble._task(scenario, False, "all")  # compile, check the reference
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(runs):
        ensemble._task(scenario, False, "all")
    profiler.disable()
    stats = pstats.Stats(profiler)
    compiled = sum(value[2] for key, value in stats.stats.items() if key[2] in COMPILED)
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("cumulative").print_stats(top + 12)
    return {"runs": runs, "run_ms": 1e3 * stats.total_tt / runs,
            "compiled_ms": 1e3 * compiled / runs,
            "rest_ms": 1e3 * (stats.total_tt - compiled) / runs,
            "top_cumulative": text.getvalue()}


def cpu(scenario, runs: int) -> dict:
    """CPU ms of each of ``runs`` warm runs, no profiler: min and median."""
    ensemble._task(scenario, False, "all")
    times = []
    for _ in range(runs):
        start = time.process_time()
        ensemble._task(scenario, False, "all")
        times.append(1e3 * (time.process_time() - start))
    return {"runs": runs, "cpu_min_ms": min(times), "cpu_median_ms": statistics.median(times)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=12)
    parser.add_argument("--json", default=None)
    parser.add_argument("--verbose", action="store_true", help="print the top functions")
    parser.add_argument("--cpu", action="store_true",
                        help="CPU time per run without the profiler instead (min, median)")
    args = parser.parse_args(argv)
    report = {"member": MEMBER, "cases": []}
    with reuse_validation():
        for case in CASES:
            if args.cpu:
                row = cpu(scenario_of(*case), args.runs)
                row["case"] = list(case)
                report["cases"].append(row)
                print(f"{case}: CPU per run {row['cpu_min_ms']:.1f} ms min, "
                      f"{row['cpu_median_ms']:.1f} ms median of {args.runs}")
                continue
            row = profile(scenario_of(*case), args.runs)
            row["case"] = list(case)
            report["cases"].append(row)
            print(f"{case}: {row['run_ms']:.1f} ms per run, compiled calls "
                  f"{row['compiled_ms']:.1f} ms, the rest {row['rest_ms']:.1f} ms")
            if args.verbose:
                print(row["top_cumulative"])
    if args.json:
        atomic_write_text(args.json, json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
