"""Which runs the reproduction ensembles: probes for the claim variants only, the rest of
the ensemble for the sensitive runs that an unsettled claim reads (hand-made figures)."""

import math

import pytest

from stewart_fapc.studies import claims, ensemble_plan
from tests.studies.test_ensemble import CONVENTIONAL, FAPC, FULL, PLAIN, TDC, figures

NUMBERS = [c.number for c in claims.judge_claims(figures())]
# The conventional SMC's peak at 10 mm: claim 1b (≈ 10 mm) away from its edges (the figures'
# 5 mm is on the edge of the factor 2, margin 0, which nothing settles).
PEAK = (CONVENTIONAL, "max_peak_error_mm")


def test_only_the_claim_variants_are_probed():
    assert all(ensemble_plan.probed(v) for v in claims.CLAIM_VARIANTS)
    assert not ensemble_plan.probed(("observer-smc", "rpc"))
    assert not ensemble_plan.probed(("observer-smc", "tdc-literal"))


@pytest.mark.parametrize("margins, expected", [
    ([0.5, 0.5001], True),          # 0.5 > 100 * 1e-4
    ([-0.5, -0.5001], True),
    ([0.5, 0.504], True),           # 0.5 > 100 * 0.004 = 0.4
    ([0.5, 0.506], False),          # 0.5 < 100 * 0.006 = 0.6
    ([0.5, -0.5], False),           # the probe flips it: fragile, needs its members
    ([0.5, 0.5], True),             # the probe did not move it
    ([math.inf, math.inf], True),   # a discrete fact in both ("never within the run")
    ([-math.inf, -math.inf], True),
    ([math.inf, 0.3], False),       # discrete in one member only
    ([math.inf, -math.inf], False),
    ([None, 0.3], True),            # not measurable in a member: n/a whatever the rest
])
def test_settled_margins(margins, expected):
    assert ensemble_plan.settled(margins) is expected


def test_settled_never_without_a_factor():
    assert not ensemble_plan.settled([0.5, 0.5], None)
    assert not ensemble_plan.settled([None, 0.3], None)


def test_reads_names_the_claims_of_each_run():
    reads = {v: {NUMBERS[i] for i in indices}
             for v, indices in ensemble_plan.reads(figures()).items()}
    assert reads[CONVENTIONAL] == {"1a", "1b", "1c"}
    assert reads[PLAIN] == {"6a", "6b", "7", "8"}
    assert reads[FAPC] == {"3a", "3b", "3c", "8"}
    assert reads[TDC] == {"4"}
    assert reads[FULL] >= {"1a", "2a", "2b", "2c", "3c", "4", "5a", "5b", "7", "8"}


def test_a_probe_far_from_every_criterion_settles_the_column():
    nominal = figures({PEAK: 10.0})
    # The TDC's estimate error moves by 1e-5 relative (an LSB now and then): claim 4's margin
    # ln(3000 / 100) = 3.4 moves by 1e-5, far below 1 % of it.
    probe = figures({(TDC, "mean_perturbation_estimate_error_N"): 3000.03, PEAK: 10.0})
    sensitive = {v: v == TDC for v in claims.CLAIM_VARIANTS}
    assert ensemble_plan.unsettled_variants(nominal, probe, sensitive) == set()
    # Without a factor every sensitive claim run gets its ensemble (the plain rule).
    assert ensemble_plan.unsettled_variants(nominal, probe, sensitive, None) == {TDC}


def test_a_probe_near_a_criterion_ensembles_the_runs_the_claim_reads():
    nominal = figures({(TDC, "mean_perturbation_estimate_error_N"): 110.0, PEAK: 10.0})
    probe = figures({(TDC, "mean_perturbation_estimate_error_N"): 112.0,  # 4: ln(1.1)
                     (FULL, "mean_perturbation_estimate_error_N"): 100.5, PEAK: 10.0001})
    sensitive = {v: v in (TDC, FULL, CONVENTIONAL) for v in claims.CLAIM_VARIANTS}
    # Claim 4 (read by the TDC and FAPC+RPC) moves by about 2 % of its margin: both get
    # their ensembles; the conventional SMC's probe settles its claims (1a, 1b, 1c).
    assert ensemble_plan.unsettled_variants(nominal, probe, sensitive) == {TDC, FULL}
    # A smooth run is never ensembled, even when it reads an unsettled claim.
    sensitive[FULL] = False
    assert ensemble_plan.unsettled_variants(nominal, probe, sensitive) == {TDC}


def test_a_flipped_claim_ensembles_its_runs():
    nominal = figures({PEAK: 10.0})
    probe = figures({(FULL, "max_peak_error_mm"): 7.0, PEAK: 10.0})  # 3c and 8 fail in it
    sensitive = {v: True for v in claims.CLAIM_VARIANTS}
    picked = ensemble_plan.unsettled_variants(nominal, probe, sensitive)
    assert picked >= {FULL, FAPC, PLAIN}  # 3c reads FULL and FAPC, 8 also PLAIN
    assert TDC not in picked and CONVENTIONAL not in picked
