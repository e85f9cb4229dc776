"""Real-time scheduling of the paced loop (live.realtime): checked priorities, the policy
and CPUs restored after the block, and a clear error when the OS refuses."""

import os

import pytest

from stewart_fapc.live import realtime as rt

linux = pytest.mark.skipif(not hasattr(os, "sched_setscheduler"), reason="Linux scheduling API")


@pytest.mark.parametrize("bad", [0, 100, 1.5, "10", True])
def test_bad_priorities_name_the_field(bad):
    with pytest.raises(ValueError, match="realtime_priority"):
        rt.check_priority(bad)


def test_no_request_changes_nothing():
    before = (os.sched_getscheduler(0), os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    with rt.realtime(None, None):
        pass
    if before is not None:
        assert (os.sched_getscheduler(0), os.sched_getaffinity(0)) == before


@linux
def test_a_refused_request_is_a_clear_error_and_nothing_is_left_changed(monkeypatch):
    policy, cpus = os.sched_getscheduler(0), os.sched_getaffinity(0)
    real = os.sched_setscheduler

    def refuse(pid, new_policy, param):
        if new_policy == os.SCHED_FIFO:
            raise PermissionError(1, "Operation not permitted")
        return real(pid, new_policy, param)

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    with pytest.raises(rt.RealtimeError, match=r"SCHED_FIFO priority 10 refused.*ulimit -r"):
        with rt.realtime(10, min(cpus)):
            pytest.fail("the block must not run")
    assert os.sched_getscheduler(0) == policy and os.sched_getaffinity(0) == cpus
    with pytest.raises(rt.RealtimeError, match="cpu: 4096 is not one of"):
        with rt.realtime(None, 4096):
            pass


@linux
def test_the_block_runs_as_sched_fifo_on_its_cpu_and_is_restored():
    policy, cpus = os.sched_getscheduler(0), os.sched_getaffinity(0)
    cpu = max(cpus)
    try:
        with rt.realtime(5, cpu):
            inside = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority,
                      os.sched_getaffinity(0))
    except rt.RealtimeError as error:  # an unprivileged machine: the refusal is tested above
        pytest.skip(str(error))
    assert inside == (os.SCHED_FIFO, 5, {cpu})
    assert os.sched_getscheduler(0) == policy and os.sched_getaffinity(0) == cpus
