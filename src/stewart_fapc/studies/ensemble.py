"""Sensitivity ensembles: claims judged on runs perturbed at rounding level.

A relay run (the ``paper`` preset, whose controller switches by about ±M_n K
every tick, and the TDC; note §9: the boundary layer is unstable at h = 10 ms,
so the loop runs as a discrete relay) amplifies a difference in the last bits
of the arithmetic into a different trajectory: another CPU's OpenBLAS kernel,
or Numba compiled for another CPU, gives other figures (10-40 % apart). A claim
on such a run cannot rest on one trajectory.

Member 0 of an ensemble is the nominal run; member i >= 1 starts with its
initial strokes offset by ``STROKE_OFFSET`` (1e-9 m) in a fixed sign pattern
(:func:`member_offset`; ``Scenario.initial_stroke_offset``). A smooth run moves
by about that much (relative change ~1e-7 of its figures); a relay run lands on
another trajectory. To keep the reproduction fast (README "Speed"), every run
that decides a claim gets one probe member first (:func:`sensitive` compares the two
runs' figures) and only the sensitive ones get the rest of the ensemble
(:mod:`stewart_fapc.studies.ensemble_plan`: which runs).

:func:`combine` turns the per-member claims into one verdict per claim, with
every figure's values over the members (:class:`~stewart_fapc.studies.claims.Figure`).
The criteria are those of :mod:`stewart_fapc.studies.claims`, unchanged; each
member's claim also carries its signed **margin** m to the criterion
(:func:`~stewart_fapc.studies.claims.margin`: |ln(figure / threshold)|, + when it
holds). With s = max(m) - min(m) over the members' finite margins (:func:`spread`),
the verdict
(:func:`verdict`) is

* **holds** when min(m) >= s (every member holds, by at least the scatter),
* **does not hold** when -max(m) >= s (every member fails, by at least it),
* **fragile** otherwise.

Why not "holds in k of n": k is itself chaotic. Another machine's arithmetic
draws other members from the same scatter; a claim that held in 5 of 5 members
by less than their spread held in 4 of 5 there (claim 4, simulation / paper,
with ``OPENBLAS_CORETYPE=Prescott NUMBA_CPU_NAME=generic``). Clearing the
spread is what makes a verdict carry over: a new member lies within about s of
the others. k stays in ``claims.json`` (``held``) and in ``claims.md`` as detail;
the summary prints only the verdict. One run, or identical members (a smooth
run, or a discrete criterion such as "never within the run"), has s = 0: the
plain verdict. A member whose figure is NaN (margin ±inf) counts on its side
and not in s.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from stewart_fapc.studies import claims as claims_module

STROKE_OFFSET = 1e-9  # m, the initial stroke offset of member 1 (rounding level of a stroke)
MEMBERS = 5  # the ensemble of a sensitive run: nominal + 4 perturbed members
# A probe whose figures differ from the nominal run's by more than this (relative) marks
# the run sensitive; a smooth run differs by ~1e-7, a relay run by ~1e-1.
SENSITIVE = 1e-4
PATTERNS = (np.ones(6), -np.ones(6), np.array([1.0, -1, 1, -1, 1, -1]),
            np.array([-1.0, 1, -1, 1, -1, 1]))


def member_offset(index: int, size: float = STROKE_OFFSET) -> np.ndarray:
    """Initial stroke offset (6, m) of member ``index``: 0 for the nominal run (0), then
    the patterns +, -, +-+-+-, -+-+-+ times ``size``, times 2 for members 5-8, ..."""
    if index == 0:
        return np.zeros(6)
    return size * (1 + (index - 1) // len(PATTERNS)) * PATTERNS[(index - 1) % len(PATTERNS)]


def member_scenario(scenario, index: int, size: float = STROKE_OFFSET):
    """A copy of ``scenario`` as ensemble member ``index`` (its own offset kept, added to)."""
    member = copy.deepcopy(scenario)
    member.initial_stroke_offset = (np.asarray(scenario.initial_stroke_offset, dtype=float)
                                    + member_offset(index, size)).tolist()
    return member


def sensitive(a: dict, b: dict, tolerance: float = SENSITIVE) -> bool:
    """Whether two runs' figures (:func:`~stewart_fapc.studies.claims.run_figures`) differ:
    a NaN in one only, or a relative difference above ``tolerance``."""
    for key in a.keys() | b.keys():
        x, y = a.get(key, math.nan), b.get(key, math.nan)
        if math.isnan(x) != math.isnan(y):
            return True
        if not math.isnan(x) and abs(x - y) > tolerance * max(abs(x), abs(y), 1e-300):
            return True
    return False


def spread(margins: list) -> float:
    """The ensemble's spread of a claim's margin: max - min over the finite margins (0 with
    fewer than two). An infinite margin (a figure that is NaN, "never within the run", in
    that member) is on its side beyond any finite one: it sets no scale of the scatter, and
    a member with the other sign makes the claim fragile anyway."""
    finite = [m for m in margins if math.isfinite(m)]
    return max(finite) - min(finite) if len(finite) > 1 else 0.0


def verdict(holds: list, margins: list | None = None) -> tuple[bool | None, int | None]:
    """(holds, held) from the members' verdicts (True/False/None) and signed margins
    (:func:`~stewart_fapc.studies.claims.margin`; None: ±inf, the plain verdicts).

    holds (True) when every member holds by at least the ensemble's spread of the margin
    (min >= max - min), does not hold (False) when every member fails by at least it
    (-max >= max - min), and is fragile (None) otherwise; ``held`` counts the members in
    which it holds (None with the verdict n/a when some member cannot measure it). The
    spread is the scatter that rounding-level changes cause, so a claim that clears it
    would clear it in another machine's members too; one within it can flip there, even
    when it held in every member here. One run (or identical members) has spread 0: the
    plain verdict."""
    if any(h is None for h in holds):
        return None, None
    held = sum(bool(h) for h in holds)
    if margins is None:
        margins = [math.inf if h else -math.inf for h in holds]
    width = spread(margins)
    if held == len(holds) and min(margins) >= width:
        return True, held
    if held == 0 and -max(margins) >= width:
        return False, held
    return None, held


def combine(members: list[list]) -> list:
    """One Claim per claim from the members' claims (``members[i]``: member i's list, the
    nominal first): the verdict of :func:`verdict`, the nominal's figures carrying every
    member's values (``Figure.values``) and every member's margin (``Claim.margins``)."""
    out = []
    for claims in zip(*members):
        nominal = copy.deepcopy(claims[0])
        nominal.margins = [c.margin for c in claims]
        nominal.holds, nominal.held = verdict([c.holds for c in claims], nominal.margins)
        nominal.members = len(claims)
        for i, figure in enumerate(nominal.figures):
            figure.values = [c.figures[i].value for c in claims]
        nominal.measured = nominal.printed()
        out.append(nominal)
    return out


def column_claims(figures: dict) -> list:
    """The claims of one (scenario, preset) from each claim variant's member figures
    (``figures`` maps (controller, compensator) to a list of run_figures, nominal first).
    Member j reads each variant's member j, or its last (a smooth variant's probe)."""
    size = max(len(v) for v in figures.values())
    members = [claims_module.judge_claims({k: v[min(j, len(v) - 1)] for k, v in figures.items()})
               for j in range(size)]
    return combine(members)


TWIN_USES = ("members", "all", "none")  # run_tasks' ``twin``


def run_tasks(tasks: list, jobs: int = 1, progress: bool = True, desc: str = "runs",
              twin: str = "members", extra=()) -> list:
    """Simulate each (scenario, keep_result); returns (ablation row, run_figures, result or
    None) per task, in order (worker processes with ``jobs`` > 1, as ablation.run_variants).
    ``twin``: which tasks run on the diagram-free twin where it supports the scenario
    (:mod:`stewart_fapc.loop.twin`: the same result, signals, figures and row, bit for bit,
    at about half the CPU time): "members" (the tasks whose result is not kept: ensemble
    members), "all" (kept results too: the reproduction's nominal runs) or "none" (every
    task on Drake's Simulator).

    ``extra``: (function, arguments) calls for the same workers, dispatched ahead of the
    tasks (the reproduction's figures and animation while its ensemble runs, so that no
    core waits for the other at the end); their values follow the tasks' outputs in the
    returned list, and an error of one is raised here. The progress bar counts them too."""
    if twin not in TWIN_USES:
        raise ValueError(f"twin: unknown value {twin!r}; choose one of {list(TWIN_USES)}")
    from tqdm import tqdm

    extra = list(extra)
    bar = tqdm(total=len(tasks) + len(extra), desc=desc, disable=not progress, unit="call"
               if extra else "run")
    outputs = []
    if jobs == 1:
        from stewart_fapc.loop.trajectories import reuse_validation

        values = []
        for function, arguments in extra:
            values.append(function(*arguments))
            bar.update()
        with reuse_validation():
            for task in tasks:
                outputs.append(_task(*task, twin))
                bar.update()
        outputs += values
    else:
        from joblib import Parallel, delayed

        calls = [delayed(function)(*arguments) for function, arguments in extra]
        calls += [delayed(_task)(*task, twin) for task in tasks]
        for output in Parallel(n_jobs=jobs, return_as="generator")(calls):
            outputs.append(output)
            bar.update()
        outputs = outputs[len(extra):] + outputs[:len(extra)]
    bar.close()
    return outputs


_REUSE = None  # a worker process's reuse_validation block, entered by its first task


def _task(scenario, keep_result: bool, twin: str = "members"):
    """One run; a worker process checks each reference once (every variant and member of a
    scenario shares it: loop.trajectories.reuse_validation), for as long as it lives."""
    global _REUSE
    import multiprocessing

    from stewart_fapc.loop.trajectories import reuse_validation
    from stewart_fapc.studies import ablation

    if _REUSE is None and multiprocessing.parent_process() is not None:
        _REUSE = reuse_validation()
        _REUSE.__enter__()
    from stewart_fapc.loop import twin as twin_loop

    on_twin = twin == "all" or (twin == "members" and not keep_result)
    run = twin_loop.simulate_twin if on_twin and twin_loop.supports(scenario) else None
    row, result = ablation._run(scenario, True, run)
    return row, claims_module.run_figures(result), (result if keep_result else None)


__all__ = ["MEMBERS", "PATTERNS", "SENSITIVE", "STROKE_OFFSET", "TWIN_USES", "column_claims",
           "combine",
           "member_offset", "member_scenario", "run_tasks", "sensitive", "spread", "verdict"]
