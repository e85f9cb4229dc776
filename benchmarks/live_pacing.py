"""The live loop on the wall clock over loopback: pacing, latency, lost and bad telemetry.

0. ``pacing_floor``: the pacing loop alone, no diagram and no sender: what the OS
   gives a 10 ms sleep-and-spin loop, per spin (the floor under the figures below).

Then four runs, each with the telemetry sender as a separate process (this script in
``--role sender``) replaying a drive (the built-in braking, lane-change and
slalom, repeated to ``--duration``) at 100 Hz:

1. ``in_process``: the live loop with the simulated plant in this process;
2. ``rig_sim``: the same with the plant in a second process (``stewart-fapc rig-sim``)
   behind the rig's UDP port set;
3. ``lost_telemetry``: the sender stops after ``--lost-after`` s; how long until the
   platform (the plant's true strokes) is at neutral and then parked, and the
   largest stroke;
4. ``bad_packets``: a stream of bad datagrams (random bytes, NaN, huge values,
   replayed sequence numbers, oversize) mixed into the good ones; every value the
   receiver held must be one of the good packets' (bit for bit).

Figures: tick lateness (start - due time) p50/p99/max, ticks later than one
period, compute time per tick, and the telemetry-to-valve-command latency
(the sender's send time of packet n to the end of the first tick that consumed
it, both on ``time.perf_counter_ns``, one clock for every process on Linux).
Targets (the issue): lateness p99 <= 1 ms and none later than one period;
latency p99 <= 20 ms; neutral within 0.5 s and parked within 3 s of the last
packet with no stroke past its limits; no bad packet reaching the controller.

    .venv/bin/python benchmarks/live_pacing.py [--duration 600] [--preset tuned]
        [--engine mujoco] [--feedforward inverse-dynamics|none|preset]
        [--cases in_process,rig_sim,lost_telemetry,bad_packets]
        [--json FILE] [--ticks-dir DIR]

``--duration 600`` is the issue's 10-minute drive (the default; 600 s for each of the
first two cases, about 25 minutes in all). The JSON is written (atomically) after every
case, with ``"complete": false`` and the cases still to run until the last, so a long
run that is stopped or fails keeps what it measured; a case that raises is recorded
with its error and the next one runs. ``--ticks-dir`` also keeps each paced run's
per-tick record (``CASE.ticks.npz``: due time, lateness, compute and CPU time,
involuntary context switches) for a later look at the late ticks.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _drive(duration: float):
    from stewart_fapc.cueing.vehicle import VehicleMotion, manoeuvre

    times, forces, rates, offset = [], [], [], 0.0
    names = ("braking", "lane-change", "slalom")
    k = 0
    while offset < duration + 1.0:
        motion = manoeuvre(names[k % 3])
        times.append(motion.times + offset)
        forces.append(motion.specific_force)
        rates.append(motion.angular_rate)
        offset = times[-1][-1] + 1e-3
        k += 1
    return VehicleMotion(np.concatenate(times), np.vstack(forces), np.vstack(rates), "drive")


# ---------------------------------------------------------------- the sender process

def sender(args) -> None:
    from stewart_fapc.live import packets
    from stewart_fapc.live.endpoints import UdpEndpoint, parse_address, sleep_until
    from stewart_fapc.live.replay import telemetry_samples

    target = parse_address(args.to)
    sequence, times, values = telemetry_samples(_drive(args.send_for), 100.0, args.send_for)
    rng = np.random.default_rng(0)
    log, bad = [], 0
    last = None
    with UdpEndpoint(peer=target) as endpoint:
        start = time.perf_counter_ns() + int(args.start_delay * 1e9)
        for n, t, row in zip(sequence, times, values):
            sleep_until(start + int(round(t * 1e9)))
            good = packets.encode(packets.TELEMETRY, int(n), float(t), row)
            if args.bad and last is not None:  # five bad datagrams before each good one
                for datagram in (rng.bytes(int(rng.integers(1, 300))),
                                 packets.encode(packets.TELEMETRY, 10**9 + int(n), 1e6,
                                                [np.nan, 0, 9.81, 0, 0, 0]),
                                 packets.encode(packets.TELEMETRY, 2 * 10**9 + int(n), 2e6,
                                                [1e12, 0, 9.81, 0, 0, 0]),
                                 last, b"\xff" * 4000):
                    endpoint.send(datagram)
                    bad += 1
            endpoint.send(good)
            log.append((int(n), time.perf_counter_ns()))
            last = good
    Path(args.log).write_text(json.dumps({"log": log, "bad": bad,
                                          "values": values[:len(log)].tolist()}))


def _start_sender(port, send_for, log_path, start_delay, bad=False):
    command = [sys.executable, __file__, "--role", "sender", "--to", f"udp://127.0.0.1:{port}",
               "--send-for", str(send_for), "--log", str(log_path),
               "--start-delay", str(start_delay)] + (["--bad"] if bad else [])
    return subprocess.Popen(command, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})


def _start_rig_sim(engine, realtime_priority=None, cpu=None):
    command = [sys.executable, "-c", "from stewart_fapc.cli.app import main; main()", "rig-sim",
               "--listen", "udp://127.0.0.1:0", "--scenario", "washout-braking", "--engine",
               engine, "--idle-timeout", "5"]
    if realtime_priority is not None:
        command += ["--realtime-priority", str(realtime_priority)]
    if cpu is not None:
        command += ["--cpu", str(cpu)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    line = process.stdout.readline()  # "rig-sim: listening on udp://127.0.0.1:PORT"
    if "listening on" not in line:
        process.kill()
        raise RuntimeError(f"rig-sim did not start: {line!r}")
    return process, int(line.rsplit(":", 1)[1])


# ---------------------------------------------------------------- the runs

def _scenario(args):
    from stewart_fapc.config import loader
    from stewart_fapc.config.variants import variant_scenario

    scenario = loader.load_scenario("washout-braking")
    scenario.plant.engine = args.engine
    scenario = variant_scenario(scenario, scenario.controller, scenario.compensator,
                                args.preset)
    if args.feedforward != "preset":  # as `live --feedforward` (its default: inverse-dynamics)
        scenario.control.feedforward = args.feedforward
    return scenario


def _run(args, case, duration, send_for, rig=False, bad=False):
    from stewart_fapc.live.diagram import build_live_loop
    from stewart_fapc.live.endpoints import UdpAddress, UdpEndpoint
    from stewart_fapc.live.rig import RigInterface
    from stewart_fapc.live.runner import run_live, telemetry_latency
    from stewart_fapc.live.supervisor_law import SupervisorParams

    scenario = _scenario(args)
    h = scenario.control.period
    rig_process = interface = link = strokes = None
    receiver = UdpEndpoint()
    if rig:
        rig_process, rig_port = _start_rig_sim(args.engine, args.realtime_priority, args.rig_cpu)
        link = UdpEndpoint(peer=UdpAddress("127.0.0.1", rig_port))
        g = scenario.geometry
        interface = RigInterface(link, h, (g.stroke_lower, g.stroke_upper))
        strokes = interface.connect(timeout=30.0)
    soft_start = 1.0
    loop = build_live_loop(scenario, receiver, rig=interface,
                           supervisor=SupervisorParams(period=h, soft_start_time=soft_start,
                                                       return_time=args.return_time))
    with tempfile.TemporaryDirectory() as folder:
        log_path = Path(folder) / "sender.json"
        # The sender starts its drive once the soft start is over (its imports take ~2 s).
        process = _start_sender(receiver.address.port, send_for, log_path, start_delay=3.0,
                                bad=bad)
        time.sleep(2.0 + soft_start)
        try:
            run = run_live(loop, duration, initial_stroke=strokes, spin=args.spin * 1e-3,
                           realtime_priority=args.realtime_priority, cpu=args.cpu)
        finally:
            process.wait(timeout=send_for + 60)
            receiver.close()
            if link is not None:
                link.close()
            if rig_process is not None:
                rig_process.wait(timeout=30)
        sent = json.loads(log_path.read_text())
    ticks = run.ticks
    latency = telemetry_latency(sent["log"], ticks)
    live = run.result.metrics["live"]
    row = {key: live[key] for key in ("ticks", "lateness_p50_ms", "lateness_p99_ms",
                                      "lateness_max_ms", "ticks_later_than_one_period",
                                      "compute_p50_ms", "compute_p99_ms", "compute_max_ms",
                                      "cpu_p50_ms", "cpu_p99_ms", "cpu_max_ms",
                                      "ticks_preempted", "late_ticks_preempted")}
    row.update({"latency_p50_ms": float(np.percentile(latency, 50) * 1e3) if len(latency) else None,
                "latency_p99_ms": float(np.percentile(latency, 99) * 1e3) if len(latency) else None,
                "latency_max_ms": float(np.max(latency) * 1e3) if len(latency) else None,
                "packets_sent": len(sent["log"]), "telemetry": live["telemetry"],
                "supervisor_interventions": live["supervisor_interventions"]})
    if rig:
        row["rig"] = live["rig"]
        row["rig_ticks_holding"] = int(np.sum(run.result["rig_status"][:, 0] != 0))
    if args.ticks_dir:
        Path(args.ticks_dir).mkdir(parents=True, exist_ok=True)
        np.savez_compressed(Path(args.ticks_dir) / f"{case}.ticks.npz",
                            **{name: getattr(ticks, name) for name in
                               ("due_ns", "lateness_s", "compute_s", "end_ns", "cpu_s",
                                "involuntary_switches", "telemetry_sequence")})
    return row, run, sent


def lost_telemetry(args) -> dict:
    """The sender stops; when is the platform at neutral, then parked?"""
    from stewart_fapc.live.supervisor_law import PARKED

    lost_after = args.lost_after
    row, run, sent = _run(args, "lost_telemetry", lost_after + 5.0, lost_after)
    result = run.result
    t = result.times("true_stroke")
    x = result["true_stroke"]
    sequence = result["telemetry_sequence"][:, 0]
    last = int(np.max(sequence))
    t_last = float(t[int(np.argmax(sequence == last))])  # the tick that read the last packet
    mode = result["supervisor_mode"][:, 0]
    after = t >= t_last
    tolerance = args.neutral_tolerance
    park_stroke = run_park_stroke(run)
    at_neutral = after & np.all(np.abs(x) < tolerance, axis=1) & (mode != PARKED)
    parked = after & np.all(np.abs(x - park_stroke) < tolerance, axis=1) & (mode == PARKED)
    g = _scenario(args).geometry

    def first(mask):
        # The first tick from which the condition holds for at least 0.1 s.
        hold = 10
        for i in np.flatnonzero(mask):
            if np.all(mask[i:i + hold]):
                return float(t[i] - t_last)
        return None

    row.update({"return_time_s": args.return_time,
                "neutral_tolerance_mm": tolerance * 1e3, "time_to_neutral_s": first(at_neutral),
                "time_to_parked_s": first(parked),
                "max_stroke_m": float(np.max(x)), "min_stroke_m": float(np.min(x)),
                "stroke_limits_m": [g.stroke_lower, g.stroke_upper],
                "stroke_within_limits": bool(np.all((x > g.stroke_lower) & (x < g.stroke_upper))),
                "interventions": [e.as_dict() for e in run.interventions
                                  if "watchdog" in e.reason or e.reason == "parked"]})
    return row


def run_park_stroke(run) -> float:
    """The parked stroke of every leg: stroke_lower + the supervisor's park_margin, m."""
    from stewart_fapc.live.supervisor_law import SupervisorParams

    return run.result.scenario.geometry.stroke_lower + SupervisorParams().park_margin


def bad_packets(args) -> dict:
    row, run, sent = _run(args, "bad_packets", args.bad_duration, args.bad_duration, bad=True)
    held = np.hstack([run.result["vehicle_specific_force"], run.result["vehicle_angular_rate"]])
    good = {tuple(v) for v in sent["values"]}
    good.add((0.0, 0.0, 9.81, 0.0, 0.0, 0.0))  # the receiver's value before any packet
    foreign = sum(tuple(v) not in good for v in held)
    row.update({"bad_sent": sent["bad"], "held_values_not_from_a_good_packet": int(foreign),
                "good_accepted": run.telemetry_counts["accepted"],
                "rejected_by_reason": {k: v for k, v in run.telemetry_counts.items()
                                       if k != "accepted" and v}})
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", default="benchmark", choices=("benchmark", "sender"))
    parser.add_argument("--duration", type=float, default=600.0, help="s of each paced run")
    parser.add_argument("--preset", default="tuned")
    parser.add_argument("--engine", default="mujoco")
    parser.add_argument("--lost-after", type=float, default=10.0)
    parser.add_argument("--neutral-tolerance", type=float, default=0.005, help="m")
    parser.add_argument("--bad-duration", type=float, default=10.0)
    parser.add_argument("--cases",
                        default="pacing_floor,in_process,rig_sim,lost_telemetry,bad_packets")
    parser.add_argument("--floor-duration", type=float, default=10.0,
                        help="s of the pacing_floor case per spin")
    parser.add_argument("--floor-spins", default="0,0.2,1,2",
                        help="ms of spin the pacing_floor case compares")
    parser.add_argument("--json", help="write the figures as JSON to this file (after every case)")
    parser.add_argument("--ticks-dir", help="keep each paced run's per-tick record here")
    parser.add_argument("--realtime-priority", type=int, default=None,
                        help="SCHED_FIFO priority of the loop and of rig-sim (run_live's "
                             "realtime_priority; needs root or ulimit -r) [normal scheduler]")
    parser.add_argument("--cpu", type=int, default=None, help="the loop's CPU [any]")
    parser.add_argument("--rig-cpu", type=int, default=None, help="rig-sim's CPU [any]")
    parser.add_argument("--spin", type=float, default=1.0,
                        help="ms of busy wait before each tick's due time (run_live's spin)")
    parser.add_argument("--return-time", type=float, default=0.39,
                        help="s of the supervisor's return to neutral on lost telemetry")
    # sender role
    parser.add_argument("--feedforward", default="inverse-dynamics",
                        choices=("inverse-dynamics", "none", "preset"),
                        help="the controller's feedforward, as live --feedforward")
    parser.add_argument("--to")
    parser.add_argument("--send-for", type=float)
    parser.add_argument("--log")
    parser.add_argument("--start-delay", type=float, default=0.0)
    parser.add_argument("--bad", action="store_true")
    args = parser.parse_args()
    if args.role == "sender":
        return sender(args)
    out = {"duration_s": args.duration, "preset": args.preset, "engine": args.engine,
           "period_ms": 10.0, "spin_ms": args.spin, "realtime_priority": args.realtime_priority,
           "cpu": args.cpu, "rig_cpu": args.rig_cpu, "return_time_s": args.return_time,
           "load_average": os.getloadavg(), "cpus": os.cpu_count(), "complete": False}
    cases = [case for case in args.cases.split(",") if case]
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        parser.error(f"--cases: unknown {unknown}; known: {list(CASES)}")
    for index, case in enumerate(cases):
        print(f"{case}: running ({time.strftime('%H:%M:%S')})", flush=True)
        try:
            out[case] = CASES[case](args)
        except Exception as error:  # recorded, and the next case runs  # noqa: BLE001
            out[case] = {"error": f"{type(error).__name__}: {error}"}
        out[case]["load_average_after"] = os.getloadavg()
        print(case, json.dumps(out[case]), flush=True)
        out["cases_to_run"] = cases[index + 1:]
        out["complete"] = index == len(cases) - 1
        if args.json:
            _write(args.json, out)


def _write(path, out) -> None:
    from stewart_fapc.files import atomic_write_text

    atomic_write_text(path, json.dumps(out, indent=2) + "\n")


def pacing_floor(args) -> dict:
    """The pacing loop alone (no diagram): what the OS gives a 10 ms sleep-and-spin loop
    for each spin of ``--floor-spins`` (ms), interleaved tick by tick (tick k uses spin
    k mod the number of spins, so every spin sees the same load) over ``--floor-duration``
    s; lateness as in the runner (start - due time), and the ticks with an involuntary
    context switch (a preemption while spinning; a late wake-up from the sleep is not one)."""
    import resource

    from stewart_fapc.live.endpoints import sleep_until

    spins = [float(x) for x in args.floor_spins.split(",")]
    period_ns, n = 10_000_000, int(round(args.floor_duration / 0.01))
    late, switched = np.zeros(n), np.zeros(n, dtype=np.int64)
    first = time.perf_counter_ns() + 50_000_000
    before = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw
    for k in range(n):
        deadline = first + k * period_ns
        sleep_until(deadline, int(round(spins[k % len(spins)] * 1e6)))
        late[k] = (time.perf_counter_ns() - deadline) * 1e-6
        now = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw
        switched[k], before = now - before, now
    out = {}
    for index, spin in enumerate(spins):
        mine, hit = late[index::len(spins)], switched[index::len(spins)]
        out[f"spin_{spin:g}_ms"] = {
            "ticks": len(mine), "lateness_p50_ms": float(np.percentile(mine, 50)),
            "lateness_p99_ms": float(np.percentile(mine, 99)),
            "lateness_max_ms": float(mine.max()),
            "ticks_later_than_1_ms": int(np.sum(mine > 1.0)),
            "ticks_preempted": int(np.sum(hit > 0))}
    return out


def _in_process(args) -> dict:
    return _run(args, "in_process", args.duration, args.duration + 1.0)[0]


def _rig_sim(args) -> dict:
    return _run(args, "rig_sim", args.duration, args.duration + 1.0, rig=True)[0]


CASES = {"pacing_floor": pacing_floor, "in_process": _in_process, "rig_sim": _rig_sim, "lost_telemetry": lost_telemetry,
         "bad_packets": bad_packets}

if __name__ == "__main__":
    main()
