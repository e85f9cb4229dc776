"""control.payload_estimate: default off, YAML, errors naming the field."""

import copy

import pytest

from stewart_fapc.config import loader, schema, validation
from stewart_fapc.config.schema import ConfigError


def test_the_default_is_off_in_every_shipped_preset():
    for name in ("default", "paper", "tuned"):
        params = loader.load_preset(name).payload_estimate
        assert params.method == "none" and params.initial_mass is None
        assert params.acceleration_scale is None


def test_the_robust_preset_normalises_its_estimate_by_a_tenth_of_gravity():
    params = loader.load_preset("robust").payload_estimate
    assert (params.method, params.acceleration_scale) == ("gradient", 0.981)


def test_a_scenario_file_turns_it_on(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("control:\n  feedforward: inverse-dynamics\n"
                    "  payload_estimate: {method: gradient, time_constant: 0.4,"
                    " mass_bounds: [0.0, 1500.0], initial_mass: 800.0}\n")
    p = loader.load_scenario(path).control.payload_estimate
    assert (p.method, p.time_constant, p.mass_bounds, p.initial_mass) == (
        "gradient", 0.4, [0.0, 1500.0], 800.0)


def _on(c):
    c.feedforward = "inverse-dynamics"
    c.payload_estimate.method = "gradient"


@pytest.mark.parametrize("edit, message", [
    (lambda c: setattr(c.payload_estimate, "method", "kalman"),
     r"control.payload_estimate.method: unknown value 'kalman'"),
    (lambda c: setattr(c.payload_estimate, "method", "gradient"),
     r"control.payload_estimate.method: 'gradient' feeds the feedforward; it needs "
     r"control.feedforward 'inverse-dynamics'"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "time_constant", 0.0)),
     r"control.payload_estimate.time_constant: must be > 0"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "time_constant", 0.005)),
     r"control.payload_estimate.time_constant: must be >= the control period 0.01 s"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "mass_bounds", [900.0, 100.0])),
     r"control.payload_estimate.mass_bounds: need 0 <= m_min <= m_max"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "mass_bounds", [0.0])),
     r"control.payload_estimate.mass_bounds"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "initial_mass", 3000.0)),
     r"control.payload_estimate.initial_mass: 3000.0 kg .* is outside mass_bounds"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "acceleration_scale", 0.0)),
     r"control.payload_estimate.acceleration_scale: must be > 0"),
    (lambda c: (_on(c), setattr(c.payload_estimate, "acceleration_scale", float("nan"))),
     r"control.payload_estimate.acceleration_scale"),
])
def test_bad_values_are_named(edit, message):
    scenario = copy.deepcopy(schema.Scenario())
    edit(scenario.control)
    with pytest.raises(ConfigError, match=message):
        validation.validate_scenario(scenario)
