"""The ``live``, ``telemetry-replay`` and ``rig-sim`` commands over loopback, short runs."""

import json
import socket
import threading
import time

import numpy as np
import pytest
from click.testing import CliRunner

from stewart_fapc.cli.app import main
from stewart_fapc.config import loader
from stewart_fapc.live import packets as p
from stewart_fapc.live.endpoints import UdpAddress, UdpEndpoint
from stewart_fapc.live.replay import load_drive, replay
from stewart_fapc.live.rig_sim import SimulatedRig, serve
from stewart_fapc.loop.results import load_signals

# What simulate writes for a closed loop, which a live run on the simulated plant writes too.
SIMULATE_SIGNALS = ("desired_stroke", "desired_rate", "desired_acceleration", "true_stroke",
                    "true_rate", "measured_stroke", "valve_command", "control_force",
                    "tracking_error", "platform_pose", "measured_pose", "plant_state",
                    "stroke_estimate", "perturbation_estimate", "desired_pose")


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _replay_in_background(port, seconds):
    stop = []
    thread = threading.Thread(target=lambda: replay(
        load_drive("braking"), UdpAddress("127.0.0.1", port), 100.0, duration=seconds,
        stop=lambda: bool(stop)))
    thread.start()
    return thread, stop


def _live(tmp_path, port, *extra):
    return CliRunner().invoke(main, [
        "live", "--scenario", "washout-braking", "--preset", "tuned", "--engine", "mujoco",
        "--telemetry", f"udp://127.0.0.1:{port}", "--duration", "2.0", "--soft-start", "0.5",
        "--out", str(tmp_path), *extra], catch_exceptions=False)


def test_live_on_a_short_replay_writes_what_simulate_writes(tmp_path):
    port = _free_port()
    thread, stop = _replay_in_background(port, 8.0)
    try:
        result = _live(tmp_path, port)
    finally:
        stop.append(True)
        thread.join(10.0)
    assert result.exit_code == 0, result.output
    for name in ("signals.npz", "signals.csv", "metrics.json", "scenario.yaml",
                 "interventions.json", "ticks.npz"):
        assert (tmp_path / name).is_file(), name
    signals = load_signals(tmp_path / "signals.npz")
    for name in SIMULATE_SIGNALS:
        assert name in signals, name
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert "max_peak_error_mm" in metrics and "per_actuator" in metrics
    assert metrics["feedforward"] == "inverse-dynamics"  # live's default
    assert "feedforward_force" in signals and "feedforward_pose_acceleration" in signals
    live = metrics["live"]
    assert live["telemetry"]["accepted"] > 50 and live["final_mode"] == 0  # parked at the end
    assert live["ticks"] == len(np.load(tmp_path / "ticks.npz")["lateness_s"])
    sequence = signals["telemetry_sequence"].values[:, 0]
    assert np.all(np.diff(sequence) >= 0) and sequence[-1] > 50  # it followed the replay
    reasons = [e["reason"] for e in json.loads((tmp_path / "interventions.json").read_text())]
    assert reasons[0].startswith("soft start") and reasons[-1] == "parked"
    assert "lateness p50" in result.output


def test_live_drives_rig_sim_over_loopback(tmp_path):
    scenario = loader.load_scenario("washout-braking")
    scenario.plant.engine = "mujoco"
    rig = SimulatedRig(scenario)
    bound, halt, counts = [], [], {}
    server = threading.Thread(target=lambda: counts.update(serve(
        rig, UdpAddress("127.0.0.1", 0), bound=bound.append, stop=lambda: bool(halt),
        idle_timeout=10.0, duration=60.0)))
    server.start()
    port = _free_port()
    replayer, stop = _replay_in_background(port, 8.0)
    try:
        for _ in range(500):
            if bound:
                break
            time.sleep(0.01)
        # rig-sim is a thread of this process here: give it time to answer on a loaded machine.
        result = _live(tmp_path, port, "--rig", f"udp://127.0.0.1:{bound[0].port}",
                       "--rig-wait", "200")
    finally:
        stop.append(True)
        halt.append(True)
        replayer.join(10.0)
        server.join(10.0)
    assert result.exit_code == 0, result.output
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["engine"] == "rig"
    rig_counts = metrics["live"]["rig"]["strokes"]
    assert rig_counts["accepted"] > 0.5 * metrics["live"]["ticks"]
    assert counts["accepted"] >= rig_counts["accepted"]
    signals = load_signals(tmp_path / "signals.npz")
    # Until the link first misses a tick (a loaded machine can delay rig-sim's thread past a
    # tick; then the command is held, and parked after 0.1 s, by design), the loop tracks.
    status = signals["rig_status"].values[:, 0]
    ok_until = int(np.argmax(status != 0)) if np.any(status != 0) else len(status)
    assert ok_until > 20
    assert np.max(np.abs(signals["tracking_error"].values[:ok_until])) < 0.02


def test_telemetry_replay_sends_the_drive():
    with UdpEndpoint() as receiver:
        result = CliRunner().invoke(main, ["telemetry-replay", "braking", "--to",
                                           str(receiver.address), "--rate", "100",
                                           "--duration", "0.2"])
        assert result.exit_code == 0, result.output
        assert receiver.wait(1.0)
        datagrams = receiver.receive()
    packets = [p.parse(d, p.TELEMETRY) for d, _ in datagrams]
    assert [packet.sequence for packet in packets] == list(range(21))
    assert packets[-1].time == pytest.approx(0.2)


@pytest.mark.parametrize("args, message", [
    (["live", "--telemetry", "udp://example.com:5000", "--out", "x"], "not an IPv4 address"),
    (["live", "--telemetry", "tcp://127.0.0.1:5000", "--out", "x"], "only udp://"),
    (["live", "--telemetry", "udp://127.0.0.1:99999", "--out", "x"], "port"),
    (["telemetry-replay", "no-such-drive.csv", "--to", "udp://127.0.0.1:9"], "no-such-drive"),
    (["rig-sim", "--listen", "udp://127.0.0.1:x"], "--listen"),
    (["live", "--telemetry", "udp://127.0.0.1:0", "--rig", "udp://10.1.2.3:9000", "--out", "x"],
     "--rig-bind"),
    (["live", "--telemetry", "udp://127.0.0.1:0", "--return-time", "-1", "--out", "x"],
     "supervisor.return_time"),
    (["live", "--telemetry", "udp://127.0.0.1:0", "--spin", "20", "--out", "x"], "spin"),
    (["live", "--telemetry", "udp://127.0.0.1:0", "--preset", "robust", "--feedforward", "none",
      "--out", "x"], "--feedforward none: the preset's control.payload_estimate"),
])
def test_bad_input_is_a_clear_error(args, message):
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2
    assert message in result.output
