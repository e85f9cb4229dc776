"""CPU time of one closed-loop run: the diagram-free twin against ``simulate()``, as ratios.

For a few scenarios of the reproduction (MuJoCo engine; ``studies/reproduction.py``'s
``simulation``, ``experiment-like`` and ``experiment-hydraulic`` with a preset and a
variant each), the CPU seconds of one ``--duration`` s run through
:func:`stewart_fapc.loop.simulation.simulate` (Drake's Simulator over the diagram) and
through :func:`stewart_fapc.loop.twin.simulate_twin`, whole calls (build, loop and
post-processing), in one process, alternating, best of ``--repeats``; the ratio
simulate / twin, and that both gave the same figures (``claims.run_figures``). With
``--profile``, the share of the twin's CPU time in its compiled plant period (``mj_step``
and the few copies around it) and its top functions
(cProfile, one run of the first case). Inside ``reuse_validation`` (as the reproduction's
``ensemble.run_tasks``): each reference is checked once per process.

    .venv/bin/python benchmarks/twin_speed.py [--duration 10] [--repeats 3] [--profile]
        [--json FILE]
"""

import argparse
import cProfile
import io
import json
import math
import pstats
import time

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.files import atomic_write_text
from stewart_fapc.loop.simulation import simulate
from stewart_fapc.loop.trajectories import reuse_validation
from stewart_fapc.loop.twin import simulate_twin
from stewart_fapc.studies import claims, ensemble

CASES = (("simulation", "paper", "observer-smc", "fapc+rpc"),
         ("simulation", "default", "conventional-smc", "none"),
         ("experiment-like", "tuned", "observer-smc", "tdc"),
         ("experiment-hydraulic", "default", "observer-smc", "fapc+rpc"))


def scenario_of(name, preset, controller, compensator, member=1):
    """The reproduction's member ``member`` of one run (MuJoCo engine)."""
    base = load_scenario(name)
    base.plant.engine = "mujoco"
    return ensemble.member_scenario(variant_scenario(base, controller, compensator, preset),
                                    member)


def cpu(function, *args):
    start = time.process_time()
    result = function(*args)
    return time.process_time() - start, result


def same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        (math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a)


def profile(scenario, duration) -> dict:
    profiler = cProfile.Profile()
    profiler.enable()
    simulate_twin(scenario, duration)
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = stats.total_tt
    rows = sorted(((value[2], f"{key[0].split('/')[-1]}:{key[1]}({key[2]})")
                   for key, value in stats.stats.items()), reverse=True)
    # The compiled plant period (mj_step, plus the few copies, the plant state and the LVDT
    # sample it writes): twin_tick._advance (loop "compiled") or the Python loop's periods.
    mj_step = sum(value[2] for key, value in stats.stats.items()
                  if key[2] in ("_advance", "_linear_period", "advance", "mj_step"))
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(15)
    print(text.getvalue())
    return {"profiled_cpu_s": total, "plant_period_s": mj_step,
            "plant_period_share": mj_step / total,
            "top_tottime": [{"function": name, "tottime_s": t} for t, name in rows[:15]]}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    rows = []
    with reuse_validation():
        for case in CASES:
            scenario = scenario_of(*case)
            simulate_twin(scenario, 0.1)  # compile and check the reference once
            simulate(scenario, 0.1)
            best = {"simulate": math.inf, "twin": math.inf}
            figures = {}
            for _ in range(args.repeats):
                for name, function in (("simulate", simulate), ("twin", simulate_twin)):
                    seconds, result = cpu(function, scenario, args.duration)
                    best[name] = min(best[name], seconds)
                    figures[name] = claims.run_figures(result)
            row = {"scenario": case[0], "preset": case[1], "controller": case[2],
                   "compensator": case[3], "duration_s": args.duration,
                   "simulate_cpu_s": best["simulate"], "twin_cpu_s": best["twin"],
                   "ratio": best["simulate"] / best["twin"],
                   "same_figures": same(figures["simulate"], figures["twin"])}
            rows.append(row)
            print(f"{case}: simulate {row['simulate_cpu_s']:.3f} CPU-s, twin "
                  f"{row['twin_cpu_s']:.3f} CPU-s, ratio {row['ratio']:.2f}, same figures "
                  f"{row['same_figures']}")
        report = {"duration_s": args.duration, "repeats": args.repeats, "runs": rows}
        if args.profile:
            report["profile"] = profile(scenario_of(*CASES[0]), args.duration)
            print(f"plant period (mj_step) share of the twin: "
                  f"{report['profile']['plant_period_share']:.2f}")
    if args.json:
        atomic_write_text(args.json, json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
