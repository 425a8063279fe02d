"""Sequential comparison of a campaign's controllers: stop once every pair is decided at the chosen error rate.

A campaign with ``--sequential`` looks at its results at pre-planned points — after 25, 50,
75 and 100 % of its N episodes per controller (:func:`looks_for`) — and stops as soon as
every pair of controllers is decided (in the spirit of TRI's STEP work on sequential policy
comparison: spend evaluation episodes where a question is still open, not where it is
settled). At a look with n episodes, only the first n episode indices that *every* controller
has finished count (the pairs are the same scenes), in index order, so the decision does not
depend on which worker finished first.

The test at each look is :func:`executive.evaluation.stats.sequential_compare`: the one-sided
Boschloo test of "A succeeds more often than B" against a level from Pocock's α-spending over
the looks. Both directions are tested, each with α/2, so that neither controller is favoured
in advance.

**Guarantee** (per pair): if the two controllers' episodes were independent Bernoulli trials,
the probability of ever declaring a direction that is false is at most α (0.05), whatever the
true rates, because the looks are fixed in advance and the levels spent over looks and
directions sum to α (a union bound; Boschloo's p is exact for independent arms). Our arms are
paired — the same scenes — and positively correlated outcomes make the unpaired test
conservative in practice, but the bound is only proven for independent arms. With several
pairs the guarantee is per pair, not family-wise. There is no futility stopping: a pair whose
rates are equal stays "continue" until the last look, where it ends "no difference shown".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from executive.evaluation.records import EpisodeRecord
from executive.evaluation.stats import sequential_compare, sequential_plan

__all__ = ["LOOK_FRACTIONS", "looks_for", "decide", "settled"]

#: The planned looks, as fractions of the campaign's N.
LOOK_FRACTIONS: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)


def looks_for(n: int) -> tuple[int, ...]:
    """The per-controller episode counts of the looks for a campaign of ``n`` (increasing, each ≥ 1)."""
    out: list[int] = []
    for f in LOOK_FRACTIONS:
        k = max(1, math.ceil(f * n))
        if not out or k > out[-1]:
            out.append(k)
    return tuple(out)


def _prefix(records: Sequence[EpisodeRecord], a: str, b: str) -> tuple[list[bool], list[bool]]:
    """Outcomes of a and b on episodes 0, 1, … as long as both have finished each one."""
    ra = {r.index: r.success for r in records if r.controller == a}
    rb = {r.index: r.success for r in records if r.controller == b}
    xa, xb = [], []
    i = 0
    while i in ra and i in rb:
        xa.append(ra[i])
        xb.append(rb[i])
        i += 1
    return xa, xb


def decide(records: Sequence[EpisodeRecord], controllers: Sequence[str], n: int, *, alpha: float = 0.05
           ) -> list[dict[str, Any]]:
    """Each pair's sequential decision so far: ``{a, b, decision, look, n, p_value, level}``.

    ``decision`` is ``"<a> > <b>"`` (or the reverse), ``"continue"`` (the next look's episodes
    are not all in yet) or ``"no difference shown"`` (the last look passed without a decision).
    """
    looks = looks_for(n)
    plan = sequential_plan(looks, alpha=alpha / 2, spending="pocock")
    out = []
    for i, a in enumerate(controllers):
        for b in controllers[i + 1:]:
            xa, xb = _prefix(records, a, b)
            ab, ba = sequential_compare(xa, xb, plan), sequential_compare(xb, xa, plan)
            if ab.decision == "A > B" or ba.decision == "A > B":
                win, res = ((a, b), ab) if ab.decision == "A > B" else ((b, a), ba)
                decision = f"{win[0]} > {win[1]}"
            else:
                res = ab if (ab.p_value or 1.0) <= (ba.p_value or 1.0) else ba
                decision = "no difference shown" if ab.decision == "not supported" else "continue"
            out.append({"a": a, "b": b, "decision": decision, "look": res.look, "looks": list(looks), "n": res.n,
                        "p_value": res.p_value, "level": res.threshold})
    return out


def settled(decisions: Sequence[dict[str, Any]]) -> bool:
    """Every pair is decided (a direction, or no difference at the last look): the campaign may stop."""
    return bool(decisions) and all(d["decision"] != "continue" for d in decisions)
