"""The robustness study file: typed schema, validation, expansion into one sweep plan.

A study (``stewart_fapc/data/studies/robustness.yaml`` is the shipped one)
names a base scenario, a plant engine, the control schemes, the factors with
their levels and centre, the run durations and a design:

* ``ofat`` (one factor at a time): every factor's levels with every other
  factor at its centre. Points: 1 + sum(levels - 1) over the factors.
* ``grid``: the full factorial grid of the levels. Points: prod(levels).

Runs: points x schemes x durations x seeds, each a sweep run
(:mod:`stewart_fapc.studies.sweeps.spec`: the factor values are applied with
:func:`~stewart_fapc.studies.sweeps.spec.plan_sweep`, so a factor is any
``--vary`` field or derived factor, e.g. ``payload``, ``nominal_scale``,
``extra_delay_ticks``). A run that two points share (the centre of every OFAT
line) is one run. The ``quick`` section gives the ``--quick`` form: its
durations and, per factor, fewer levels (the others keep all of theirs).

Every field is checked when the file is loaded and every level when the
study is planned; :class:`RobustnessStudyError` names the field, e.g.
``factors[2].centre``.
"""

# No ``from __future__ import annotations``: yaml_load_typed reads the field types.
import dataclasses
import difflib
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

from stewart_fapc.config import loader
from stewart_fapc.config.schema import COMPENSATORS, CONTROLLERS, ENGINES, ConfigError
from stewart_fapc.files import data_path
from stewart_fapc.studies.robustness.references import reference_base, scheme_specs
from stewart_fapc.studies.sweeps.spec import (
    Factor,
    SweepPlan,
    SweepSpecError,
    plan_sweep,
    run_key,
)

DESIGNS = ("ofat", "grid")
FORMS = ("full", "quick")
# The column of the runs' duration in the sweep rows (a pseudo-factor of the plan).
DURATION = "duration_s"
# Pseudo-factors of the rows: the scheme's label, the reference's name, the ensemble offset.
SCHEME, REFERENCE, PERTURBATION = "scheme", "reference", "perturbation_m"
CENTRE_REFERENCE = "scenario"  # the reference name of a study without a reference factor
REFERENCE_TARGETS = ("rest", "point")  # ReferenceChoice.target


class RobustnessStudyError(ConfigError):
    """A robustness study file is invalid; the message names the field."""


@dataclass
class Scheme:
    """One control scheme: a controller, its compensator, and optionally a preset and options."""

    controller: str = "observer-smc"  # one of config.schema.CONTROLLERS
    compensator: str = "none"  # one of config.schema.COMPENSATORS ("none" for conventional-smc)
    # Controller preset (a shipped name or a YAML path, as the scenario's preset field);
    # "": the base scenario's.
    preset: str = ""
    # Control options: a sweep field -> its value as --vary text, e.g.
    # {control.feedforward: inverse-dynamics}; applied after the preset.
    options: dict[str, str] = field(default_factory=dict)
    # Name in the tables; "": from the controller, compensator, preset and options.
    label: str = ""
    # Relay runs (chattering at +-M_n K every tick: the paper preset, the TDC) are chaotic:
    # their numbers change with the last bit of the initial state. Each run of the scheme
    # is repeated from the initial pose moved in heave by each of these offsets, m (e.g.
    # [1.0e-9, -1.0e-9]); the tables give the min-max over the ensemble beside the value.
    ensemble: list[float] = field(default_factory=list)


@dataclass
class ReferenceChoice:
    """One level of the reference factor."""

    name: str = ""  # its name in the tables, e.g. "sine", "hold", "braking"
    # "scenario": the base scenario's reference; "hold": at rest at home (a motion cue with
    # no sine terms); else a shipped scenario name or a YAML path whose reference is taken
    # (e.g. washout-braking: the braking drive through the classical washout).
    source: str = "scenario"
    # Durations of its runs, s; empty: the study's (the form's) durations.
    durations: list[float] = field(default_factory=list)
    # Its target (studies.robustness.targets): "rest", |e| <= 1 mm for t >= 1 s (a reference
    # that ends at rest early: the hold, the braking drive), or "point", the target of every
    # point (peak <= 5 mm, settled RMS <= 1 mm, chattering <= 150 N: a fast move, e.g. the
    # fast return to neutral).
    target: str = "rest"


@dataclass
class StudyFactor:
    """One factor: a sweep field, its levels and its centre."""

    # A dotted scenario field of a number or a derived factor (sweep_spec.DERIVED).
    field: str = ""
    # Levels in the field's unit (SI: kg, m, V; ticks; a factor for nominal_scale).
    levels: list[float] = dataclasses.field(default_factory=list)
    # The centre level (one of levels): the other factors' OFAT lines hold this one here.
    centre: float = 0.0
    # Axis label of the figures and tables, with its display unit, e.g. "LVDT noise (µm)".
    label: str = ""
    # A level times display_scale is in the label's unit (1e6: m -> µm), -.
    display_scale: float = 1.0


@dataclass
class QuickForm:
    """The ``--quick`` form: shorter runs and fewer levels."""

    durations: list[float] = dataclasses.field(default_factory=lambda: [10.0])  # s
    # Levels per factor field (each list holds the factor's centre); absent: all of its levels.
    levels: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    # Durations per reference name (an empty list drops that reference from the quick
    # form); absent: the reference's own durations.
    references: dict[str, list[float]] = dataclasses.field(default_factory=dict)


@dataclass
class RobustnessStudy:
    """A robustness study: the file's top level."""

    # Base scenario: a shipped name (default, experiment-like) or a YAML path
    # (relative to the study file).
    scenario: str = "default"
    engine: str = "mujoco"  # plant engine of every run (config.schema.ENGINES)
    design: str = "ofat"  # one of DESIGNS
    durations: list[float] = field(default_factory=lambda: [10.0, 60.0])  # s per run
    seeds: int = 1  # seeds per run: sensors.seed + 0, 1, ... (they drive the sensor noise)
    schemes: list[Scheme] = field(default_factory=list)
    factors: list[StudyFactor] = field(default_factory=list)
    quick: QuickForm = field(default_factory=QuickForm)
    # The reference factor: the first is the centre (the OFAT lines of the factors run on
    # it); each other reference runs at the centre of every factor. Empty: the scenario's.
    references: list[ReferenceChoice] = field(default_factory=list)


@dataclass(frozen=True)
class StudyPlan:
    """A study expanded for one form: the runs and what the outputs need to read them."""

    form: str  # "full" or "quick"
    design: str  # one of DESIGNS
    scenario: str  # the base scenario as given
    schemes: tuple  # of (label, controller, compensator), the study's order
    factors: tuple  # of StudyFactor, with the form's levels
    durations: tuple  # s
    points: int  # design points per scheme and duration
    sweep: SweepPlan  # the distinct runs (values: controller, compensator, factors, duration_s)
    # The reference factor's names, centre first (("scenario",) without one), and the
    # relay schemes' ensemble offsets (label -> offsets, m).
    references: tuple = (CENTRE_REFERENCE,)
    ensembles: tuple = ()  # of (label, (offsets...))
    # Reference name -> its target ("rest" or "point", ReferenceChoice.target); the
    # centre's is the factors' point target.
    reference_targets: tuple = ()  # of (name, target)


def scheme_label(controller: str, compensator: str) -> str:
    """The name of a scheme in tables and figures (as views.plots.label)."""
    if controller == "conventional-smc":
        return "conventional SMC"
    if controller in ("adrc", "arc"):
        return controller.upper()
    return "observer SMC" if compensator == "none" else f"observer SMC + {compensator}"


def scheme_entry_label(scheme: Scheme) -> str:
    """A scheme entry's label: its own, else the controller and compensator's, with the
    preset and options when given (e.g. "observer SMC + fapc+rpc, preset robust")."""
    if scheme.label:
        return scheme.label
    extra = ([f"preset {scheme.preset}"] if scheme.preset else []) + \
        [f"{k.rsplit('.', 1)[-1]} {v}" for k, v in scheme.options.items()]
    return ", ".join([scheme_label(scheme.controller, scheme.compensator), *extra])


def study_path(name_or_path=None) -> Path:
    """A study YAML path, or the shipped study (``robustness``) when None."""
    if name_or_path is None or str(name_or_path) == "robustness":
        return data_path("studies", "robustness.yaml")
    return Path(name_or_path)


def study_name(path) -> str:
    """How the outputs name a study file: the shipped one by its place in the package."""
    if not path:
        return "(unnamed)"
    path = Path(path)
    if path.resolve() == study_path().resolve():
        return "stewart_fapc/data/studies/robustness.yaml (shipped)"
    return str(path)


def load_study(path=None) -> tuple[RobustnessStudy, Path]:
    """Load and check a study file (default: the shipped one); returns (study, its path)."""
    from pydrake.common.yaml import yaml_load_typed

    path = study_path(path)
    if not path.is_file():
        raise RobustnessStudyError(f"study: {str(path)!r} does not exist")
    try:
        study = yaml_load_typed(schema=RobustnessStudy, filename=str(path),
                                defaults=RobustnessStudy())
    except Exception as error:  # pydrake raises RuntimeError/ValueError/TypeError
        raise RobustnessStudyError(f"{path}: malformed robustness study: {error}") from None
    try:
        validate_study(study)
    except RobustnessStudyError as error:
        raise RobustnessStudyError(f"{path}: {error}") from None
    return study, path


def _numbers(values, name: str, positive: bool = False) -> None:
    if not values:
        raise RobustnessStudyError(f"{name}: give at least one value")
    for i, value in enumerate(values):
        if not math.isfinite(value) or (positive and value <= 0):
            raise RobustnessStudyError(f"{name}[{i}]: must be finite{' and > 0' if positive else ''}"
                                       f", got {value}")
    if len(set(values)) != len(values):
        raise RobustnessStudyError(f"{name}: a value is repeated in {list(values)}")


def _choice(value, choices, name: str) -> None:
    if value not in choices:
        raise RobustnessStudyError(f"{name}: unknown value {value!r}; choose one of {list(choices)}")


def validate_study(study: RobustnessStudy) -> None:
    """Check every field but the levels' validity on the scenario (:func:`plan_study` does that)."""
    _choice(study.engine, ENGINES, "engine")
    _choice(study.design, DESIGNS, "design")
    _numbers(study.durations, "durations", positive=True)
    if isinstance(study.seeds, bool) or study.seeds < 1:
        raise RobustnessStudyError(f"seeds: must be an integer >= 1, got {study.seeds}")
    if not study.schemes:
        raise RobustnessStudyError("schemes: give at least one {controller, compensator}")
    seen = set()
    for i, scheme in enumerate(study.schemes):
        _choice(scheme.controller, CONTROLLERS, f"schemes[{i}].controller")
        _choice(scheme.compensator, COMPENSATORS, f"schemes[{i}].compensator")
        if scheme.controller in ("conventional-smc", "adrc", "arc") \
                and scheme.compensator != "none":
            raise RobustnessStudyError(f"schemes[{i}].compensator: the "
                                       f"{scheme_label(scheme.controller, 'none')} has no "
                                       f"compensator; give none, got {scheme.compensator!r}")
        label = scheme_entry_label(scheme)
        if label in seen:
            raise RobustnessStudyError(f"schemes[{i}]: {label!r} is listed twice (give it "
                                       "another preset, options or label)")
        seen.add(label)
        for name in scheme.options:
            if name in ("controller", "compensator", "preset"):
                raise RobustnessStudyError(f"schemes[{i}].options.{name}: give it as the "
                                           f"scheme's {name} field")
        for j, offset in enumerate(scheme.ensemble):
            if not (math.isfinite(offset) and offset != 0.0 and abs(offset) <= 1e-3):
                raise RobustnessStudyError(f"schemes[{i}].ensemble[{j}]: an initial heave "
                                           f"offset must be non-zero and within 1 mm, got {offset}")
        if len(set(scheme.ensemble)) != len(scheme.ensemble):
            raise RobustnessStudyError(f"schemes[{i}].ensemble: an offset is repeated")
    if not study.factors:
        raise RobustnessStudyError("factors: give at least one factor")
    fields = []
    for i, factor in enumerate(study.factors):
        where = f"factors[{i}]"
        if not factor.field:
            raise RobustnessStudyError(f"{where}.field: give a scenario field or a derived factor")
        if factor.field in fields or factor.field == DURATION:
            raise RobustnessStudyError(f"{where}.field: {factor.field!r} is "
                                       + ("listed twice" if factor.field in fields else
                                          "reserved (the durations are 'durations')"))
        fields.append(factor.field)
        _numbers(factor.levels, f"{where}.levels")
        if factor.centre not in factor.levels:
            raise RobustnessStudyError(f"{where}.centre: {factor.centre} is not one of the levels "
                                       f"{list(factor.levels)}")
        if not (math.isfinite(factor.display_scale) and factor.display_scale > 0):
            raise RobustnessStudyError(f"{where}.display_scale: must be finite and > 0, got "
                                       f"{factor.display_scale}")
    _numbers(study.quick.durations, "quick.durations", positive=True)
    names = set()
    for i, reference in enumerate(study.references):
        where = f"references[{i}]"
        if not reference.name.strip():
            raise RobustnessStudyError(f"{where}.name: give each reference a name")
        if reference.name in names:
            raise RobustnessStudyError(f"{where}.name: {reference.name!r} is listed twice")
        names.add(reference.name)
        if not reference.source.strip():
            raise RobustnessStudyError(f"{where}.source: give scenario, hold or a scenario name")
        if reference.durations:
            _numbers(reference.durations, f"{where}.durations", positive=True)
        if reference.target not in REFERENCE_TARGETS:
            raise RobustnessStudyError(f"{where}.target: one of {list(REFERENCE_TARGETS)}, got "
                                       f"{reference.target!r}")
    for name, durations in study.quick.references.items():
        if name not in names:
            raise RobustnessStudyError(f"quick.references.{name}: not a reference of the study; "
                                       f"its references: {sorted(names)}")
        if durations:
            _numbers(durations, f"quick.references.{name}", positive=True)
    for name, levels in study.quick.levels.items():
        if name not in fields:
            close = difflib.get_close_matches(name, fields, n=1)
            raise RobustnessStudyError(f"quick.levels.{name}: not a factor of the study"
                                       + (f"; did you mean {close[0]!r}?" if close else
                                          f"; its factors: {fields}"))
        _numbers(levels, f"quick.levels.{name}")
        centre = study.factors[fields.index(name)].centre
        if centre not in levels:
            raise RobustnessStudyError(f"quick.levels.{name}: must hold the centre {centre}, got "
                                       f"{list(levels)}")


def _text(value: float) -> str:
    """A level as ``--vary`` text: integral values without a point (int fields read them)."""
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def _spec(field_name: str, values) -> str:
    return f"{field_name}={','.join(_text(v) for v in values)}"


def form_factors(study: RobustnessStudy, form: str) -> tuple:
    """The study's factors with the levels of ``form`` ("full" or "quick")."""
    _choice(form, FORMS, "form")
    if form == "full":
        return tuple(study.factors)
    return tuple(dataclasses.replace(f, levels=list(study.quick.levels.get(f.field, f.levels)))
                 for f in study.factors)


def design_lines(factors: tuple, design: str) -> list[list[str]]:
    """The ``--vary`` specs of each plan of the design: OFAT, one line per factor (the others
    at their centre); grid, one plan of every level."""
    if design == "grid":
        return [[_spec(f.field, f.levels) for f in factors]]
    return [[_spec(f.field, f.levels if f is varied else [f.centre]) for f in factors]
            for varied in factors]


def design_points(factors: tuple, design: str) -> int:
    """Distinct points of the design: 1 + sum(levels - 1) (OFAT) or prod(levels) (grid)."""
    if design == "grid":
        return math.prod(len(f.levels) for f in factors)
    return 1 + sum(len(f.levels) - 1 for f in factors)


def plan_study(study: RobustnessStudy, form: str = "full", engine: str | None = None,
               study_file=None) -> StudyPlan:
    """Expand a (checked) study into its distinct runs, each scenario validated.

    ``form``: "full" or "quick"; ``engine``: overrides the study's engine;
    ``study_file``: the file's path (a relative ``scenario`` path is relative to it).
    The factors' design runs on the centre reference; every other reference runs at the
    centre of all factors, for its own durations (or the form's). A scheme with an
    ``ensemble`` repeats each of its runs from the perturbed initial poses.
    Runs are ordered longest first (the workers finish together).
    """
    factors = form_factors(study, form)
    durations = tuple(float(d) for d in (study.durations if form == "full"
                                         else study.quick.durations))
    scenario = study.scenario
    if study_file is not None and scenario.endswith((".yaml", ".yml")):
        scenario = str((Path(study_file).parent / scenario).resolve())
    base = loader.load_scenario(scenario)
    engine = engine or study.engine
    references = list(study.references) or [ReferenceChoice(CENTRE_REFERENCE, "scenario")]
    centre_specs = [[_spec(f.field, [f.centre]) for f in factors]]
    jobs = []  # (duration, scheme, specs, reference)
    for i, reference in enumerate(references):
        lines = design_lines(factors, study.design) if i == 0 else centre_specs
        own = reference.durations
        if form == "quick" and reference.name in study.quick.references:
            own = study.quick.references[reference.name]
            if not own:
                continue
        for duration in [float(d) for d in own] or durations:
            jobs += [(duration, scheme, specs, reference)
                     for scheme in study.schemes for specs in lines]
    jobs.sort(key=lambda job: -job[0])
    try:
        bases = {r.name: reference_base(base, r, study_file) for r in references}
    except ConfigError as error:
        raise RobustnessStudyError(str(error)) from None
    distinct, owner = {}, {}
    for duration, scheme, specs, reference in jobs:
        label = scheme_entry_label(scheme)
        try:
            # The scheme's controller and compensator set together on the base (a sweep spec
            # is checked alone, and ADRC with the base's compensator is refused).
            scheme_base = dataclasses.replace(bases[reference.name], controller=scheme.controller,
                                              compensator=scheme.compensator)
            plan = plan_sweep(scheme_base, scheme_specs(scheme)[2:] + specs,
                              seeds=study.seeds, duration=duration, engine=engine)
        except SweepSpecError as error:
            raise RobustnessStudyError(f"schemes ({label}), reference {reference.name}: "
                                       + _name_the_factor(str(error), study, form)) from None
        for run, offset in itertools.product(plan.runs, [0.0, *scheme.ensemble]):
            key = run.key if offset == 0.0 else run_key(
                run.scenario_yaml + f"# initial heave offset, m: {offset!r}\n", duration)
            if owner.setdefault(key, label) != label:
                raise RobustnessStudyError(f"schemes: {owner[key]!r} and {label!r} run the same "
                                           "scenario; drop one of them")
            values = {"controller": scheme.controller, "compensator": scheme.compensator,
                      **{k: v for k, v in run.values.items() if k in {f.field for f in factors}},
                      SCHEME: label, REFERENCE: reference.name, PERTURBATION: offset,
                      DURATION: duration}
            distinct.setdefault(key, dataclasses.replace(run, key=key, values=values,
                                                         initial_offset=offset))
    labels = tuple(scheme_entry_label(s) for s in study.schemes)
    sweep_factors = (Factor(SCHEME, labels, "schemes"),
                     Factor("controller", tuple(dict.fromkeys(s.controller for s in study.schemes)),
                            "schemes"),
                     Factor("compensator", tuple(dict.fromkeys(s.compensator
                                                               for s in study.schemes)), "schemes"),
                     *(Factor(f.field, tuple(f.levels), _spec(f.field, f.levels)) for f in factors),
                     Factor(REFERENCE, tuple(r.name for r in references), "references"),
                     Factor(PERTURBATION, (0.0,), "ensembles"),
                     Factor(DURATION, durations, "durations"))
    sweep = SweepPlan(factors=sweep_factors, seeds=plan.seeds, duration=None, engine=engine,
                      runs=tuple(distinct.values()))
    schemes = tuple((label, s.controller, s.compensator) for label, s in zip(labels, study.schemes))
    return StudyPlan(form=form, design=study.design, scenario=study.scenario, schemes=schemes,
                     factors=factors, durations=durations,
                     points=design_points(factors, study.design), sweep=sweep,
                     references=tuple(r.name for r in references),
                     ensembles=tuple((scheme_entry_label(s), tuple(s.ensemble))
                                     for s in study.schemes if s.ensemble),
                     reference_targets=tuple((r.name, r.target) for r in references[1:]))


def _name_the_factor(message: str, study: RobustnessStudy, form: str) -> str:
    """A sweep error as a study error naming the levels' field (``factors[i].levels``, or
    ``quick.levels.FIELD`` when the quick form's levels are at fault)."""
    for i, factor in enumerate(study.factors):
        if f"--vary '{factor.field}=" in message:
            if form == "quick" and factor.field in study.quick.levels:
                return f"quick.levels.{factor.field}: {message}"
            return f"factors[{i}].levels ({factor.field}): {message}"
    return message
