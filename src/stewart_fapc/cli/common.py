"""Helpers shared by the CLI command modules (no Drake import at module level)."""

from __future__ import annotations

import sys

import click

SCENARIO_HELP = ("scenario YAML, or a shipped name: default (= simulation), experiment-like "
                 "[default: default]")
# `simulate` runs the scheme that holds the whole envelope unless told otherwise (issue 18: a
# default must hold still and track the braking drive within 1 mm; the paper's FAPC+RPC on the
# `default` scenario misses the braking drive by 1.7 mm, docs/robustness_study.md).
SIMULATE_DEFAULT_SCENARIO = "robust"
SIMULATE_SCENARIO_HELP = ("scenario YAML, or a shipped name: robust (ARC + feedforward, predictor "
                          "and payload estimate: the scheme that holds the envelope), default "
                          "(= simulation, the paper's observer SMC + FAPC+RPC), experiment-like, "
                          "... [default: robust]")


def fail(error: Exception) -> None:
    """Print ``error: ...`` on stderr and exit with status 2."""
    click.echo(f"error: {error}", err=True)
    sys.exit(2)


def load_variant(scenario_path, controller=None, compensator=None, preset=None, duration=None,
                 engine=None):
    """Load a scenario and apply the command line's controller, compensator, preset, duration (s)
    and engine.
    """
    from stewart_fapc.config import loader
    from stewart_fapc.config.variants import variant_scenario

    scenario = loader.load_scenario(scenario_path)
    if duration is not None:
        scenario.duration = float(duration)
    if engine is not None:
        scenario.plant.engine = engine
    if controller in ("adrc", "arc") and compensator is None:
        compensator = "none"  # the baselines take none (the scenario's is for its controller)
    return variant_scenario(scenario, controller or scenario.controller,
                                     compensator or scenario.compensator, preset)


DURATION_HELP = "simulated time, s [default: the scenario's duration]"


def duration_source(duration, scenario_path=None) -> str:
    """Where a run's duration comes from, for a command's start message: --duration
    (``duration`` given) or the scenario's own ``duration``."""
    if duration is not None:
        return "from --duration"
    return f"the duration of scenario {scenario_path or 'default'}"


ANIMATION_HELP = ("also write animation.html: a self-contained 3D replay of the run (Meshcat, "
                  "opens offline in any browser; ~2.3 MB + ~0.05 MB per simulated s)")

# Kept literal so that --help needs no Drake import; a test checks them against config.
CONTROLLERS = ("observer-smc", "conventional-smc", "adrc", "arc")
COMPENSATORS = ("none", "fapc", "rpc", "fapc+rpc", "tdc", "tdc-literal")
ENGINES = ("drake", "mujoco")
ENGINE_HELP = ("plant engine: drake (the MultibodyPlant of the SDF) or mujoco (the MJCF of the "
               "same model) [default: the scenario's plant.engine]")


def engine_option(function):
    """The ``--engine`` option of the commands that simulate the plant."""
    return click.option("--engine", type=click.Choice(ENGINES), default=None,
                        help=ENGINE_HELP)(function)
