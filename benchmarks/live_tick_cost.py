"""The live tick's CPU cost, per block: where a 10 ms tick of ``stewart-fapc live`` goes.

The live diagram of ``benchmarks/live_pacing.py`` (``washout-braking``, ``--preset tuned``,
the ``live`` default feedforward ``inverse-dynamics``, MuJoCo, a 1 s soft start) stepped tick
by tick **without pacing**, the telemetry replayed over loopback (one packet of the
benchmark's drive per tick, sent from this process and awaited, bounded, before the tick):
``--drive`` s of drive, then ``--silence`` s without packets (the watchdog's return to
neutral), then the run request 0 (the park). Each tick is the runner's
``simulator.AdvanceTo(k h - L/8)``, timed with the thread's CPU clock
(``time.thread_time_ns``), so a preemption on a loaded machine does not count; the
collector is paused during the ticks, as the runner does. Unpaced ticks run with warm caches:
a paced tick (a 6-8 ms sleep before it) costs more (docs/live.md).

Two passes over the same ticks, each on a fresh diagram:

1. ``plain``: the tick's CPU time as the runner measures it, p50/p99/max, over all ticks
   and by supervisor phase (``soft_start``, ``running`` with fresh telemetry,
   ``return`` (running, telemetry stale), ``parking``);
2. ``by_block``: every Python callback of the diagram's LeafSystems (update events, output
   ports, cache entries; wrapped at class level before the diagram is built) timed with
   the same clock, **exclusive** of the callbacks it triggers (a port it evaluates), summed
   per block per tick (on ``perf_counter_ns``: the CPU clock costs 2.5 us a call here):
   ``receiver``, ``washout`` (its Python blocks; its linear filters are
   Drake's C++ primitives, counted in ``drake`` or in the block whose input pulls them:
   the supervisor's cue), ``supervisor``, ``pose_reference``,
   ``feedforward``, ``controller``, ``plant`` (MuJoCo's steps included); ``drake`` is the
   rest of the tick (the simulator's event handling, the C++ primitives, the log sink, the
   C++/Python transitions, the wrappers' own cost). p50/p99/max per block per tick; the
   wrappers add a little (compare its ``total_cpu`` with the plain pass).

Optionally (``--profile N``) cProfile's top functions by own time over N running ticks
(a third fresh diagram; the profiler's overhead inflates Python's share).

    PYTHONPATH=src nice -n 10 .venv/bin/python benchmarks/live_tick_cost.py \\
        [--drive 10] [--silence 0.5] [--park 1.0] [--profile 300] [--json FILE]

Bounded: about (1 + drive + silence + park) s of simulated time per pass, each tick's
packet awaited at most 1 s; a few seconds of CPU per pass.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import json
import os
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

H = 0.01
SOFT_START = 1.0
# Block of each LeafSystem class of the live diagram (its Python callbacks).
BLOCKS = {"TelemetryReceiver": "receiver", "TiltAngles": "washout", "RateLimiter": "washout",
          "HeadCentredPose": "washout", "SafetySupervisor": "supervisor",
          "PoseReference": "pose_reference", "LiveFeedforward": "feedforward",
          "DigitalController": "controller", "MujocoPlatform": "plant",
          "DrakePlatform": "plant", "RigInterface": "rig"}
PHASES = ("soft_start", "running", "return", "parking")
BOUNDARY_LEAD = 1e-5 / 8  # s: tick k advances to k h - this (the runner's)


def scenario_of(preset: str, feedforward: str, engine: str):
    """As ``live_pacing._scenario``: washout-braking with the preset and the feedforward."""
    from stewart_fapc.config import loader
    from stewart_fapc.config.variants import variant_scenario

    scenario = loader.load_scenario("washout-braking")
    scenario.plant.engine = engine
    scenario = variant_scenario(scenario, scenario.controller, scenario.compensator, preset)
    if feedforward != "preset":
        scenario.control.feedforward = feedforward
    return scenario


class BlockTimer:
    """Exclusive time of wrapped callbacks, summed per block (ns) for one tick, and their
    number. On ``time.perf_counter_ns`` (0.1 us a call here; ``thread_time_ns`` costs 2.5 us,
    which would add a few tenths of a ms per tick): an unpaced tick is rarely preempted,
    and the medians are robust to the ones that are."""

    def __init__(self):
        self.totals = {}
        self.calls = 0
        self._stack = []  # [child time so far] per active callback

    def wrap(self, block: str, function):
        clock, stack, totals = time.perf_counter_ns, self._stack, self.totals
        totals.setdefault(block, 0)

        def timed(*args):
            self.calls += 1
            stack.append(0)
            started = clock()
            try:
                return function(*args)
            finally:
                elapsed = clock() - started
                children = stack.pop()
                totals[block] += elapsed - children
                if stack:
                    stack[-1] += elapsed

        return timed

    def take(self) -> dict:
        out = dict(self.totals)
        for key in self.totals:
            self.totals[key] = 0
        out["callbacks"], self.calls = self.calls, 0
        return out


def install(timer: BlockTimer):
    """Wrap every callback our LeafSystems declare (output ports, caches, periodic and
    initialization events) from now on; returns a function that undoes it."""
    from stewart_fapc import systems

    base = systems.LeafSystem
    saved = {}

    def block_of(system) -> str:
        return BLOCKS.get(type(system).__name__, type(system).__name__)

    def patch(name, keyword, position):
        original = getattr(base, name)
        saved[name] = base.__dict__.get(name)

        def declare(self, *args, **kwargs):
            if keyword in kwargs:
                kwargs[keyword] = timer.wrap(block_of(self), kwargs[keyword])
            elif len(args) > position and callable(args[position]):
                args = (args[:position] + (timer.wrap(block_of(self), args[position]),)
                        + args[position + 1:])
            return original(self, *args, **kwargs)

        setattr(base, name, declare)

    patch("callback", "function", 0)
    patch("DeclarePeriodicDiscreteUpdateEvent", "update", 2)
    patch("DeclarePeriodicUnrestrictedUpdateEvent", "update", 2)
    patch("DeclareInitializationDiscreteUpdateEvent", "update", 0)
    patch("DeclarePeriodicPublishEvent", "publish", 2)

    def undo():
        for name, value in saved.items():
            if value is None:
                delattr(base, name)
            else:
                setattr(base, name, value)

    return undo


def run_pass(args, timer: BlockTimer | None = None, profile_ticks: int = 0):
    """One pass (module docstring): per tick (cpu_ms, phase, {block: ms}), and the profile."""
    from pydrake.systems.analysis import Simulator

    from live_pacing import _drive
    from stewart_fapc.control.blocks.timing import DEFAULT_LEAD
    from stewart_fapc.live import packets
    from stewart_fapc.live.diagram import build_live_loop
    from stewart_fapc.live.endpoints import UdpEndpoint
    from stewart_fapc.live.replay import telemetry_samples
    from stewart_fapc.live.supervisor_law import PARKING, RUNNING, SOFT_START, SupervisorParams

    scenario = scenario_of(args.preset, args.feedforward, args.engine)
    sequence, times, values = telemetry_samples(_drive(args.drive), 1.0 / H, args.drive)
    receiver = UdpEndpoint()
    sender = UdpEndpoint(peer=receiver.address)
    undo = install(timer) if timer is not None else None
    try:
        loop = build_live_loop(scenario, receiver, supervisor=SupervisorParams(
            period=H, soft_start_time=SOFT_START, return_time=args.return_time))
    finally:
        if undo is not None:
            undo()
    profiler = cProfile.Profile() if profile_ticks else None
    rows = []
    try:
        simulator = Simulator(loop.diagram)
        context = simulator.get_mutable_context()
        run_port = loop.diagram.GetInputPort("run_request")
        run_port.FixValue(context, [1.0])
        loop.set_initial_state(context)
        simulator.Initialize()
        start = int(round(SOFT_START / H)) + 1
        drive_end = start + len(times)
        silence_end = drive_end + int(round(args.silence / H))
        ticks = silence_end + int(round(args.park / H))
        profile_from = start + max(0, (len(times) - profile_ticks) // 2)
        collecting = gc.isenabled()
        if timer is not None:
            timer.take()
        # As the runner: the collector paused for the run (a tick makes no reference cycles).
        collecting = gc.isenabled()
        gc.collect()
        gc.freeze()
        gc.disable()
        for k in range(1, ticks + 1):
            j = k - start
            if 0 <= j < len(times):
                sender.send(packets.encode(packets.TELEMETRY, int(sequence[j]), float(times[j]),
                                           values[j]))
                if not receiver.wait(1.0):
                    raise RuntimeError(f"packet {j} did not arrive within 1 s")
            if k == silence_end + 1:
                run_port.FixValue(context, [0.0])
            profiling = profiler is not None and profile_from <= k < profile_from + profile_ticks
            if profiling:
                profiler.enable()
            started, wall = time.thread_time_ns(), time.perf_counter_ns()
            simulator.AdvanceTo(k * H - BOUNDARY_LEAD)
            wall = (time.perf_counter_ns() - wall) * 1e-6
            cpu = (time.thread_time_ns() - started) * 1e-6
            if profiling:
                profiler.disable()
            mode = loop.supervisor.mode(context)
            phase = {SOFT_START: "soft_start", PARKING: "parking"}.get(mode)
            if mode == RUNNING:
                phase = "running" if k <= drive_end else "return"
            blocks = {}
            if timer is not None:
                blocks = timer.take()
                blocks = {"callbacks": blocks.pop("callbacks"), "wall": wall,
                          **{name: value * 1e-6 for name, value in blocks.items()}}
            rows.append((cpu, phase, blocks))
    finally:
        gc.unfreeze()
        if collecting:
            gc.enable()
        receiver.close()
        sender.close()
    return rows, profiler


def _stats(values) -> dict:
    values = np.asarray(values, dtype=float)
    if not len(values):
        return {"ticks": 0}
    return {"ticks": int(len(values)), "p50_ms": round(float(np.percentile(values, 50)), 4),
            "p99_ms": round(float(np.percentile(values, 99)), 4),
            "max_ms": round(float(np.max(values)), 4),
            "mean_ms": round(float(np.mean(values)), 4)}


def summarise(rows) -> dict:
    """Total per tick over all ticks and by phase."""
    out = {"all": _stats([cpu for cpu, _, _ in rows[1:]])}  # tick 1 pays first-call costs
    for phase in PHASES:
        out[phase] = _stats([cpu for cpu, p, _ in rows[1:] if p == phase])
    return out


def by_block(rows, phase: str | None = "running") -> dict:
    """Per block per tick (exclusive, wall clock), over the ticks of ``phase`` (None: all);
    ``drake`` the rest of the tick's wall time; ``total_wall`` and ``total_cpu`` (the
    thread's CPU) of the tick; ``callbacks_per_tick`` the Python callbacks timed."""
    chosen = [(cpu, dict(blocks)) for cpu, p, blocks in rows[1:] if phase is None or p == phase]
    calls = [blocks.pop("callbacks") for _, blocks in chosen]
    walls = [blocks.pop("wall") for _, blocks in chosen]
    names = sorted({name for _, blocks in chosen for name in blocks})
    out = {name: _stats([blocks.get(name, 0.0) for _, blocks in chosen]) for name in names}
    out["drake"] = _stats([wall - sum(blocks.values()) for wall, (_, blocks) in
                           zip(walls, chosen)])
    out["total_wall"] = _stats(walls)
    out["total_cpu"] = _stats([cpu for cpu, _ in chosen])
    out["callbacks_per_tick"] = float(np.mean(calls)) if calls else 0.0
    return out


def top_functions(profiler, ticks: int, count: int = 25) -> list:
    """cProfile's top ``count`` functions by own time: (function, calls per tick, ms per tick)."""
    stats = pstats.Stats(profiler, stream=io.StringIO())
    rows = []
    for (path, line, name), (_, calls, own, cumulative, _) in stats.stats.items():
        rows.append({"function": f"{Path(path).name}:{line}({name})",
                     "calls_per_tick": round(calls / ticks, 2),
                     "own_ms_per_tick": round(own / ticks * 1e3, 4),
                     "cumulative_ms_per_tick": round(cumulative / ticks * 1e3, 4)})
    rows.sort(key=lambda row: -row["own_ms_per_tick"])
    return rows[:count]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="tuned")
    parser.add_argument("--feedforward", default="inverse-dynamics",
                        choices=("inverse-dynamics", "none", "preset"))
    parser.add_argument("--engine", default="mujoco")
    parser.add_argument("--drive", type=float, default=10.0, help="s of replayed drive")
    parser.add_argument("--silence", type=float, default=0.5,
                        help="s without telemetry after the drive (the watchdog's return)")
    parser.add_argument("--park", type=float, default=1.0, help="s of park after the silence")
    parser.add_argument("--return-time", type=float, default=0.39)
    parser.add_argument("--profile", type=int, default=0,
                        help="running ticks to profile with cProfile (0: none)")
    parser.add_argument("--json", help="write the figures as JSON here")
    args = parser.parse_args(argv)
    if not (0 < args.drive <= 600 and 0 <= args.silence <= 10 and 0 <= args.park <= 10):
        parser.error("--drive in (0, 600], --silence and --park in [0, 10] s")
    out = {"preset": args.preset, "feedforward": args.feedforward, "engine": args.engine,
           "drive_s": args.drive, "silence_s": args.silence, "park_s": args.park,
           "period_ms": H * 1e3, "load_average_before": os.getloadavg(),
           "cpus": os.cpu_count(), "clock": "time.thread_time_ns (the tick's thread)"}
    wall = time.perf_counter()
    plain, _ = run_pass(args)
    out["plain"] = summarise(plain)
    print("plain:", json.dumps(out["plain"]), flush=True)
    timed, _ = run_pass(args, timer=BlockTimer())
    out["by_block_running"] = by_block(timed, "running")
    out["by_block_all"] = by_block(timed, None)
    print("by block (running):", json.dumps(out["by_block_running"]), flush=True)
    if args.profile:
        ticks = min(args.profile, int(round(args.drive / H)))
        _, profiler = run_pass(args, profile_ticks=ticks)
        out["profile"] = {"ticks": ticks, "top_own_time": top_functions(profiler, ticks)}
        for row in out["profile"]["top_own_time"][:15]:
            print("  ", json.dumps(row))
    out["wall_s"] = round(time.perf_counter() - wall, 1)
    out["load_average_after"] = os.getloadavg()
    if args.json:
        from stewart_fapc.files import atomic_write_text

        atomic_write_text(args.json, json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
