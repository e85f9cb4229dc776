"""CLI commands of the closed loop: ``simulate``, ``ablate``, ``reproduce``."""

from __future__ import annotations

import os

import click

from stewart_fapc.cli.common import (
    ANIMATION_HELP,
    COMPENSATORS,
    CONTROLLERS,
    DURATION_HELP,
    ENGINES,
    SCENARIO_HELP,
    SIMULATE_DEFAULT_SCENARIO,
    SIMULATE_SCENARIO_HELP,
    duration_source,
    engine_option,
    fail,
    load_variant,
)


@click.command("simulate")
@click.option("--scenario", "scenario_path", default=None, help=SIMULATE_SCENARIO_HELP)
@click.option("--controller", type=click.Choice(CONTROLLERS), default=None,
              help="override the scenario's controller")
@click.option("--compensator", type=click.Choice(COMPENSATORS), default=None,
              help="override the scenario's compensator")
@click.option("--preset", default=None, help="controller preset: default, paper, tuned or a YAML path")
@click.option("--duration", type=float, default=None, help=DURATION_HELP)
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="output folder")
@click.option("--no-figures", is_flag=True, help="skip the PNG figures")
@click.option("--animation", is_flag=True, help=ANIMATION_HELP)
@engine_option
def simulate_command(scenario_path, controller, compensator, preset, duration, out_dir, no_figures,
                     animation, engine):
    """Simulate one closed loop; write metrics.json, signals.npz/.csv, scenario.yaml, figures."""
    from stewart_fapc.config import schema
    from stewart_fapc.loop import trajectories
    from stewart_fapc.loop.simulation import SimulationError, simulate
    from stewart_fapc.platform import kinematics

    source = "" if scenario_path else " (the default; --scenario default: the paper's scheme)"
    scenario_path = scenario_path or SIMULATE_DEFAULT_SCENARIO
    try:
        scenario = load_variant(scenario_path, controller, compensator, preset, duration, engine)
        click.echo(f"simulate: scenario {scenario_path}{source}: {scenario.controller} + "
                   f"{scenario.compensator} ({scenario.preset}), "
                   f"{scenario.duration:g} s ({duration_source(duration, scenario_path)}), "
                   f"engine {scenario.plant.engine}")
        if animation:
            from stewart_fapc.views.animation import write_animation_html

            result = write_animation_html(scenario, os.path.join(out_dir, "animation.html")).result
        else:
            result = simulate(scenario)
    except (schema.ConfigError, kinematics.KinematicsError, trajectories.ReferenceError,
            SimulationError) as error:
        fail(error)
    for warning in result.metrics.get("warnings", []):  # the run's log (also in metrics.json)
        click.echo(f"warning: {warning}", err=True)
    paths = result.save(out_dir)
    if not no_figures:
        from stewart_fapc.views import plots

        plots.save_figure(plots.error_figure(result), os.path.join(out_dir, "errors.png"))
        plots.save_figure(plots.control_figure([result]), os.path.join(out_dir, "control.png"))
        if "stroke_estimate_error" in result:
            plots.save_figure(plots.estimate_error_figure(result),
                              os.path.join(out_dir, "estimate_errors.png"))
        if scenario.compensator != "none" and scenario.controller == "observer-smc":
            plots.save_figure(plots.perturbation_comparison_figure([result]),
                              os.path.join(out_dir, "perturbation.png"))
        if "perceived_specific_force" in result:  # a washout reference: what the driver feels
            from stewart_fapc.views import cueing_plots

            plots.save_figure(cueing_plots.perception_figure(result),
                              os.path.join(out_dir, "perception.png"))
    m = result.metrics
    click.echo(f"{scenario.controller} + {scenario.compensator} ({scenario.preset}), "
               f"{scenario.duration:g} s: peak |e| {m['max_peak_error_mm']:.3f} mm, settled RMS "
               f"{m['mean_settled_rms_error_mm']:.3f} mm, chattering {m['mean_chattering_N']:.1f} N, "
               f"real-time factor {m['real_time_factor']:.2f}")
    click.echo(f"wrote {', '.join(str(p) for p in paths.values())}"
               + (f", {os.path.join(out_dir, 'animation.html')}" if animation else ""))


@click.command("ablate")
@click.option("--scenario", "scenario_path", default=None, help=SCENARIO_HELP)
@click.option("--preset", "presets", multiple=True,
              help="preset(s) to run (repeatable) [default: the scenario's]")
@click.option("--duration", type=float, default=None, help=DURATION_HELP)
@click.option("--jobs", type=int, default=None,
              help="parallel processes [default: the machine's cores]; 1 runs in-process")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@engine_option
def ablate_command(scenario_path, presets, duration, jobs, out_dir, engine):
    """Every controller/compensator variant on one scenario: ablation.json/.csv and a figure."""
    from stewart_fapc.config import schema
    from stewart_fapc.loop import trajectories
    from stewart_fapc.platform import kinematics
    from stewart_fapc.studies import ablation
    from stewart_fapc.views import plots

    try:
        scenario = load_variant(scenario_path, duration=duration, engine=engine)
        jobs = (os.cpu_count() or 1) if jobs is None else jobs
        if jobs < 1:
            raise schema.ConfigError(f"--jobs: must be >= 1, got {jobs}")
        click.echo(f"ablate: {len(ablation.VARIANTS) * max(len(presets), 1)} runs of "
                   f"{scenario.duration:g} s ({duration_source(duration, scenario_path)}), "
                   f"engine {scenario.plant.engine}, {jobs} process{'es' if jobs != 1 else ''}")
        rows, _ = ablation.ablate(scenario, presets=presets or None, jobs=jobs)
    except (schema.ConfigError, kinematics.KinematicsError, trajectories.ReferenceError) as error:
        fail(error)
    paths = ablation.write_table(rows, out_dir)
    plots.save_figure(plots.ablation_figure(rows), os.path.join(out_dir, "ablation.png"))
    for row in rows:
        click.echo(f"{row['controller']:>17} {row['compensator']:>12} {row['preset']:>8}: peak "
                   f"{row['max_peak_error_mm']:8.3f} mm, settled RMS "
                   f"{row['mean_settled_rms_error_mm']:8.3f} mm, chattering "
                   f"{row['mean_chattering_N']:9.1f} N")
    click.echo(f"wrote {paths['json']}, {paths['csv']}")


@click.command("reproduce")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False))
@click.option("--duration", type=float, default=None,
              help="simulated time of every run, s [default: each scenario's duration]")
@click.option("--jobs", type=int, default=None, help="parallel processes [default: cores]")
@click.option("--scenario", "scenarios", multiple=True,
              help="scenario(s) [default: simulation, experiment-like, experiment-hydraulic]")
@click.option("--preset", "presets", multiple=True, help="preset(s) [default: default, paper and tuned]")
@click.option("--animation", is_flag=True,
              help=ANIMATION_HELP + "; re-simulates the proposed scheme (observer SMC + FAPC+RPC) "
                   "on the first scenario and preset")
@click.option("--engine", type=click.Choice(ENGINES), default=None,
              help="plant engine of every run [default: mujoco, the faster and more accurate "
                   "at its default step, README \"Speed\"]")
@click.option("--no-cross-check", is_flag=True,
              help="skip the proposed scheme's run on the other engine (claims.md's engine "
                   "cross-check)")
@click.option("--members", type=int, default=None,
              help="ensemble of a chaotic run that decides a claim: the nominal run and runs "
                   "with initial strokes offset by 1e-9 m (every run gets one such probe; 1: "
                   "single runs, no verdict about chaos) [default: 5]")
@click.option("--loop", type=click.Choice(["twin", "diagram"]), default="twin", show_default=True,
              help="how the MuJoCo runs are advanced: the diagram-free twin (stewart_fapc.loop.twin, "
                   "the same files bit for bit, about half the CPU time) or every run through "
                   "Drake's Simulator; the Drake cross-check always runs the diagram")
def reproduce_command(out_dir, duration, jobs, scenarios, presets, animation, engine,
                      no_cross_check, members, loop):
    """Paper figure analogues (Figs 11-28) and claims.md, every preset and scenario."""
    from stewart_fapc.config import loader, schema
    from stewart_fapc.studies import ensemble, reproduction

    members = ensemble.MEMBERS if members is None else members
    scenarios = scenarios or reproduction.SCENARIOS
    try:
        if members < 1:
            raise schema.ConfigError(f"--members: must be >= 1, got {members}")
        durations = sorted({loader.load_scenario(name).duration for name in scenarios})
        click.echo(f"reproduce: {len(scenarios)} scenario(s) x {len(presets or reproduction.PRESETS)}"
                   f" preset(s), " + (f"{duration:g} s runs (from --duration)" if duration is not None
                                      else f"{', '.join(f'{d:g}' for d in durations)} s runs (the "
                                           "scenarios' durations)")
                   + f", engine {engine or reproduction.ENGINE}, ensembles of {members}, "
                   + ("MuJoCo runs on the twin loop" if loop == "twin" else "every run on the diagram"))
        summary = reproduction.reproduce(
            out_dir, duration=duration, jobs=jobs or os.cpu_count() or 1,
            scenarios=scenarios, presets=presets or reproduction.PRESETS,
            engine=engine or reproduction.ENGINE, cross_check=not no_cross_check, members=members,
            animation=os.path.join(out_dir, "animation.html") if animation else None, loop=loop)
    except schema.ConfigError as error:
        fail(error)
    if animation and summary.get("animation") is None:  # (drawn by reproduce from its own run)
        from stewart_fapc.loop import trajectories
        from stewart_fapc.loop.simulation import SimulationError
        from stewart_fapc.platform import kinematics
        from stewart_fapc.config.variants import variant_scenario
        from stewart_fapc.views.animation import write_animation_html

        try:
            first = loader.load_scenario(scenarios[0])
            first.plant.engine = engine or reproduction.ENGINE
            proposed = variant_scenario(first, "observer-smc", "fapc+rpc",
                                        (presets or reproduction.PRESETS)[0])
            write_animation_html(proposed, os.path.join(out_dir, "animation.html"), duration)
        except (schema.ConfigError, kinematics.KinematicsError, trajectories.ReferenceError,
                SimulationError) as error:
            fail(error)
    if animation:
        click.echo(f"wrote {os.path.join(out_dir, 'animation.html')}")
    for (scenario, preset), claims in summary["claims"].items():
        held, fragile = sum(c.holds is True for c in claims), sum(c.fragile for c in claims)
        click.echo(f"{scenario} / {preset}: {held} of {len(claims)} claims hold"
                   + (f", {fragile} fragile" if fragile else ""))
    click.echo(f"wrote {os.path.join(out_dir, 'claims.md')} and figures in {out_dir}")
