"""What this machine gives a 10 ms paced loop whose tick does a fixed amount of CPU work.

The live runner (``stewart_fapc.live.runner``) sleeps to each due time D_k = D_1 + (k-1) h,
spins the last ``--spin`` ms, runs the tick and records its lateness (start - D_k); a late
tick is not skipped. This script runs the same loop with a synthetic tick instead of the
diagram: a busy loop until the thread has used W ms of CPU (``time.thread_time_ns``), so a
stall of the (virtual) machine during the tick lengthens it in wall time but not in work.
The works of ``--works`` (ms) are interleaved tick by tick (tick k does work k mod their
number), so every work sees the same machine over the run. Optionally as SCHED_FIFO on one
CPU (``--realtime-priority``, ``--cpu``: ``stewart_fapc.live.realtime``, as ``live``).

Per work: lateness p50/p99/max, the ticks later than one period (the issue's "no tick later
than one period") and later than 1 ms, and the **stalls**: per tick, the wall time of the
work minus its CPU time, the time the thread was runnable but not running (or the vCPU
was not running at all), with the number of involuntary context switches in the guest
(``getrusage(RUSAGE_THREAD)``): a stall without one is the hypervisor's, not the guest's.

Because the works are interleaved, tick k's lateness includes the overrun of tick k-1
(whose work differs): the per-work lateness figures are of the ticks *after* a tick of
that work. The stall figures are each tick's own.

    .venv/bin/python benchmarks/pacing_stalls.py [--duration 600] [--works 0,1,4]
        [--spin 1] [--realtime-priority 50] [--cpu 0] [--json FILE]
"""

import argparse
import json
import os
import resource
import time

import numpy as np

from stewart_fapc.files import atomic_write_text
from stewart_fapc.live.endpoints import sleep_until
from stewart_fapc.live.realtime import realtime

PERIOD_NS = 10_000_000


def busy(work_ns: int) -> None:
    """Spin until this thread has used ``work_ns`` of CPU time."""
    end = time.thread_time_ns() + work_ns
    while time.thread_time_ns() < end:
        pass


def run(duration: float, works_ms: list[float], spin_ms: float) -> dict:
    n = int(round(duration / (PERIOD_NS * 1e-9)))
    works = [int(round(w * 1e6)) for w in works_ms]
    late, stall, switched = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64)
    first = time.perf_counter_ns() + 50_000_000
    spin = int(round(spin_ms * 1e6))
    for k in range(n):
        deadline = first + k * PERIOD_NS
        sleep_until(deadline, spin)
        start, cpu0 = time.perf_counter_ns(), time.thread_time_ns()
        before = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw
        busy(works[k % len(works)])
        wall, cpu = time.perf_counter_ns() - start, time.thread_time_ns() - cpu0
        late[k] = (start - deadline) * 1e-6
        stall[k] = (wall - cpu) * 1e-6
        switched[k] = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw - before
    out = {}
    for index, work in enumerate(works_ms):
        mine = slice(index, None, len(works_ms))
        after = slice((index + 1) % len(works_ms), None, len(works_ms))  # ticks after this work
        lateness, own_stall, own_switch = late[after], stall[mine], switched[mine]
        out[f"work_{work:g}_ms"] = {
            "ticks": int(len(own_stall)),
            "next_tick_lateness_p50_ms": float(np.percentile(lateness, 50)),
            "next_tick_lateness_p99_ms": float(np.percentile(lateness, 99)),
            "next_tick_lateness_max_ms": float(lateness.max()),
            "next_ticks_later_than_one_period": int(np.sum(lateness > 10.0)),
            "next_ticks_later_than_1_ms": int(np.sum(lateness > 1.0)),
            "stall_p50_ms": float(np.percentile(own_stall, 50)),
            "stall_p99_ms": float(np.percentile(own_stall, 99)),
            "stall_max_ms": float(own_stall.max()),
            "ticks_stalled_over_1_ms": int(np.sum(own_stall > 1.0)),
            "ticks_stalled_over_5_ms": int(np.sum(own_stall > 5.0)),
            "ticks_stalled_over_10_ms": int(np.sum(own_stall > 10.0)),
            "stalled_over_1_ms_with_guest_switch": int(np.sum((own_stall > 1.0) & (own_switch > 0))),
        }
    out["all_ticks"] = {"ticks": n, "lateness_p99_ms": float(np.percentile(late, 99)),
                        "ticks_later_than_one_period": int(np.sum(late > 10.0)),
                        "ticks_later_than_1_ms": int(np.sum(late > 1.0)),
                        "stall_max_ms": float(stall.max())}
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0, help="s of paced loop")
    parser.add_argument("--works", default="0,1,4", help="ms of CPU per tick, interleaved")
    parser.add_argument("--spin", type=float, default=1.0, help="ms of busy wait before each due time")
    parser.add_argument("--realtime-priority", type=int, default=None)
    parser.add_argument("--cpu", type=int, default=None)
    parser.add_argument("--json", help="write the figures as JSON to this file")
    args = parser.parse_args()
    works = [float(w) for w in args.works.split(",") if w]
    if not works or any(not 0 <= w < 10 for w in works):
        parser.error(f"--works: each must be in [0, 10) ms, got {args.works!r}")
    load_before = os.getloadavg()
    with realtime(args.realtime_priority, args.cpu):
        figures = run(args.duration, works, args.spin)
    out = {"duration_s": args.duration, "period_ms": PERIOD_NS * 1e-6, "spin_ms": args.spin,
           "realtime_priority": args.realtime_priority, "cpu": args.cpu,
           "load_average_before": load_before, "load_average_after": os.getloadavg(),
           "cpus": os.cpu_count(), **figures}
    print(json.dumps(out, indent=1))
    if args.json:
        atomic_write_text(args.json, json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
