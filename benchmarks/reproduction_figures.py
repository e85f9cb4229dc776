"""CPU and wall time of what the reproduction does after its runs: figures and animation.

On the same results, in one run, alternating (best of ``--repeats`` each):

* **before**: the figure code of ``--before`` (a git revision, default 2a8f193, before
  issue 19's figure work): its ``views/plots.py`` and ``studies/reproduction.py``'s
  ``_figures``, loaded from git (serial; every figure drawn twice for a tight bbox), then
  the animation (``reproduction._animation``);
* **after**: this tree's ``reproduction._figures(grouped, out, jobs, alongside=animation)``
  (fixed layouts; with ``--jobs`` > 1 the ablation figures in a worker process while this
  process records the animation and draws the time-series figures);
* **after, serial** (with ``--jobs`` > 1): the same with ``jobs=1``, all in this process
  (what the worker costs in CPU and saves in wall time);

and the ratios after / before. CPU: user + system of this process and of its worker
processes (psutil). The worker pool is started (and the modules a run's worker has
imported, loaded) before timing, as the runs leave it in a reproduction.

The results are the reproduction's nominal runs (``members=1``, no cross-check, each
scenario's own duration unless ``--duration``), simulated once and cached in
``--results`` (a pickle; delete it to re-simulate). ``--keep DIR`` writes the last
figures of each side into ``DIR/before`` and ``DIR/after``.

    .venv/bin/python benchmarks/reproduction_figures.py [--results /tmp/repro_results.pkl]
        [--jobs 2] [--repeats 2] [--no-animation] [--duration S] [--keep DIR] [--json FILE]
"""

import argparse
import functools
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import psutil

from stewart_fapc.files import atomic_write_text
from stewart_fapc.studies import reproduction

ROOT = Path(__file__).resolve().parents[1]


def nominal_results(path: Path, duration, jobs: int) -> dict:
    """The reproduction's ``grouped`` results ((scenario, preset) -> variant -> result),
    simulated once (no ensembles, no cross-check, no figures) and cached at ``path``."""
    if path.exists():
        with open(path, "rb") as handle:
            return pickle.load(handle)
    captured = {}
    original = reproduction._figures
    reproduction._figures = lambda grouped, out, *args, **kwargs: captured.update(grouped=grouped)
    try:
        with tempfile.TemporaryDirectory() as folder:
            reproduction.reproduce(folder, duration=duration, jobs=jobs, members=1,
                                   cross_check=False, progress=False)
    finally:
        reproduction._figures = original
    with open(path, "wb") as handle:
        pickle.dump(captured["grouped"], handle, protocol=pickle.HIGHEST_PROTOCOL)
    return captured["grouped"]


def module_at(revision: str, path: str, name: str):
    """The module ``path`` (relative to the repository) as it was at ``revision``."""
    source = subprocess.run(["git", "-C", str(ROOT), "show", f"{revision}:{path}"],
                            capture_output=True, text=True, check=True).stdout
    module = types.ModuleType(name)
    module.__file__ = f"{revision}:{path}"
    sys.modules[name] = module
    exec(compile(source, module.__file__, "exec"), module.__dict__)
    return module


def before_figures(revision: str):
    """``_figures(grouped, out)`` of ``revision`` with that revision's views.plots."""
    plots = module_at(revision, "src/stewart_fapc/views/plots.py", "_before_plots")
    old = module_at(revision, "src/stewart_fapc/studies/reproduction.py", "_before_reproduction")
    old.plots = plots
    return old._figures


def _warm():
    """What a run's worker process has imported (studies.ensemble._task)."""
    import stewart_fapc.loop.simulation  # noqa: F401
    import stewart_fapc.studies.ablation  # noqa: F401
    return os.getpid()


def fresh_pool(jobs: int) -> list:
    """A new worker pool, as the runs leave it (their modules imported, not matplotlib):
    the pids of its workers."""
    from joblib import Parallel, delayed
    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor(max_workers=jobs, kill_workers=True).shutdown(wait=True)
    return sorted(set(Parallel(n_jobs=jobs)(delayed(_warm)() for _ in range(4 * jobs))))


def cpu_seconds() -> float:
    """User + system CPU time of this process and its live descendants, s."""
    total = 0.0
    for process in [psutil.Process()] + psutil.Process().children(recursive=True):
        try:
            times = process.cpu_times()
        except psutil.NoSuchProcess:
            continue
        total += times.user + times.system
    return total


def timed(stage) -> dict:
    cpu, wall = cpu_seconds(), time.perf_counter()
    stage()
    return {"wall_s": time.perf_counter() - wall, "cpu_s": cpu_seconds() - cpu}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=os.path.join(tempfile.gettempdir(),
                                                           "repro_results.pkl"))
    parser.add_argument("--duration", type=float, default=None,
                        help="s of each run when simulating the results [default: each "
                             "scenario's]")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--before", default="2a8f193", help="git revision of the 'before' code")
    parser.add_argument("--no-animation", action="store_true")
    parser.add_argument("--keep", help="write the last figures of each side into this folder")
    parser.add_argument("--json", help="write the figures as JSON to this file")
    args = parser.parse_args()
    grouped = nominal_results(Path(args.results), args.duration, args.jobs)
    first = next(iter(grouped))
    proposed = grouped[first][("observer-smc", "fapc+rpc")]
    old_figures = before_figures(args.before)
    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp())
    load = [os.getloadavg()[0]]
    best = {}

    def before():
        out = folder / "before"
        out.mkdir(parents=True, exist_ok=True)
        old_figures(grouped, out)
        if not args.no_animation:
            reproduction._animation(proposed, out / "animation.html")

    def after(jobs, name):
        out = folder / name
        out.mkdir(parents=True, exist_ok=True)
        animate = (None if args.no_animation else
                   functools.partial(reproduction._animation, proposed, out / "animation.html"))
        reproduction._figures(grouped, out, jobs, alongside=animate)

    sides = [("before", before), ("after", functools.partial(after, args.jobs, "after"))]
    if args.jobs > 1:  # the same code in this process alone: what the worker costs and saves
        sides.append(("after, serial", functools.partial(after, 1, "after_serial")))
    for repeat in range(args.repeats):
        for name, stage in sides:
            if name == "after" and args.jobs > 1:
                fresh_pool(args.jobs)  # (not timed)
            figures = timed(stage)
            print(f"repeat {repeat + 1} {name:13s}: {figures['wall_s']:6.2f} s wall, "
                  f"{figures['cpu_s']:6.2f} s CPU", flush=True)
            if name not in best or figures["wall_s"] < best[name]["wall_s"]:
                best[name] = figures
        load.append(os.getloadavg()[0])
    ratios = {key: best["after"][key] / best["before"][key] for key in ("wall_s", "cpu_s")}
    serial = best.get("after, serial")
    files = sorted(p.name for p in (folder / "after").glob("*.png"))
    print(f"best of {args.repeats}: before {best['before']['wall_s']:.2f} s wall / "
          f"{best['before']['cpu_s']:.2f} s CPU, after {best['after']['wall_s']:.2f} s wall / "
          f"{best['after']['cpu_s']:.2f} s CPU; after / before: wall {ratios['wall_s']:.2f}, "
          f"CPU {ratios['cpu_s']:.2f} ({len(files)} figures, animation "
          f"{'no' if args.no_animation else 'yes'}, jobs {args.jobs}, 1-min load "
          f"{min(load):.1f}-{max(load):.1f})")
    if serial is not None:
        print(f"after, serial (jobs 1): {serial['wall_s']:.2f} s wall / {serial['cpu_s']:.2f} s "
              f"CPU; the worker: wall x {best['after']['wall_s'] / serial['wall_s']:.2f}, "
              f"CPU x {best['after']['cpu_s'] / serial['cpu_s']:.2f}")
    if args.json:
        atomic_write_text(Path(args.json), json.dumps({
            "before_revision": args.before, "jobs": args.jobs, "repeats": args.repeats,
            "animation": not args.no_animation, "figures": files, "before": best["before"],
            "after": best["after"], "after_over_before": ratios, "after_serial": serial,
            "load_average_1min": load,
            "cpu_count": os.cpu_count()}, indent=2) + "\n")


if __name__ == "__main__":
    main()
