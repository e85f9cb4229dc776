"""Cost of one controller tick: the numpy reference against the compiled kernel.

For every controller/compensator combination, the time per call of
``TickController.step`` (the pure-numpy reference of note §12) and of
``TickKernel.step`` (the same operations compiled with Numba, bit-identical),
on the default preset with the default scenario's force limit, from the same state
and inputs; best of ``--repeats`` batches of ``--calls`` calls. The kernel is
compiled (or loaded from Numba's cache) before timing. Prints a table and writes
``--json FILE``.

    .venv/bin/python benchmarks/tick_kernel_speed.py [--calls 2000] [--repeats 7] [--json FILE]
"""

import argparse
import json
import timeit

import numpy as np

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.control.laws.tick import COMBINATIONS, TickController
from stewart_fapc.control.laws.tick_kernel import TickKernel
from stewart_fapc.files import atomic_write_text

FAN_RANGES = (np.full(6, 0.05), np.full(6, 0.1))  # m, m/s


def per_call_us(function, calls, repeats):
    return min(timeit.repeat(function, number=calls, repeat=repeats)) / calls * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", help="write the rows as JSON to this file")
    args = parser.parse_args()
    scenario = load_scenario()
    limit = scenario.actuator.spool_constant * scenario.actuator.valve_limit
    rng = np.random.default_rng(0)
    measured = 1e-3 * rng.standard_normal(6)
    desired, rate, acceleration = measured + 1e-4, np.full(6, 1e-3), np.zeros(6)
    rows = []
    print(f"{'controller':>17} {'compensator':>12} {'reference us':>13} {'kernel us':>10} {'ratio':>6}")
    for controller, compensator in COMBINATIONS:
        reference = TickController(scenario.control, controller, compensator, limit, FAN_RANGES)
        reference.reset(measured)
        kernel = TickKernel(TickController(scenario.control, controller, compensator, limit,
                                           FAN_RANGES))
        state = reference.get_state()
        state.setflags(write=False)  # as a Drake context's
        kernel.step(state, measured, desired, rate, acceleration)  # compile or load the cache
        row = {"controller": controller, "compensator": compensator,
               "reference_us": per_call_us(
                   lambda: reference.step(measured, desired, rate, acceleration),
                   args.calls, args.repeats),
               "kernel_us": per_call_us(
                   lambda: kernel.step(state, measured, desired, rate, acceleration),
                   args.calls, args.repeats)}
        row["ratio"] = row["reference_us"] / row["kernel_us"]
        rows.append(row)
        print(f"{controller:>17} {compensator:>12} {row['reference_us']:13.1f} "
              f"{row['kernel_us']:10.2f} {row['ratio']:6.1f}")
    if args.json:
        atomic_write_text(args.json, json.dumps({"calls": args.calls, "repeats": args.repeats,
                                                 "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
