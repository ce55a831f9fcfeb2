"""Avoidance envelopes: the highest parameter value at which a stack still avoids contact.

``saferad campaign envelope SCENARIO --stack S --planner P [--seeds N] [--param NAME=lo:hi]``
bisects over the ego speed (or another numeric scenario parameter) for the highest value
at which the stack avoids contact on at least 95 % of the seeds. It assumes avoidance gets
no easier as the value grows (true of the ego speed; check it for other parameters).

1. probe ``lo``: failing there, the envelope lies below the range (``status = "below"``);
2. probe ``hi``: passing there, it covers the range (``"above"``);
3. otherwise halve the bracket [pass, fail] until it is at most ``tol`` wide
   (``"found"``: ``value`` passes, ``fail_at`` fails).

Every probe is a one-grid-point campaign run through :func:`scenarios.campaign.run_campaign`
into the same results store as campaigns, so an interrupted search resumes where it stopped
(stored episodes are not run again) and the probes' episodes show up in the campaign report
like any others. The envelope itself is stored with
:meth:`scenarios.store.ResultStore.record_envelope`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

from scenarios.campaign import Campaign, run_campaign
from scenarios.catalogue import Param, check_variation, get_scenario, resolve_params
from scenarios.stacks import canonical_planner, parse_stack
from scenarios.store import ResultStore, canonical_params

THRESHOLD = 0.95  # share of seeds that must avoid contact


def parse_param_range(text: str) -> tuple[str, float, float]:
    """``"NAME=lo:hi"`` -> (name, lo, hi); one-line ValueError otherwise."""
    name, sep, rng = text.partition("=")
    lo_s, sep2, hi_s = rng.partition(":")
    try:
        if not (sep and sep2 and name):
            raise ValueError
        lo, hi = float(lo_s), float(hi_s)
    except ValueError:
        raise ValueError(f"--param must be NAME=lo:hi, e.g. ego_speed=10:30, got {text!r}") \
            from None
    return name.strip(), lo, hi


@dataclass(frozen=True)
class EnvelopeSearch:
    """One search: scenario, stack, planner, searched parameter and range (default: the
    parameter's catalogue range), seeds (0..n-1), variation, bracket width ``tol`` (the
    parameter's unit) and the other parameters held fixed."""

    scenario: str
    stack: str
    planner: str = "track"
    param: str = "ego_speed"
    lo: float | None = None
    hi: float | None = None
    seeds: int = 10
    variation: str = "protocol"
    tol: float = 0.5
    fixed: dict[str, Any] = field(default_factory=dict)

    def checked(self) -> EnvelopeSearch:
        """This search with stack name normalised and range filled in; ValueError if any
        part is invalid (nothing is run or written)."""
        sdef = get_scenario(self.scenario)
        p = sdef.params.get(self.param)
        if not isinstance(p, Param):
            numeric = [k for k, v in sdef.params.items() if isinstance(v, Param)]
            raise ValueError(f"scenario {self.scenario!r} has no numeric parameter "
                             f"{self.param!r}; valid: {', '.join(numeric)}")
        lo = p.lo if self.lo is None else float(self.lo)
        hi = p.hi if self.hi is None else float(self.hi)
        if not lo < hi:
            raise ValueError(f"envelope range must have lo < hi, got {lo}:{hi}")
        for v in (lo, hi):
            resolve_params(self.scenario, {**self.fixed, self.param: v})
        if isinstance(self.seeds, bool) or not isinstance(self.seeds, int) or self.seeds < 1:
            raise ValueError(f"--seeds must be an integer >= 1, got {self.seeds!r}")
        if not (isinstance(self.tol, (int, float)) and self.tol > 0 and math.isfinite(self.tol)):
            raise ValueError(f"--tol must be > 0, got {self.tol!r}")
        check_variation(self.variation)
        return EnvelopeSearch(self.scenario, parse_stack(self.stack).name,
                              canonical_planner(self.planner),
                              self.param, lo, hi, self.seeds, self.variation, float(self.tol),
                              dict(self.fixed))


def _probe(search: EnvelopeSearch, value: float, store: ResultStore, executor: Executor,
           progress: bool) -> dict[str, Any]:
    params = resolve_params(search.scenario, {**search.fixed, search.param: round(value, 6)})
    campaign = Campaign(((search.scenario, params),), (search.stack,), (search.planner,),
                        tuple(range(search.seeds)), search.variation)
    run_campaign(campaign, store, executor, progress=progress)
    keys = set(campaign.episodes())
    rows = [r for r in store.rows() if r.key in keys]
    failed = [r for r in rows if r.status != "ok"]
    if failed or len(rows) != len(keys):
        raise RuntimeError(f"{len(failed)} of {len(keys)} episodes at {search.param}="
                           f"{value:g} failed or are missing; rerun with `campaign run "
                           "--retry-failed` semantics after fixing the cause")
    avoided = sum(not r.result["contact"] for r in rows)
    return {"value": float(params[search.param]), "avoided": avoided, "seeds": len(rows),
            "passes": avoided / len(rows) >= THRESHOLD}


def bisect_envelope(passes: Callable[[float], bool], lo: float, hi: float, tol: float
                    ) -> dict[str, Any]:
    """The bisection on its own: ``passes(value)`` says whether the stack avoids contact
    often enough there. Returns ``status`` ("below", "above", "found"), ``value`` (the
    highest passing value seen; NaN if none) and ``fail_at`` (the lowest failing one)."""
    if not passes(lo):
        return {"status": "below", "value": math.nan, "fail_at": lo}
    if passes(hi):
        return {"status": "above", "value": hi, "fail_at": math.nan}
    a, b = lo, hi
    while b - a > tol + 1e-9:
        m = (a + b) / 2
        if passes(m):
            a = m
        else:
            b = m
    return {"status": "found", "value": a, "fail_at": b}


def find_envelope(search: EnvelopeSearch, store: ResultStore, executor: Executor, *,
                  progress: bool = False) -> dict[str, Any]:
    """Run the bisection (resuming from ``store``), record and return the envelope."""
    search = search.checked()
    probes: list[dict[str, Any]] = []

    def ok(v: float) -> bool:
        probes.append(_probe(search, v, store, executor, progress))
        return probes[-1]["passes"]

    out: dict[str, Any] = {"lo": search.lo, "hi": search.hi, "seeds": search.seeds,
                           "variation": search.variation, "tol": search.tol,
                           "threshold": THRESHOLD}
    out.update(bisect_envelope(ok, search.lo, search.hi, search.tol))
    out["probes"] = probes
    fixed = resolve_params(search.scenario, {**search.fixed, search.param: search.lo})
    fixed.pop(search.param)
    if search.variation != "none":
        fixed["variation"] = search.variation
    store.record_envelope(search.scenario, canonical_params(fixed), search.param, search.stack,
                          search.planner, out)
    return out
