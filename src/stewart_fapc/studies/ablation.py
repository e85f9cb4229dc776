"""Ablation: every controller/compensator variant on one scenario, in parallel.

``VARIANTS`` is the paper's set: the observer-based SMC with each
compensator (none, FAPC, RPC, FAPC+RPC, TDC, TDC-literal) and the
conventional SMC (which has no observer, hence no compensator). Each run is
a separate :func:`stewart_fapc.loop.simulation.simulate` call; with ``jobs > 1``
they run in worker processes (joblib/loky), each building its own diagram.

Row keys of ``ablation.json`` / ``ablation.csv`` (stable, README "Outputs"):
``controller, compensator, preset, max_peak_error_mm, mean_rms_error_mm,
mean_settled_rms_error_mm, max_convergence_time_s, mean_chattering_N,
mean_control_variation_N_per_s, mean_perturbation_estimate_error_N,
real_time_factor``.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from stewart_fapc import files
from stewart_fapc.config import schema
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.files import json_safe
from stewart_fapc.loop.metrics import SUMMARY_KEYS

VARIANTS = (
    ("conventional-smc", "none"),
    ("observer-smc", "none"),
    ("observer-smc", "fapc"),
    ("observer-smc", "rpc"),
    ("observer-smc", "fapc+rpc"),
    ("observer-smc", "tdc"),
    ("observer-smc", "tdc-literal"),
)
ROW_KEYS = ("controller", "compensator", "preset") + SUMMARY_KEYS + ("real_time_factor",)


def _run(scenario: schema.Scenario, keep_result: bool, run=None):
    """(row, result or None) of one run; ``run``: the function that simulates it (default
    :func:`~stewart_fapc.loop.simulation.simulate`; the ensemble's members use the twin)."""
    from stewart_fapc.loop.simulation import simulate

    result = (simulate if run is None else run)(scenario)
    row = {"controller": scenario.controller, "compensator": scenario.compensator,
           "preset": scenario.preset}
    row.update({key: result.metrics[key] for key in SUMMARY_KEYS})
    row["real_time_factor"] = result.real_time_factor
    return row, (result if keep_result else None)


def run_variants(scenarios: list[schema.Scenario], jobs: int = 1, progress: bool = True,
                 keep_results: bool = False):
    """Simulate each scenario; returns (rows, results or Nones), in input order."""
    from tqdm import tqdm  # the console bar (tqdm.auto wants ipywidgets in notebooks)

    bar = tqdm(total=len(scenarios), desc="variants", disable=not progress, unit="run")
    outputs = []
    if jobs == 1:
        for scenario in scenarios:
            outputs.append(_run(scenario, keep_results))
            bar.update()
    else:
        from joblib import Parallel, delayed

        parallel = Parallel(n_jobs=jobs, return_as="generator")
        for output in parallel(delayed(_run)(s, keep_results) for s in scenarios):
            outputs.append(output)
            bar.update()
    bar.close()
    return [o[0] for o in outputs], [o[1] for o in outputs]


def ablate(scenario: schema.Scenario, presets=None, jobs: int = 1, progress: bool = True,
           keep_results: bool = False):
    """Run every variant (for each preset in ``presets``, default the scenario's)."""
    presets = [scenario.preset] if presets is None else list(presets)
    scenarios = [variant_scenario(scenario, c, k, p) for p in presets for c, k in VARIANTS]
    return run_variants(scenarios, jobs=jobs, progress=progress, keep_results=keep_results)


def write_table(rows: list[dict], out_dir, extra_keys: tuple = (),
                spread_keys: tuple = ()) -> dict[str, Path]:
    """``ablation.json`` and ``ablation.csv`` (atomic); ``extra_keys`` lead each row,
    ``spread_keys`` (the reproduction's ensemble columns) end it."""
    out = Path(out_dir)
    keys = tuple(extra_keys) + ROW_KEYS + tuple(spread_keys)
    safe = [json_safe({k: row[k] for k in keys}) for row in rows]
    json_path, csv_path = out / "ablation.json", out / "ablation.csv"
    files.atomic_write_text(json_path, json.dumps(safe, indent=2, allow_nan=False) + "\n")
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=keys)
    writer.writeheader()
    for row in safe:
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    files.atomic_write_text(csv_path, text.getvalue())
    return {"json": json_path, "csv": csv_path}
