"""Real-time scheduling for a paced loop: SCHED_FIFO and a CPU of its own (Linux).

The pacing loop (:mod:`stewart_fapc.live.runner`) sleeps, spins and measures; on a
general-purpose kernel its ticks are late when the scheduler runs something else in their
place (the paced benchmark counts the involuntary context switches of late ticks). Motion
platform software runs its servo loop as a real-time task for that reason: the POSIX
SCHED_FIFO policy (``sched(7)``) runs the task ahead of every normal (SCHED_OTHER) task
until it sleeps, and pinning it to one CPU keeps it off the others' caches. The kernel still
caps real-time tasks at ``/proc/sys/kernel/sched_rt_runtime_us`` per second (95 % by
default), so a runaway loop cannot lock the machine. It needs CAP_SYS_NICE (root) or an
``RLIMIT_RTPRIO`` (``ulimit -r``) at least the priority; without it the request is a clear
error, never a silent normal run.
"""

from __future__ import annotations

import contextlib
import os


class RealtimeError(RuntimeError):
    """The real-time scheduling asked for could not be had (the message says why)."""


def check_priority(priority) -> int | None:
    """``priority`` (None: normal scheduling) as an int in SCHED_FIFO's range (1-99)."""
    if priority is None:
        return None
    if isinstance(priority, bool) or not isinstance(priority, int):
        raise ValueError(f"realtime_priority: must be an integer in 1-99 or None, got {priority!r}")
    low, high = 1, 99
    if hasattr(os, "sched_get_priority_min"):
        low, high = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
    if not low <= priority <= high:
        raise ValueError(f"realtime_priority: must be in {low}-{high} (SCHED_FIFO), got {priority}")
    return priority


@contextlib.contextmanager
def realtime(priority: int | None, cpu: int | None = None):
    """Run the block as SCHED_FIFO at ``priority`` (None: unchanged), pinned to ``cpu``
    (None: unchanged), in the calling thread; the previous policy and CPUs are restored
    after it. Raises :class:`RealtimeError` (naming the cause) if either is refused."""
    priority = check_priority(priority)
    if priority is None and cpu is None:
        yield
        return
    if not hasattr(os, "sched_setscheduler"):
        raise RealtimeError("real-time scheduling needs Linux (os.sched_setscheduler)")
    policy, param, cpus = os.sched_getscheduler(0), os.sched_getparam(0), os.sched_getaffinity(0)
    try:
        if cpu is not None:
            if cpu not in cpus:
                raise RealtimeError(f"cpu: {cpu} is not one of this process's CPUs {sorted(cpus)}")
            os.sched_setaffinity(0, {cpu})
        if priority is not None:
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            except PermissionError as error:
                raise RealtimeError(
                    f"SCHED_FIFO priority {priority} refused ({error}): it needs root or "
                    f"CAP_SYS_NICE, or an RLIMIT_RTPRIO of at least {priority} "
                    f"(ulimit -r)") from error
        yield
    finally:
        os.sched_setscheduler(0, policy, param)
        os.sched_setaffinity(0, cpus)


__all__ = ["RealtimeError", "check_priority", "realtime"]
