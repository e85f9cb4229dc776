"""Which runs of the reproduction get ensemble members (issue 19: speed).

The ensemble of :mod:`stewart_fapc.studies.ensemble` exists to judge claims, so only a
run that decides a claim is ensembled (issue 19: "ensemble only the runs that decide a
claim"):

1. **Probes.** A run of a variant that no claim reads (``rpc``, ``tdc-literal``:
   :data:`~stewart_fapc.studies.claims.CLAIM_VARIANTS`) is a single run: no probe member,
   ``ablation.csv`` leaves its ``chaotic`` empty (not probed). Every run of a claim
   variant gets its probe (member 1), as before.
2. **The rest of the ensemble** (members 2 .. n-1) goes to every sensitive run
   (:func:`~stewart_fapc.studies.ensemble.sensitive`) of a claim variant (the default,
   ``reproduce(settle=None)``), or, with ``settle=SETTLED``, only to a sensitive run that
   some claim of its column reads (:func:`reads`) and is not yet :func:`settled` by. With
   the nominal run and the probe of every claim variant, each claim has two margins
   (:func:`~stewart_fapc.studies.claims.margin`); a claim is settled when both are finite,
   of one sign, and the smaller exceeds :data:`SETTLED` times their difference: the probe
   moved it by less than 1 % of its distance to the criterion, so no member within a few
   times that scatter flips it, and its verdict
   (:func:`~stewart_fapc.studies.ensemble.verdict`) is the plain one. It is settled too
   when a margin is None (not measurable in a member: n/a whatever the others do) or both
   are infinite of one sign (a discrete fact, as "never within the run", in both). Any
   other claim (opposite signs, a finite against an infinite margin, or finite margins
   closer than that) is unsettled. A relay run (scatter 10-40 %) never settles the
   claims it reads; a run that is sensitive only through an LSB of the quantised sensor
   now and then (relative change 1e-5 to 1e-3) settles the claims that are far from
   their criteria.

Measured on the full reproduction (``settle=SETTLED`` against the full ensembles): the
same verdict for all 144 claims and a byte-identical ``claims_summary.md``, with 25 of the
35 sensitive claim runs ensembled (75 member runs instead of 105). It is not the default
because ``claims.md`` prints a figure that the whole ensemble spreads at its printed digits
(e.g. the conventional SMC's chattering on ``experiment-like`` / ``default``, 110-120 N over
5 members) as one value when only the nominal run and a probe that landed close to it are
there (116 N): a single number that another machine does not reproduce, which the issue's
report must not print (13 of the 144 claims.md cells in that run; one more kept its
spread but narrower).

Why 100: for a scatter like a normal one (σ), the difference d of two members is normal
with σ √2, so the range of 5 members (r ≈ 2.3 σ) exceeds 100 |d| with a probability of
about 0.56 r / (100 σ) ≈ 1.3 %; a verdict flips only when, beyond that, the claim's
margin lies inside the range.
``settle=None`` (:func:`~stewart_fapc.studies.reproduction.reproduce`) gives every
sensitive claim run the full ensemble.
"""

from __future__ import annotations

import math

from stewart_fapc.studies import claims as claims_module

SETTLED = 100.0  # a claim is settled when min |margin| > SETTLED * (the probe's change of it)


def probed(variant) -> bool:
    """Whether a run of ``variant`` ((controller, compensator)) gets a probe member: it
    decides a claim (a claim reads its figures)."""
    return tuple(variant) in claims_module.CLAIM_VARIANTS


def settled(margins, factor: float | None = SETTLED) -> bool:
    """Whether a claim's members' margins already fix its verdict beyond any scatter of
    ``factor`` times theirs (module docstring): a None margin, infinite margins of one sign,
    or finite margins of one sign whose smallest |m| exceeds ``factor`` times max - min.
    ``factor`` None: never settled (every sensitive run the full ensemble)."""
    if factor is None:
        return False
    if any(m is None for m in margins):
        return True
    if not (all(m > 0 for m in margins) or all(m < 0 for m in margins)):
        return False
    if all(math.isinf(m) for m in margins):
        return True
    if not all(math.isfinite(m) for m in margins):
        return False
    return min(abs(m) for m in margins) > factor * (max(margins) - min(margins))


def _judged(figures: dict) -> list:
    """Per claim: (holds, margin, figure values), what a claim reads off the runs."""
    return [(c.holds, c.margin, [f.value for f in c.figures])
            for c in claims_module.judge_claims(figures)]


def reads(figures: dict) -> dict:
    """variant -> the indices of the claims (judge_claims order) that read its run: those
    whose verdict, margin or figures change when every figure of that run is replaced by
    another value (two finite values, so no coincidence hides a claim). ``figures``: a
    run_figures per claim variant (their keys are kept)."""
    base = _judged(figures)
    out = {}
    for variant in claims_module.CLAIM_VARIANTS:
        changed = set()
        for value in (1.2345, 2.3456):
            other = _judged({**figures, variant: {k: value for k in figures[variant]}})
            changed |= {i for i, (a, b) in enumerate(zip(base, other))
                        if repr(a) != repr(b)}
        out[variant] = changed
    return out


def unsettled_variants(nominal: dict, probe: dict, sensitive: dict,
                       factor: float | None = SETTLED) -> set:
    """The claim variants of one (scenario, preset) that get the rest of their ensemble.

    ``nominal``, ``probe``: (controller, compensator) -> run_figures of the nominal run and
    of its probe member, for every claim variant; ``sensitive``: variant -> whether its
    probe moved its figures. Returned: each sensitive variant that a claim :func:`reads`
    which its two joint members (every variant's nominal, and every variant's probe) do
    not :func:`settled`."""
    chaotic = {v for v in claims_module.CLAIM_VARIANTS if sensitive[v]}
    if not chaotic:
        return set()
    margins = zip(*([c.margin for c in claims_module.judge_claims(f)] for f in (nominal, probe)))
    open_claims = {i for i, m in enumerate(margins) if not settled(list(m), factor)}
    return {v for v, claims in reads(nominal).items() if v in chaotic and claims & open_claims}


__all__ = ["SETTLED", "probed", "reads", "settled", "unsettled_variants"]
