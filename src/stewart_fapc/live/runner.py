"""The pacing runner: the live diagram advanced one control tick at a time on the wall clock.

Drake's ``Simulator.set_target_realtime_rate`` only slows a fast simulation and
promises no deadline, so the runner paces itself: tick k (k = 1, 2, ...) is due
at D_k = D_1 + (k - 1) h on ``time.perf_counter_ns()``; the runner sleeps until
D_k, advances the diagram to k h - L/8 (which reads the telemetry, runs the
washout, the supervisor and the controller, and sends or applies u[k]; see
:mod:`stewart_fapc.live.diagram`) and records the tick's **lateness** (start -
D_k), its compute time and its end. A late tick is not skipped: the deadlines
are absolute, so the following ticks run back to back until the loop is on time
again. After ``duration`` the run request goes to 0 and the runner keeps ticking
until the supervisor reports the platform parked (bounded by ``park_grace``).

What the paced loop does to keep its ticks steady (each measured, docs/live.md):

* it sleeps with ``time.sleep`` to within ``spin`` (1 ms; it was 0.2 ms) of D_k and
  busy-waits the rest, so a wake-up up to ``spin`` late (on Linux ~0.1 ms on an idle
  core, more when the core runs something else) costs nothing; the spin costs at most
  ``spin`` of CPU per tick (whether it removes the quiet machine's late ticks is
  still to be measured: docs/live.md);
* the tick log's storage is reserved for the whole run before the first tick (Drake's
  ``VectorLog`` otherwise doubles its capacity from 1000 samples, copying the whole
  history inside a tick: 227 values per sample here, 0.1 ms of CPU at 1000 samples,
  0.3-0.5 ms at 16000, growing with the run: 116 MB at 64k samples of a 10-minute run);
* the collector is paused for the run (``gc.freeze`` then ``gc.disable``; a tick makes
  no reference cycles) and the per-tick records are allocated and touched before D_1
  (no page faults inside a tick).

The run is logged like a simulation (:class:`~stewart_fapc.loop.results.SimulationResult`:
``signals.npz``, ``signals.csv``, ``metrics.json``, ``scenario.yaml``) plus
``interventions.json`` (the supervisor's log) and ``ticks.npz`` (per tick: due
time, lateness, compute time, CPU time, the telemetry sequence number consumed, the
loop thread's involuntary context switches).
"""

from __future__ import annotations

import copy
import gc
import json
import math
import resource
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from stewart_fapc import files
from stewart_fapc.control.blocks.timing import DEFAULT_LEAD
from stewart_fapc.live.diagram import LIVE_SIGNALS, LiveLoop
from stewart_fapc.live.endpoints import sleep_until
from stewart_fapc.live.realtime import check_priority, realtime
from stewart_fapc.live.supervisor_law import PARKED
from stewart_fapc.loop import metrics
from stewart_fapc.loop.diagram import SIGNALS
from stewart_fapc.loop.results import Signal, SimulationResult
from stewart_fapc.platform import kinematics


@dataclass
class TickRecord:
    """Per tick of a live run (arrays of equal length)."""

    due_ns: np.ndarray  # D_k, perf_counter_ns
    lateness_s: np.ndarray  # start - D_k, s
    compute_s: np.ndarray  # end - start, s
    end_ns: np.ndarray  # when u[k] was out, perf_counter_ns
    telemetry_sequence: np.ndarray  # the receiver's newest valid sequence after the tick (-1: none)
    # CPU time of the tick's thread, s (thread_time_ns: what the tick costs without preemption,
    # which the wall-clock compute time includes on a loaded machine).
    cpu_s: np.ndarray = None
    # Involuntary context switches of the loop's thread from the end of the tick before to
    # the end of this one (getrusage RUSAGE_THREAD): > 0 means the OS preempted the loop in
    # its sleep, wake-up or compute (another runnable process), not that the tick was slow.
    involuntary_switches: np.ndarray = None

    def __post_init__(self):
        if self.cpu_s is None:
            self.cpu_s = np.full(len(self.lateness_s), math.nan)
        if self.involuntary_switches is None:
            self.involuntary_switches = np.full(len(self.lateness_s), -1, dtype=np.int64)

    def summary(self, period: float) -> dict:
        """The pacing figures of the run: ticks, lateness, compute and CPU-time percentiles (ms),
        and the ticks later than ``period`` (s).
        """
        late = self.lateness_s
        return {"ticks": int(len(late)),
                "lateness_p50_ms": _ms(np.percentile(late, 50)) if len(late) else math.nan,
                "lateness_p99_ms": _ms(np.percentile(late, 99)) if len(late) else math.nan,
                "lateness_max_ms": _ms(np.max(late)) if len(late) else math.nan,
                "ticks_later_than_one_period": int(np.sum(late > period)),
                "compute_p50_ms": _ms(np.percentile(self.compute_s, 50)) if len(late) else math.nan,
                "compute_p99_ms": _ms(np.percentile(self.compute_s, 99)) if len(late) else math.nan,
                "compute_max_ms": _ms(np.max(self.compute_s)) if len(late) else math.nan,
                "cpu_p50_ms": _ms(np.percentile(self.cpu_s, 50)) if len(late) else math.nan,
                "cpu_p99_ms": _ms(np.percentile(self.cpu_s, 99)) if len(late) else math.nan,
                "cpu_max_ms": _ms(np.max(self.cpu_s)) if len(late) else math.nan,
                "ticks_preempted": int(np.sum(self.involuntary_switches > 0)),
                "late_ticks_preempted": int(np.sum((late > period)
                                                   & (self.involuntary_switches > 0)))}


def _ms(seconds) -> float:
    return float(seconds) * 1e3


@dataclass
class LiveRun:
    """What :func:`run_live` returns."""

    result: SimulationResult
    ticks: TickRecord
    interventions: list = field(default_factory=list)  # supervisor_law.Intervention
    telemetry_counts: dict = field(default_factory=dict)

    def save(self, out_dir) -> dict:
        """Write what ``simulate`` writes plus the interventions and the per-tick pacing into
        ``out_dir``; returns the paths.
        """
        paths = self.result.save(out_dir)
        out = Path(out_dir)
        paths["interventions"] = out / "interventions.json"
        files.atomic_write_text(paths["interventions"], json.dumps(
            [event.as_dict() for event in self.interventions], indent=2) + "\n")
        import io

        buffer = io.BytesIO()
        np.savez_compressed(buffer, **{name: getattr(self.ticks, name) for name in
                                       ("due_ns", "lateness_s", "compute_s", "end_ns",
                                        "telemetry_sequence", "cpu_s",
                                        "involuntary_switches")})
        paths["ticks"] = files.atomic_write_bytes(out / "ticks.npz", buffer.getvalue())
        return paths


def run_live(loop: LiveLoop, duration: float, *, initial_stroke=None, park_grace: float = 5.0,
             on_tick=None, start_delay: float = 0.05, spin: float = 1e-3,
             realtime_priority: int | None = None, cpu: int | None = None) -> LiveRun:
    """Run ``loop`` paced to the wall clock for ``duration`` s, then park (module docstring).

    ``initial_stroke``: the rig's first strokes (with a rig); ``park_grace``: s the
    runner waits at most for the park after ``duration``; ``on_tick(k, context)``: called
    after each tick (tests, fault injection); ``start_delay``: s from now to D_1;
    ``spin``: s of busy wait before each due time (0: sleep only); ``realtime_priority``
    (1-99) and ``cpu``: run the paced ticks as SCHED_FIFO at that priority, pinned to that
    CPU (:mod:`stewart_fapc.live.realtime`; None: the normal scheduler).
    """
    if not (math.isfinite(spin) and 0.0 <= spin < loop.period):
        raise ValueError(f"spin: must be in [0, the period {loop.period} s), got {spin}")
    check_priority(realtime_priority)
    h = loop.period
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    run_port = loop.diagram.GetInputPort("run_request")
    run_port.FixValue(context, [1.0])
    loop.set_initial_state(context, initial_stroke)
    simulator.Initialize()
    receiver_context = loop.receiver.GetMyContextFromRoot(context)
    n_run = int(round(float(duration) / h))
    n_max = n_run + int(math.ceil(float(park_grace) / h))
    due, late, compute, end, sequence, cpu_time, switches = (
        _touched(n_max, np.int64), _touched(n_max), _touched(n_max), _touched(n_max, np.int64),
        _touched(n_max), _touched(n_max), _touched(n_max, np.int64))
    reserve_tick_logs(loop, context, n_max + 2)
    # No collector pause inside a tick: a tick makes no reference cycles (0 collectable after
    # 500 ticks, checked), so the collector is paused for the run and restored after it.
    collecting = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        with realtime(realtime_priority, cpu):
            count, wall = _pace(loop, simulator, context, run_port, receiver_context, h, n_run,
                                n_max, start_delay, on_tick,
                                (due, late, compute, end, sequence, cpu_time, switches),
                                int(round(spin * 1e9)))
    finally:
        gc.unfreeze()
        if collecting:
            gc.enable()
    ticks = TickRecord(due[:count], late[:count], compute[:count], end[:count], sequence[:count],
                       cpu_time[:count], switches[:count])
    result = _result(loop, context, wall, ticks)
    return LiveRun(result=result, ticks=ticks, interventions=list(loop.supervisor.interventions),
                   telemetry_counts=loop.receiver.parser.counts.as_dict())


def _touched(n: int, dtype=float) -> np.ndarray:
    """n zeros, written once (``np.zeros`` maps lazily: its pages would fault inside ticks)."""
    out = np.empty(n, dtype=dtype)
    out.fill(0)
    return out


def reserve_tick_logs(loop: LiveLoop, context, samples: int) -> None:
    """Reserve ``samples`` samples in every tick log sink of ``loop`` (root ``context``)."""
    sinks = {id(logger.sink): logger.sink for logger in loop.loggers.values()}
    for sink in sinks.values():
        log = sink.FindMutableLog(context)
        log.Reserve(max(int(samples), log.num_samples()))


def _pace(loop, simulator, context, run_port, receiver_context, h, n_run, n_max, start_delay,
          on_tick, records, spin_ns):
    """The paced loop (module docstring); fills ``records``; returns (ticks run, wall time)."""
    due, late, compute, end, sequence, cpu, switches = records
    period_ns = int(round(h * 1e9))
    usage, thread = resource.getrusage, resource.RUSAGE_THREAD
    switched = usage(thread).ru_nivcsw
    first_due = time.perf_counter_ns() + int(start_delay * 1e9)
    wall_start = time.perf_counter()
    count = 0
    for k in range(1, n_max + 1):
        if k == n_run + 1:
            run_port.FixValue(context, [0.0])
        if k > n_run and loop.supervisor.mode(context) == PARKED:
            break
        deadline = first_due + (k - 1) * period_ns
        sleep_until(deadline, spin_ns)
        started = time.perf_counter_ns()
        cpu_started = time.thread_time_ns()
        simulator.AdvanceTo(k * h - DEFAULT_LEAD / 8)
        finished = time.perf_counter_ns()
        cpu[k - 1] = (time.thread_time_ns() - cpu_started) * 1e-9
        now_switched = usage(thread).ru_nivcsw
        switches[k - 1], switched = now_switched - switched, now_switched
        i = k - 1
        due[i], late[i], compute[i], end[i] = (deadline, (started - deadline) * 1e-9,
                                               (finished - started) * 1e-9, finished)
        sequence[i] = receiver_context.get_discrete_state(0).value()[7]
        count = k
        if on_tick is not None:
            on_tick(k, context)
    return count, time.perf_counter() - wall_start


def _signals(loop: LiveLoop, context) -> dict:
    signals = {}
    for name, logger in loop.loggers.items():
        log = logger.FindLog(context)
        unit, description = LIVE_SIGNALS.get(name, SIGNALS.get(name, ("", "")))
        signals[name] = Signal(times=np.asarray(log.sample_times()),
                               values=np.asarray(log.data()).T, unit=unit, description=description)
    t = signals["measured_stroke"].times
    actual = "true_stroke" if "true_stroke" in signals else "measured_stroke"
    signals["tracking_error"] = Signal(t, signals[actual].values - signals["desired_stroke"].values,
                                       "m", f"e = {'x' if actual == 'true_stroke' else 'x_m'} - x_d")
    geometry = loop.scenario.geometry
    lengths = kinematics.home_lengths(geometry) + signals["measured_stroke"].values
    signals["measured_pose"] = Signal(t, kinematics.forward_kinematics_batch(
        lengths, geometry, initial_guess=signals["desired_pose"].values, check=False), "m, rad",
        "pose by forward kinematics of the measured strokes x_m")
    if loop.engine is not None:
        signals["platform_pose"] = Signal(t, loop.engine.platform.platform_poses_from_states(
            signals["plant_state"].values), "m, rad", "true pose of the plant")
    return signals


def _result(loop: LiveLoop, context, wall: float, ticks: TickRecord) -> SimulationResult:
    scenario = loop.scenario
    signals = _signals(loop, context)
    t = signals["tracking_error"].times
    if len(t) >= 2:
        result_metrics = metrics.compute_metrics(t, signals["tracking_error"].values,
                                                 signals["control_force"].values)
    else:
        result_metrics = {}
    h = scenario.control.period
    result_metrics.update({
        "controller": scenario.controller, "compensator": loop.controller.compensator,
        "preset": scenario.preset, "duration_s": float(context.get_time()),
        "engine": "rig" if loop.engine is None else loop.engine.name,
        "real_time_factor": float(context.get_time()) / wall if wall > 0 else math.nan,
        "live": {**ticks.summary(h), "period_s": h,
                 "telemetry": loop.receiver.parser.counts.as_dict(),
                 "supervisor_interventions": len(loop.supervisor.interventions),
                 "final_mode": loop.supervisor.mode(context)},
    })
    if loop.rig is not None:
        result_metrics["live"]["rig"] = loop.rig.statistics()
    if scenario.control.feedforward != "none":  # as simulate's metrics
        result_metrics["feedforward"] = scenario.control.feedforward
    scenario = copy.deepcopy(scenario)
    scenario.duration = float(context.get_time())
    return SimulationResult(scenario=scenario, signals=signals, metrics=result_metrics,
                            wall_time=wall, tick_period=h)


def telemetry_latency(send_log, ticks: TickRecord) -> np.ndarray:
    """Telemetry-to-valve-command latency, s, per packet of ``send_log`` ((sequence,
    perf_counter_ns sent) pairs, the sender's): the end of the first tick that consumed a
    sequence at least that packet's, minus its send time (packets never consumed
    are left out)."""
    consumed = np.maximum.accumulate(ticks.telemetry_sequence)
    out = []
    for seq, sent in send_log:
        k = int(np.searchsorted(consumed, seq, side="left"))
        if k < len(consumed) and ticks.end_ns[k] >= sent:
            out.append((ticks.end_ns[k] - sent) * 1e-9)
    return np.asarray(out)


__all__ = ["LiveRun", "TickRecord", "reserve_tick_logs", "run_live", "telemetry_latency"]
