"""The telemetry receiver block over loopback: ports, the held sample, rejections."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from stewart_fapc.live import packets as p
from stewart_fapc.live.endpoints import UdpEndpoint
from stewart_fapc.live.receiver import NEVER, TelemetryReceiver

H = 0.01
VALUES = np.array([-2.5, 0.75, 9.81, 0.01, -0.02, 0.125])


@pytest.fixture
def link():
    receiver = UdpEndpoint()
    sender = UdpEndpoint(peer=receiver.address)
    yield receiver, sender
    receiver.close()
    sender.close()


def _setup(endpoint):
    dut = TelemetryReceiver(endpoint, H, offset=1e-5)
    simulator = Simulator(dut)
    simulator.Initialize()
    return dut, simulator


def _outputs(dut, context):
    return {name: dut.GetOutputPort(name).Eval(context)
            for name in ("specific_force", "angular_rate", "telemetry_age", "telemetry_sequence")}


def test_ports_and_initial_outputs(link):
    dut, simulator = _setup(link[0])
    assert [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())] == [
        "specific_force", "angular_rate", "telemetry_age", "telemetry_sequence"]
    assert dut.num_input_ports() == 0
    out = _outputs(dut, simulator.get_context())
    np.testing.assert_array_equal(out["specific_force"], [0.0, 0.0, 9.81])
    np.testing.assert_array_equal(out["angular_rate"], np.zeros(3))
    assert out["telemetry_age"][0] == -NEVER and out["telemetry_sequence"][0] == -1


def test_holds_the_newest_valid_sample_bit_exactly_and_counts_the_rest(link):
    receiver, sender = link
    dut, simulator = _setup(receiver)
    sender.send(p.encode(p.TELEMETRY, 0, 0.0, VALUES * 0.5))
    sender.send(p.encode(p.TELEMETRY, 1, 0.01, VALUES))
    nan = VALUES.copy()
    nan[0] = math.nan
    sender.send(p.encode(p.TELEMETRY, 2, 0.02, nan))  # non-finite: never applied
    sender.send(p.encode(p.TELEMETRY, 3, 0.03, VALUES * 1e4))  # out of range
    sender.send(p.encode(p.TELEMETRY, 1, 0.01, VALUES * 0.25))  # replayed
    sender.send(bytes(range(72)))  # random bytes
    sender.send(b"x" * 2000)  # oversize
    assert receiver.wait(1.0)
    simulator.AdvanceTo(0.005)  # the poll at 1e-5 s read them all
    out = _outputs(dut, simulator.get_context())
    np.testing.assert_array_equal(np.concatenate([out["specific_force"], out["angular_rate"]]),
                                  VALUES)
    assert out["telemetry_sequence"][0] == 1
    assert out["telemetry_age"][0] == pytest.approx(0.005 - 1e-5)
    counts = dut.parser.counts.as_dict()
    assert counts["accepted"] == 2 and counts["non_finite"] == 1 and counts["out_of_range"] == 1
    assert counts["replayed"] == 1 and counts["magic"] == 1 and counts["oversize"] == 1
    assert [seq for seq, _ in dut.arrivals] == [0, 1]
    # Nothing new: the sample is held and ages.
    simulator.AdvanceTo(0.025)
    out = _outputs(dut, simulator.get_context())
    np.testing.assert_array_equal(out["specific_force"], VALUES[:3])
    assert out["telemetry_age"][0] == pytest.approx(0.025 - 1e-5)


def test_accepts_only_the_configured_peer(link):
    receiver, sender = link
    filtered = UdpEndpoint(peer=sender.address)
    stranger = UdpEndpoint(peer=filtered.address)
    try:
        dut, simulator = _setup(filtered)
        stranger.send(p.encode(p.TELEMETRY, 0, 0.0, VALUES))
        sender.send(p.encode(p.TELEMETRY, 5, 0.05, VALUES * 0.5), to=filtered.address)
        assert filtered.wait(1.0)
        simulator.AdvanceTo(0.005)
        counts = dut.parser.counts.as_dict()
        assert counts["peer"] == 1 and counts["accepted"] == 1
        assert _outputs(dut, simulator.get_context())["telemetry_sequence"][0] == 5
    finally:
        filtered.close()
        stranger.close()


def test_bad_offset_is_refused(link):
    with pytest.raises(ValueError, match="offset"):
        TelemetryReceiver(link[0], H, offset=H)


def test_a_poll_at_offset_zero_stamped_one_lead_later_gives_the_same_age(link):
    """The live diagram's receiver polls at t_{k-1} and stamps t_{k-1} + L: the age equals
    that of a receiver polling at t_{k-1} + L, bit for bit (k h + L is one double either way)."""
    receiver, sender = link
    lead = 1e-5
    ages = []
    for offset, stamp in ((lead, 0.0), (0.0, lead)):
        dut = TelemetryReceiver(receiver, H, offset=offset, stamp_lead=stamp)
        simulator = Simulator(dut)
        simulator.Initialize()
        context = simulator.get_context()
        simulator.AdvanceTo(0.5 * H)
        sender.send(p.encode(p.TELEMETRY, 0 if offset else 1, 0.01 if offset else 0.02, VALUES))
        assert receiver.wait(1.0)
        simulator.AdvanceTo(1.5 * H)  # the poll of t = h (+ L) reads it
        ages.append(float(dut.GetOutputPort("telemetry_age").Eval(context)[0]))
        np.testing.assert_array_equal(dut.GetOutputPort("specific_force").Eval(context),
                                      VALUES[:3])
    assert ages[0] == ages[1] == 1.5 * H - (H + lead)
    with pytest.raises(ValueError, match="stamp_lead"):
        TelemetryReceiver(receiver, H, stamp_lead=H)
