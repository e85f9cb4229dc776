"""The reproduction ensembles only the runs that decide a claim (ensemble_plan), and that
changes no verdict: a reduced reproduction (experiment-like, the default preset, 5 s runs:
its runs are sensitive only through an LSB of the quantised sensor now and then; measured
here, the conventional SMC and the TDC are sensitive and their probes settle every claim
they are read by) run with the settling rule and with every sensitive claim run fully
ensembled (settle=None)."""

import csv
import json

import pytest

from stewart_fapc.studies import reproduction
from stewart_fapc.studies.claims import CLAIM_VARIANTS

ARGUMENTS = dict(duration=5.0, jobs=2, scenarios=("experiment-like",), presets=("default",),
                 progress=False, cross_check=False, figures=False)
COLUMN = "experiment-like/default"


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = {}
    for name, settle in (("settled", reproduction.ensemble_plan.SETTLED), ("full", None)):
        folder = tmp_path_factory.mktemp(name)
        reproduction.reproduce(folder, settle=settle, **ARGUMENTS)
        with open(folder / "ablation.csv") as handle:
            rows = list(csv.DictReader(handle))
        out[name] = {"claims": json.loads((folder / "claims.json").read_text()), "rows": rows}
    return out


@pytest.mark.slow
def test_settling_changes_no_verdict(outputs):
    settled, full = (outputs[k]["claims"] for k in ("settled", "full"))
    assert [c["verdict"] for c in settled[COLUMN]] == [c["verdict"] for c in full[COLUMN]]
    # The full rule ensembles every sensitive claim run; the settling rule a subset of them.
    chosen = set(settled["ensemble"]["full_ensembles"])
    assert chosen <= set(full["ensemble"]["full_ensembles"])
    assert set(full["ensemble"]["full_ensembles"]) == set(full["ensemble"]["chaotic_runs"])
    assert settled["ensemble"]["settle_factor"] == 100.0
    assert full["ensemble"]["settle_factor"] is None


@pytest.mark.slow
def test_the_ablation_rows_say_which_runs_were_ensembled(outputs):
    chosen = set(outputs["settled"]["claims"]["ensemble"]["full_ensembles"])
    for row in outputs["settled"]["rows"]:
        variant = (row["controller"], row["compensator"])
        name = f"experiment-like/default/{variant[0]}/{variant[1]}"
        if variant not in CLAIM_VARIANTS:
            assert (row["ensemble_members"], row["chaotic"]) == ("1", "")  # not probed
        elif name in chosen:
            assert (row["ensemble_members"], row["chaotic"]) == ("5", "True")
        else:
            assert row["ensemble_members"] == "2"
        low, high = float(row["max_peak_error_mm_min"]), float(row["max_peak_error_mm_max"])
        assert low <= float(row["max_peak_error_mm"]) <= high
