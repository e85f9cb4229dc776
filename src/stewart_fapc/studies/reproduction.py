"""Reproduce the paper: every variant, preset and scenario; figures and claims.

:func:`reproduce` runs the ablation variants for the ``simulation`` (ideal
sensors, the paper's §4 simulations), ``experiment-like`` and
``experiment-hydraulic`` (the servo valve) scenarios with
the ``default``, ``paper`` and ``tuned`` presets (``tuned``: made by
``stewart-fapc tune``, :mod:`stewart_fapc.studies.tuning.study`; one more column of
the claims table, the criteria unchanged), writes the analogues of the paper's
Figs. 11-28 and ``claims.md``: each checkable claim of the implementation
note §11 with the paper's figure, the figure we measured and whether it
holds. The criteria are fixed here, stated in ``claims.md`` and never tuned
to a result: "≈" means within a factor of 2 of the paper's figure.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np

from stewart_fapc.config import loader
from stewart_fapc.files import atomic_write_text, json_safe
from stewart_fapc.config.variants import variant_scenario
from stewart_fapc.studies import ablation, engine_check, ensemble, ensemble_plan
from stewart_fapc.studies import claims as claims_module
from stewart_fapc.studies.claims import claims_markdown, claims_summary_markdown
from stewart_fapc.views import plots

SCENARIOS = ("simulation", "experiment-like", "experiment-hydraulic")
PRESETS = ("default", "paper", "tuned")  # tuned: stewart-fapc tune (README "Gain tuning")
# The reproduction's engine: MuJoCo RK4 at 5 ms is both faster and closer to the converged
# solution than Drake SAP at 0.5 ms (benchmarks/convergence.py, README "Speed"); the Drake
# plant (the reference model) runs the proposed scheme beside it (CROSS_CHECK).
ENGINE = "mujoco"
CROSS_CHECK = ("observer-smc", "fapc+rpc")
# How the MuJoCo runs are advanced: "twin", the diagram-free loop of loop.twin (the same
# results, signals and files, bit for bit, tested: tests/studies/test_reproduction_loop.py;
# about half the CPU time) for every run it supports, or "diagram", every run through Drake's
# Simulator. The Drake cross-check always runs the diagram.
LOOPS = {"twin": "all", "diagram": "none"}  # -> ensemble.run_tasks' twin
LOOP = "twin"


def reproduce(out_dir, duration: float | None = None, jobs: int = 1, scenarios=SCENARIOS,
              presets=PRESETS, progress: bool = True, engine: str | None = ENGINE,
              cross_check: bool = True, members: int = ensemble.MEMBERS,
              initial_stroke_offset=None, figures: bool = True,
              settle: float | None = None, animation=None, loop: str = LOOP) -> dict:
    """Run everything, write figures, ``ablation.json/csv``, ``claims.md``,
    ``claims.json`` and ``claims_summary.md`` (the README's table) into ``out_dir``.

    ``duration``: s, every run's (None: each scenario's own ``duration``).
    ``engine``: the plant engine of every run ("drake" or "mujoco"; None: each
    scenario's ``plant.engine``). ``cross_check``: also run the proposed scheme of
    the first scenario and preset on the other engine and add the engine
    cross-check (:mod:`stewart_fapc.studies.engine_check`) to ``claims.md``.
    ``members``: the ensemble of a sensitive run that decides a claim
    (:mod:`stewart_fapc.studies.ensemble`; every run of a claim variant has a probe member;
    1: none). ``settle`` (default None: every sensitive run of a claim variant gets its
    whole ensemble): a factor (:data:`~stewart_fapc.studies.ensemble_plan.SETTLED`) gives
    the rest of the ensemble only to the sensitive runs read by a claim that the probes
    leave unsettled (:mod:`stewart_fapc.studies.ensemble_plan`; the same verdicts, measured,
    but claims.md then prints some figures of sensitive runs from two members).
    ``animation``: a path to write the offline 3D animation of the proposed scheme
    (observer SMC + FAPC+RPC) of the first scenario and preset to, from this run
    (:func:`stewart_fapc.views.animation.replay`: no second simulation); returned as
    ``"animation"`` (None without).
    ``initial_stroke_offset``: (6, m) added to every run's initial strokes (a test of
    the report's sensitivity). ``figures``: write the PNG figures. ``loop``: "twin" (default)
    or "diagram" (``LOOPS``: how the MuJoCo runs are advanced; the same files either way)."""
    if loop not in LOOPS:
        raise ValueError(f"loop: unknown value {loop!r}; choose one of {list(LOOPS)}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    for scenario_name in scenarios:
        base = loader.load_scenario(scenario_name)
        if duration is not None:
            base.duration = float(duration)
        if engine is not None:
            base.plant.engine = engine
        if initial_stroke_offset is not None:
            base.initial_stroke_offset = [float(v) for v in initial_stroke_offset]
        for preset in presets:
            for controller, compensator in ablation.VARIANTS:
                runs.append((scenario_name, preset,
                             variant_scenario(base, controller, compensator, preset)))
    check = None
    if cross_check:
        first = next(r[2] for r in runs if (r[2].controller, r[2].compensator) == CROSS_CHECK)
        check = copy.deepcopy(first)
        check.plant.engine = "drake" if first.plant.engine == "mujoco" else "mujoco"
        check_key = (runs[0][0], runs[0][1])
    # Stage 1: the cross-check run (the slowest, Drake: first), every run, and the probe
    # member of each run that decides a claim (members > 1; ensemble_plan.probed).
    probed = [i for i, r in enumerate(runs) if members > 1
              and ensemble_plan.probed((r[2].controller, r[2].compensator))]
    tasks = [(check, True)] if check is not None else []
    tasks += [(r[2], True) for r in runs]
    tasks += [(ensemble.member_scenario(runs[i][2], 1), False) for i in probed]
    outputs = ensemble.run_tasks(tasks, jobs=jobs, progress=progress, twin=LOOPS[loop])
    check_result = outputs.pop(0)[2] if check is not None else None
    nominal, probes = outputs[:len(runs)], outputs[len(runs):]
    member_figures = [[o[1]] for o in nominal]
    for i, probe in zip(probed, probes):
        member_figures[i].append(probe[1])
    # chaotic: the probe moved the run's figures (None: not probed).
    chaotic = [ensemble.sensitive(*f) if len(f) > 1 else None for f in member_figures]
    # Stage 2: the rest of the ensemble of each sensitive probed run (with ``settle``: of
    # those that a claim the probes leave unsettled reads, ensemble_plan.unsettled_variants).
    full = _full_ensembles(runs, member_figures, chaotic, settle) if members > 2 else []
    rest = [(i, m) for i in full for m in range(2, members)]  # (run, member) of stage 2
    grouped = {}
    for (scenario_name, preset, scenario), output in zip(runs, nominal):
        grouped.setdefault((scenario_name, preset), {})[
            (scenario.controller, scenario.compensator)] = output[2]
    # The figures and the animation need the nominal runs alone: they are drawn on the
    # workers beside the rest of the ensembles (ensemble.run_tasks' extra).
    drawing = _figure_calls(grouped, out) if figures else []
    if animation is not None:
        proposed = grouped[(runs[0][0], runs[0][1])][("observer-smc", "fapc+rpc")]
        drawing.append((_animation, (proposed, animation)))
    more = ensemble.run_tasks([(ensemble.member_scenario(runs[i][2], m), False) for i, m in rest],
                              jobs=jobs, progress=progress,
                              desc="ensemble and figures" if drawing else "ensemble",
                              twin=LOOPS[loop], extra=drawing)
    drawn, more = more[len(rest):], more[:len(rest)]
    for (i, _), output in zip(rest, more):
        member_figures[i].append(output[1])
    rows = [o[0] for o in nominal]
    ensembles = {}
    for (scenario_name, preset, scenario), row, figs, sensitive in zip(
            runs, rows, member_figures, chaotic):
        row["scenario"] = scenario_name
        _spread_columns(row, figs, sensitive)
        key, variant = (scenario_name, preset), (scenario.controller, scenario.compensator)
        if variant in claims_module.CLAIM_VARIANTS:
            ensembles.setdefault(key, {})[variant] = figs
    all_claims = {key: ensemble.column_claims(value) for key, value in ensembles.items()}
    text = claims_markdown(all_claims)
    report = {f"{s}/{p}": [c.as_dict() for c in v] for (s, p), v in all_claims.items()}
    report["ensemble"] = {"members": members, "stroke_offset_m": ensemble.STROKE_OFFSET,
                          "sensitive_tolerance": ensemble.SENSITIVE,
                          "settle_factor": settle,
                          "probed_variants": [list(v) for v in claims_module.CLAIM_VARIANTS],
                          "chaotic_runs": [_run_name(r) for r, c in zip(runs, chaotic) if c],
                          "full_ensembles": [_run_name(runs[i]) for i in full]}
    if check_result is not None:
        result = grouped[check_key][CROSS_CHECK]
        check_rows = engine_check.cross_check(result, check_result)
        text += "\n" + engine_check.cross_check_markdown(
            check_rows, result, check_result, f"{check_key[0]} / {check_key[1]}")
        report["engine_cross_check"] = {"scenario": check_key[0], "preset": check_key[1],
                                        "rows": check_rows}
    atomic_write_text(out / "claims.md", text)
    atomic_write_text(out / "claims_summary.md", claims_summary_markdown(all_claims))
    atomic_write_text(out / "claims.json", json.dumps(json_safe(report), indent=2) + "\n")
    ablation.write_table(rows, out, extra_keys=("scenario",), spread_keys=SPREAD_KEYS)
    return {"claims": all_claims, "rows": rows,
            "animation": drawn[-1] if animation is not None else None}


def warm_up(duration: float = 1.2) -> int:
    """Compile (or load from Numba's cache) the kernels the reproduction's runs use, so the
    first :func:`reproduce` after an install does not (measured: 67.5 s wall / 131 CPU-s for
    a ``make reproduce`` on an empty cache against 63.7 s / 124 CPU-s right after): one
    ``duration`` s run of every variant of every reproduction scenario on MuJoCo, through the
    twin where it runs them (as :func:`reproduce`; 1.2 s: past the metrics' settled window's
    start at 1 s, so no metric of an empty window), and the cross-check's run on the Drake
    plant. ``make install`` calls it. Returns the number of runs."""
    tasks = []
    for scenario_name in SCENARIOS:
        base = loader.load_scenario(scenario_name)
        base.duration, base.plant.engine = float(duration), ENGINE
        tasks += [(variant_scenario(base, controller, compensator, "paper"), False)
                  for controller, compensator in ablation.VARIANTS]
    check = copy.deepcopy(next(s for s, _ in tasks if (s.controller, s.compensator) == CROSS_CHECK))
    check.plant.engine = "drake"  # the cross-check's diagram: the kernel's own signatures there
    tasks.append((check, False))
    ensemble.run_tasks(tasks, progress=False, twin=LOOPS[LOOP])
    return len(tasks)


# The ablation table's spread columns: the ensemble's size, whether the run is chaotic
# (its probe member moved its figures; empty without probes) and min/max of these figures.
SPREAD_FIGURES = ("max_peak_error_mm", "mean_settled_rms_error_mm")
SPREAD_KEYS = ("ensemble_members", "chaotic") + tuple(
    f"{key}_{end}" for key in SPREAD_FIGURES for end in ("min", "max"))


def _run_name(run) -> str:
    return f"{run[0]}/{run[1]}/{run[2].controller}/{run[2].compensator}"


def _full_ensembles(runs: list, member_figures: list, chaotic: list, settle) -> list:
    """Indices of the runs that get members 2 .. n-1: per (scenario, preset), the claim
    variants of ensemble_plan.unsettled_variants (sensitive, read by an unsettled claim)."""
    columns = {}
    for i, (scenario_name, preset, scenario) in enumerate(runs):
        if len(member_figures[i]) > 1:
            columns.setdefault((scenario_name, preset), {})[
                (scenario.controller, scenario.compensator)] = i
    full = []
    for indices in columns.values():
        if set(indices) != set(claims_module.CLAIM_VARIANTS):
            raise ValueError(f"the claim variants' runs are incomplete: {sorted(indices)}")
        picked = ensemble_plan.unsettled_variants(
            {v: member_figures[i][0] for v, i in indices.items()},
            {v: member_figures[i][1] for v, i in indices.items()},
            {v: chaotic[i] for v, i in indices.items()}, settle)
        full += [i for v, i in indices.items() if v in picked]
    return sorted(full)


def _spread_columns(row: dict, figs: list, sensitive: bool | None) -> None:
    """``sensitive``: the probe moved the run (None: no probe, ``chaotic`` left empty)."""
    row["ensemble_members"] = len(figs)
    row["chaotic"] = sensitive
    for key in SPREAD_FIGURES:
        values = [f[key] for f in figs if np.isfinite(f[key])]
        row[f"{key}_min"] = min(values) if values else None
        row[f"{key}_max"] = max(values) if values else None


def _animation(result, path) -> Path:
    """The run's offline 3D animation (views.animation: replay, save_html) at ``path``."""
    from stewart_fapc.views.animation import replay, save_html, start_meshcat

    meshcat = start_meshcat()
    replay(result, meshcat)
    return save_html(meshcat, path)


def _figure_calls(grouped: dict, out: Path) -> list:
    """(function, arguments) per figure of :func:`_figure_specs`, each writing one PNG into
    ``out`` (:func:`_render`): the ablation figures first (the longest, ~1 s each against
    ~0.3-0.7 s for a time series), so the workers' last calls are short."""
    series, bars = _figure_specs(grouped)
    return [(_render, (*spec, out)) for spec in bars + series]


def _figure_specs(grouped: dict) -> tuple[list, list]:
    """(file name, :mod:`stewart_fapc.views.plots` function name, arguments) of each figure:
    the time-series figures of the runs and the ablation figures (metrics only)."""
    sim = grouped.get(("simulation", "default")) or next(iter(grouped.values()))
    exp = grouped.get(("experiment-like", "default"))
    full, fapc = sim[("observer-smc", "fapc+rpc")], sim[("observer-smc", "fapc")]
    series = [("fig11_12_reference", "reference_figure", (full,)),
              ("fig13_14_conventional_smc", "error_figure", (sim[("conventional-smc", "none")],)),
              ("fig15_16_fapc_rpc_errors", "error_figure", (full,)),
              ("fig17_18_fapc_rpc_estimate_errors", "estimate_error_figure", (full,)),
              ("fig19_fapc_only_errors", "error_figure", (fapc,)),
              ("fig20_fapc_only_perturbation", "perturbation_figure", (fapc,)),
              ("fig21_perturbation_vs_estimate", "perturbation_comparison_figure",
               ([full, sim[("observer-smc", "tdc")]],))]
    if exp is not None:
        exp_full = exp[("observer-smc", "fapc+rpc")]
        series += [("fig22_23_experiment_errors", "error_figure",
                    (exp_full, "experiment-like, FAPC+RPC")),
                   ("fig24_experiment_estimate_errors", "estimate_error_figure", (exp_full,)),
                   ("fig25_experiment_perturbation", "perturbation_figure", (exp_full,)),
                   ("fig26_27_experiment_observer_smc", "error_figure",
                    (exp[("observer-smc", "none")], "experiment-like, observer SMC")),
                   ("fig28_control_input", "control_figure",
                    ([exp[("observer-smc", "none")], exp_full],))]
    else:
        series.append(("fig28_control_input", "control_figure",
                       ([sim[("observer-smc", "none")], full],)))
    bars = []
    for (scenario_name, preset), results in grouped.items():
        rows = [dict(r.metrics, controller=k[0], compensator=k[1]) for k, r in results.items()]
        bars.append((f"ablation_{scenario_name}_{preset}", "ablation_figure", (rows,)))
    return series, bars


def _render(name: str, function: str, arguments: tuple, out: Path) -> Path:
    """Draw ``plots.<function>(*arguments)`` and write it as ``out / name.png``
    (:func:`stewart_fapc.views.plots.save_figure`)."""
    return plots.save_figure(getattr(plots, function)(*arguments), Path(out) / f"{name}.png")


__all__ = ["reproduce", "warm_up", "SCENARIOS", "PRESETS"]
