"""benchmarks/live_tick_cost.py's bookkeeping (not its timing): a short replay over loopback,
both passes, the JSON with every block and phase. Bounded: 2.3 s of simulated time per pass."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "live_tick_cost.py"


@pytest.fixture
def script():
    sys.path.insert(0, str(SCRIPT.parent))
    spec = importlib.util.spec_from_file_location("live_tick_cost_under_test", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    yield module
    sys.path.remove(str(SCRIPT.parent))


def test_a_short_run_writes_every_block_and_phase(script, tmp_path):
    path = tmp_path / "cost.json"
    out = script.main(["--drive", "0.3", "--silence", "0.12", "--park", "0.9", "--json",
                       str(path)])
    assert json.loads(path.read_text()) == json.loads(json.dumps(out))
    plain = out["plain"]
    for phase in ("soft_start", "running", "return", "parking"):
        assert plain[phase]["ticks"] > 0, phase
    running = plain["running"]["ticks"]
    assert 30 <= running <= 32  # about one per packet of the 0.3 s drive
    blocks = out["by_block_running"]
    for name in ("receiver", "washout", "supervisor", "pose_reference", "feedforward",
                 "controller", "plant", "drake", "total_cpu", "total_wall"):
        assert blocks[name]["ticks"] == running and blocks[name]["p50_ms"] >= 0.0, name
    assert blocks["callbacks_per_tick"] == 15  # the Python callbacks of one running tick
    with pytest.raises(SystemExit):
        script.main(["--drive", "0"])
