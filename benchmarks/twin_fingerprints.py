"""Fingerprints of the reproduction's twin runs: to show two versions of the code give the
same runs, bit for bit.

For every scenario, preset and variant of ``studies/reproduction.py`` (MuJoCo engine, the
scenarios' own durations) and ensemble members 0 .. ``--members - 1``, one twin run
(``ensemble._task(scenario, True, "all")``, inside ``reuse_validation`` as the
reproduction), and a SHA-256 over every signal's times and values (bytes), the metrics
(``repr`` without the wall-time ratio) and ``claims.run_figures``. Run it with two versions
of ``src`` (``PYTHONPATH``) and compare the JSON files: equal digests, equal runs.

    PYTHONPATH=src .venv/bin/python benchmarks/twin_fingerprints.py --json FILE [--members 2]
"""

import argparse
import hashlib
import json

from stewart_fapc.config.loader import load_scenario
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.files import atomic_write_text
from stewart_fapc.loop.trajectories import reuse_validation
from stewart_fapc.studies import ablation, ensemble, reproduction


def fingerprint(row, figures, result) -> str:
    digest = hashlib.sha256()
    for name, signal in result.signals.items():
        digest.update(name.encode())
        digest.update(signal.times.tobytes())
        digest.update(signal.values.tobytes())
    metrics = {k: v for k, v in result.metrics.items() if k != "real_time_factor"}
    digest.update(repr(metrics).encode())
    digest.update(repr(figures).encode())
    return digest.hexdigest()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--members", type=int, default=2)
    parser.add_argument("--json", required=True)
    args = parser.parse_args(argv)
    digests = {}
    with reuse_validation():
        for name in reproduction.SCENARIOS:
            base = load_scenario(name)
            base.plant.engine = "mujoco"
            for preset in reproduction.PRESETS:
                for variant in ablation.VARIANTS:
                    scenario = variant_scenario(base, *variant, preset)
                    for member in range(args.members):
                        run = ensemble.member_scenario(scenario, member) if member else scenario
                        key = f"{name}/{preset}/{'/'.join(variant)}/{member}"
                        digests[key] = fingerprint(*ensemble._task(run, True, "all"))
    atomic_write_text(args.json, json.dumps(digests, indent=1, sort_keys=True) + "\n")
    print(f"{len(digests)} runs fingerprinted -> {args.json}")


if __name__ == "__main__":
    main()
