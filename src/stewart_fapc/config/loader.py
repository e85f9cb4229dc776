"""Load and save scenarios and controller presets (YAML), validated.

Scenarios and presets are read and written with pydrake's ``yaml_load_typed``
/ ``yaml_dump_typed`` into the dataclasses of :mod:`stewart_fapc.config.schema`;
everything loaded is validated once (:mod:`stewart_fapc.config.validation`)
and a bad value raises :class:`~stewart_fapc.config.schema.ConfigError` naming
the field.

The default scenario lives in ``stewart_fapc/data/scenarios/default.yaml``;
controller presets (``default``, ``paper``, ``tuned``) in ``stewart_fapc/data/presets``.
A scenario names a preset; the preset's values fill ``control`` and any
``control:`` entries in the scenario YAML override them. A scenario's
``nominal_source`` (an ``identification.json``) is resolved here, in the
loader layer, by :func:`apply_identified_nominal`: reading a file is the loader's
job, and the identification JSON's reader
(:func:`stewart_fapc.identification.records.load_identification`, pure file and
numpy code that imports only ``config.schema``) is imported from where that
format is defined rather than parsed twice. This is the one import of ``config``
from a higher layer.
"""

import copy
import math
import os
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from stewart_fapc.config.schema import (
    MANOEUVRES,
    ConfigError,
    ControlParams,
    CsvPoseReference,
    Scenario,
    WashoutReference,
)
from stewart_fapc.config.validation import validate_control, validate_scenario
from stewart_fapc.files import atomic_write_text, data_path
from stewart_fapc.identification.records import load_identification


def default_scenario_path() -> Path:
    """Path of the shipped default scenario YAML."""
    return data_path("scenarios", "default.yaml")


SCENARIO_ALIASES = {"simulation": "default"}


def scenario_path(name_or_path) -> Path:
    """A YAML path, or the name of a shipped scenario: ``default`` (alias
    ``simulation``: ideal sensors, as the paper's §4 simulations) or
    ``experiment-like`` (sensor noise and quantisation, DAC, friction)."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return candidate
    name = SCENARIO_ALIASES.get(str(name_or_path), str(name_or_path))
    path = data_path("scenarios", f"{name}.yaml")
    if not path.is_file():
        known = sorted(p.stem for p in data_path("scenarios").glob("*.yaml")) + list(SCENARIO_ALIASES)
        raise ConfigError(f"scenario: no file {str(name_or_path)!r} and no shipped scenario of that "
                          f"name; shipped: {sorted(known)}")
    return path


def preset_path(name: str) -> Path:
    """Resolve a preset name (``default``, ``paper``, ``tuned``) or a path to a YAML file."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise ConfigError(f"preset: file {name!r} does not exist")
        return candidate
    path = data_path("presets", f"{name}.yaml")
    if not path.is_file():
        known = sorted(p.stem for p in data_path("presets").glob("*.yaml"))
        raise ConfigError(f"preset: unknown preset {name!r}; known: {known}")
    return path


def _load(schema, path: Path, defaults=None, what: str = ""):
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what or 'file'}: {str(path)!r} does not exist")
    try:
        return yaml_load_typed(schema=schema, filename=str(path), defaults=defaults)
    except ConfigError:
        raise
    except Exception as error:  # pydrake raises RuntimeError/ValueError/TypeError
        raise ConfigError(f"{path}: malformed {what or schema.__name__}: {error}") from error


# Parsed and validated presets by (file, its modification time and size): a reproduction
# builds a scenario per variant and preset (63), and each parse of a preset's YAML (pure
# Python) takes ~20 ms. Callers get a deep copy, so no caller sees another's changes.
_PRESETS: dict = {}


def load_preset(name: str = "default") -> ControlParams:
    """Load a controller preset by name or path, validated (parsed once per file version)."""
    path = preset_path(name).resolve()
    status = path.stat()
    key = (str(path), status.st_mtime_ns, status.st_size)
    if key not in _PRESETS:
        params = _load(ControlParams, path, defaults=ControlParams(), what="preset")
        validate_control(params, "control")
        _PRESETS[key] = params
    return copy.deepcopy(_PRESETS[key])


def load_scenario(path: str | os.PathLike | None = None) -> Scenario:
    """Load and validate a scenario; the repository default when ``path`` is None.

    ``path`` may also name a shipped scenario (see :func:`scenario_path`).

    The preset the scenario names supplies ``control``; ``control:`` entries in
    the file override single values of it.
    """
    path = default_scenario_path() if path is None else scenario_path(path)
    first = _load(Scenario, path, defaults=Scenario(), what="scenario")
    base = Scenario(preset=first.preset, control=load_preset(first.preset))
    scenario = _load(Scenario, path, defaults=base, what="scenario")
    reference = scenario.reference
    if isinstance(reference, CsvPoseReference) and reference.path:
        # A relative CSV path is relative to the scenario file.
        reference.path = str((path.parent / reference.path).resolve())
    if isinstance(reference, WashoutReference) and reference.vehicle and \
            reference.vehicle not in MANOEUVRES:
        reference.vehicle = str((path.parent / reference.vehicle).resolve())
    if isinstance(scenario.nominal_source, str) and scenario.nominal_source not in ("", "preset"):
        source = path.parent / scenario.nominal_source
        try:
            scenario = apply_identified_nominal(scenario, source.resolve())
        except ValueError as error:
            raise ConfigError(f"nominal_source: {error}") from None
    validate_scenario(scenario)
    return scenario


def save_scenario(scenario: Scenario, path: str | os.PathLike) -> None:
    """Write a scenario YAML atomically (temporary file, then rename)."""
    validate_scenario(scenario)
    atomic_write_text(path, yaml_dump_typed(scenario))



def apply_identified_nominal(scenario: Scenario, path: str | os.PathLike) -> Scenario:
    """A copy of ``scenario`` whose nominal model (Eq. 7, ``control.nominal``) is the
    identified M_n, C_n of ``path`` (an ``identification.json`` written by
    ``stewart-fapc identify``); ``nominal_source`` records the path. The
    controllers then run with the identified values instead of Table 1."""
    mass, damping, kp_ksv = load_identification(path)
    result = copy.deepcopy(scenario)
    result.control.nominal.mass = [float(v) for v in mass]
    result.control.nominal.damping = [float(v) for v in damping]
    if math.isfinite(kp_ksv):
        result.control.nominal.kp_ksv = kp_ksv
    result.nominal_source = str(path)
    return result
