"""Wall time of the long commands, each in a fresh process (as a user runs them).

* ``stewart-fapc reproduce --engine mujoco`` on the issue's 28 runs (the
  ``simulation`` and ``experiment-like`` scenarios, the presets ``default`` and
  ``paper``, 7 variants, 10 s each, figures and claims; no engine cross-check),
  and the same with the ``tuned`` preset too (42 runs);
* the full default ``stewart-fapc reproduce`` (every shipped scenario of the
  reproduction, the Drake cross-check run);
* ``stewart-fapc ablate --engine mujoco --jobs 2`` (7 x 10 s).

Best of ``--repeats``; prints a table and writes ``--json FILE``.

    .venv/bin/python benchmarks/command_wall.py [--repeats 2] [--json FILE]
"""

import argparse
import json
import os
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
    "ablate --engine mujoco --jobs 2": ["ablate", "--engine", "mujoco", "--jobs", "2"],
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--json", help="write the figures as JSON to this file")
    args = parser.parse_args()
    executable = Path(sys.executable).with_name("stewart-fapc")
    rows = []
    for label, command in COMMANDS.items():
        walls = []
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as out:
                start = time.perf_counter()
                subprocess.run([str(executable), *command, "--out", out], check=True,
                               capture_output=True)
                walls.append(time.perf_counter() - start)
        rows.append({"command": "stewart-fapc " + " ".join(command), "label": label,
                     "best_wall_s": min(walls), "walls_s": walls})
        print(f"{label:50s} {min(walls):6.1f} s wall (runs: "
              f"{', '.join(f'{w:.1f}' for w in walls)})", flush=True)
    if args.json:
        atomic_write_text(args.json, json.dumps({"load_average": os.getloadavg(), "rows": rows},
                                                indent=2) + "\n")


if __name__ == "__main__":
    main()
