"""Configuration: defaults, presets, overrides and errors that name the field."""

import numpy as np
import pytest

from stewart_fapc import files
from stewart_fapc.config import loader, schema, validation
from tests.conftest import plain_fan


@pytest.fixture
def write(tmp_path):
    def _write(text, name="scenario.yaml"):
        path = tmp_path / name
        path.write_text(text)
        return path

    return _write


def test_default_scenario_loads_and_matches_dataclass_defaults():
    scenario = loader.load_scenario()
    assert scenario.inertia.payload_mass == 500.0
    np.testing.assert_allclose(scenario.geometry.base_joints, schema.Geometry().base_joints, atol=1e-9)
    np.testing.assert_allclose(
        scenario.geometry.platform_joints, schema.Geometry().platform_joints, atol=1e-9
    )
    assert scenario.control.smc.eps_c == 0.5  # the default preset's stabilised layer


def test_presets_differ_only_where_documented():
    paper, default = loader.load_preset("paper"), loader.load_preset("default")
    assert paper.smc.eps_c == 0.02 and default.smc.eps_c == 0.5
    assert (paper.observer.k1, paper.observer.k2, paper.observer.alpha1, paper.observer.alpha2) == (
        0.12, 2.4, 3.0, 5.0)
    assert paper.observer.eps_o == 0.002 and (paper.smc.c, paper.smc.K) == (20.0, 50.0)
    assert (paper.fan.gamma, paper.fan.omega1, paper.fan.omega2) == (0.95, 100.0, 100.0)
    assert paper.period == 0.01
    default.smc.eps_c = paper.smc.eps_c
    # The FAN's robust adaptation (issue 18, marked CHANGED in the preset).
    assert (default.fan.projection, default.fan.leakage) == ("ball", "switching-sigma")
    assert (paper.fan.projection, paper.fan.leakage) == ("box", "none")
    plain_fan(default)
    assert default == paper


def test_preset_named_in_scenario_with_override(write):
    path = write("preset: paper\ncontrol:\n  smc:\n    K: 40.0\n")
    scenario = loader.load_scenario(path)
    assert scenario.control.smc.eps_c == 0.02  # from the paper preset
    assert scenario.control.smc.K == 40.0  # overridden
    assert scenario.control.observer.k2 == 2.4


def test_save_and_load_round_trip(tmp_path):
    scenario = loader.load_scenario()
    scenario.compensator = "tdc"
    path = tmp_path / "out" / "s.yaml"
    loader.save_scenario(scenario, path)
    assert loader.load_scenario(path) == scenario
    assert not list(path.parent.glob(".*.tmp"))  # atomic write left no temporary


@pytest.mark.parametrize(
    "text, field",
    [
        ("inertia:\n  payload_mass: -3.0\n", "inertia.payload_mass"),
        ("inertia:\n  payload_mass: 0.0\n", "inertia.payload_inertia"),
        ("inertia:\n  payload_inertia: [1.0, -1.0, 1.0]\n", "inertia.payload_inertia"),
        ("inertia:\n  frame_inertia: [1.0, 1.0, 0.0]\n", "inertia.frame_inertia"),
        ("inertia:\n  rod_mass: 0.0\n", "inertia.rod_mass"),
        ("inertia:\n  payload_mas: 3.0\n", "payload_mas"),
        ("geometry:\n  base_joints: [[1, 2, 3]]\n", "geometry.base_joints"),
        ("geometry:\n  stroke_lower: 0.3\n", "geometry.stroke_lower"),
        ("geometry:\n  stroke_lower: -0.1\n  stroke_upper: -0.2\n", "geometry.stroke_lower"),
        ("plant:\n  time_step: .nan\n", "plant.time_step"),
        ("actuator:\n  valve_limit: .inf\n", "actuator.valve_limit"),
        ("compensator: foo\n", "compensator"),
        ("controller: pid\n", "controller"),
        ("preset: nonexistent\n", "preset"),
        ("control:\n  nominal:\n    mass: [1.0, 2.0]\n", "control.nominal.mass"),
        ("control:\n  smc:\n    form: literal\n", "control.smc.form"),
        ("actuator:\n  model: nonlinear\n", "actuator.model"),
        ("actuator:\n  servo_valve:\n    bulk_modulus: -1.0e9\n", "actuator.servo_valve.bulk_modulus"),
        ("actuator:\n  servo_valve:\n    supply_pressure: 1.0e5\n    tank_pressure: 2.0e5\n",
         "actuator.servo_valve.supply_pressure"),
        ("actuator:\n  servo_valve:\n    area_b: 0.0\n", "actuator.servo_valve.area_b"),
        ("actuator:\n  servo_valve:\n    leakage_coefficient: -1.0e-12\n",
         "actuator.servo_valve.leakage_coefficient"),
        ("actuator:\n  servo_valve:\n    spool_frequency: .nan\n", "actuator.servo_valve.spool_frequency"),
        ("actuator:\n  servo_valve:\n    bulk_modulu: 1.0e9\n", "bulk_modulu"),
        ("inertia: [\n", "malformed"),
        ("inertia:\n  payload_mass: heavy\n", "malformed"),
    ],
)
def test_bad_values_raise_naming_the_field(write, text, field):
    with pytest.raises(schema.ConfigError, match=field.replace("+", r"\+").replace(".", r"\.")):
        loader.load_scenario(write(text))


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(schema.ConfigError, match="does not exist"):
        loader.load_scenario(tmp_path / "nope.yaml")


def test_sdf_is_found_through_the_package():
    assert files.sdf_path().is_file()


def test_shipped_scenarios_by_name():
    experiment = loader.load_scenario("experiment-like")
    assert experiment.sensors.stroke_noise > 0 and experiment.sensors.dac_resolution > 0
    assert loader.load_scenario("simulation") == loader.load_scenario()
    with pytest.raises(schema.ConfigError, match="shipped scenario"):
        loader.load_scenario("no-such-scenario")


def test_atomic_writes_make_ordinary_readable_files(tmp_path):
    import os
    import stat

    path = files.atomic_write_text(tmp_path / "a" / "b.txt", "hello")
    assert path.read_text() == "hello"
    assert os.stat(path).st_mode & stat.S_IRGRP  # not mkstemp's 0600
    assert [p.name for p in path.parent.iterdir()] == ["b.txt"]


@pytest.mark.parametrize("text, message", [
    ("sensors:\n  delay_ticks: -1\n", "sensors.delay_ticks: must be a non-negative integer"),
    ("sensors:\n  delay_ticks: 1.5\n", "malformed scenario: Expected a <class 'int'> value for 'delay_ticks'"),
    ("reference: !CsvPoseReference\n  path: p.csv\n  hold_last: maybe\n", "malformed"),
])
def test_bad_delay_and_hold_last_raise_naming_the_field(write, text, message):
    with pytest.raises(schema.ConfigError, match=message.replace(".", r"\.")):
        loader.load_scenario(write(text))


def test_delay_ticks_and_hold_last_load():
    scenario = schema.Scenario(sensors=schema.SensorConfig(delay_ticks=2),
                               reference=schema.CsvPoseReference(path="p.csv", hold_last=True))
    validation.validate_scenario(scenario)
    assert schema.SensorConfig().delay_ticks == 0 and schema.CsvPoseReference().hold_last is False
    scenario.reference.hold_last = "yes"
    with pytest.raises(schema.ConfigError, match="reference.hold_last: expected true or false"):
        validation.validate_scenario(scenario)


def test_servo_valve_scenario_switches_with_one_field(write):
    scenario = loader.load_scenario(write("actuator:\n  model: servo-valve\n"
                                          "  servo_valve:\n    bulk_modulus: 1.4e9\n"))
    assert scenario.actuator.model == "servo-valve"
    assert scenario.actuator.servo_valve.bulk_modulus == 1.4e9
    assert scenario.actuator.servo_valve.supply_pressure == schema.ServoValveParams().supply_pressure
    default = loader.load_scenario()
    assert default.actuator.model == "linear" and default.actuator.servo_valve == schema.ServoValveParams()


@pytest.mark.parametrize("engine, model, step, integrator", [
    ("drake", "linear", 5e-4, "rk4"), ("mujoco", "linear", 5e-3, "rk4"),
    ("drake", "servo-valve", 5e-4, "euler"), ("mujoco", "servo-valve", 1e-3, "euler"),
])
def test_the_plant_step_and_integrator_default_per_engine_and_actuator_law(write, engine, model,
                                                                          step, integrator):
    scenario = loader.load_scenario(write(f"plant:\n  engine: {engine}\nactuator:\n  model: {model}\n"))
    assert schema.plant_time_step(scenario) == step
    assert schema.plant_integrator(scenario) == integrator
    # An explicit value wins over the default, and is validated against the control period.
    scenario.plant.time_step, scenario.plant.integrator = 2e-3, "implicitfast"
    assert schema.plant_time_step(scenario) == 2e-3
    assert schema.plant_integrator(scenario) == "implicitfast"
    scenario.plant.time_step = 3e-3
    with pytest.raises(schema.ConfigError, match="plant.time_step"):
        validation.validate_scenario(scenario)


def test_a_loaded_preset_is_a_copy_and_a_changed_file_is_read_again(tmp_path):
    first = loader.load_preset("default")
    first.smc.eps_c = 123.0  # a caller's change is its own
    assert loader.load_preset("default").smc.eps_c == 0.5
    path = tmp_path / "mine.yaml"
    text = loader.preset_path("default").read_text()
    path.write_text(text)
    assert loader.load_preset(str(path)).smc.eps_c == 0.5
    assert "eps_c: 0.5" in text
    path.write_text(text.replace("eps_c: 0.5", "eps_c: 0.25"))  # another size: a new version
    assert loader.load_preset(str(path)).smc.eps_c == 0.25
