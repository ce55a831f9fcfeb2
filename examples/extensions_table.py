"""The README's extension table from a results store of ``examples/extensions.toml``.

Only episodes every stack ran (the paired design) count. Per stack, over the critical
scenarios (all but ``benign``): contact rate with its 95 %
Wilson interval, mean impact speed of the contacts, and the paired exact McNemar test against
``saferad@-10`` (two-sided ``scipy.stats.binomtest`` on the discordant seed pairs; ``+a/-b``
= a pairs only the baseline hit, b only this stack). Over every episode (``benign``
included): false brakes per km driven (by cause, where the store has it), filter rate
``|F|/|R|`` and ``|B n C| / |B|``.

Run: ``python examples/extensions_table.py ext.sqlite [--baseline saferad@-10]``
"""

from __future__ import annotations

import argparse
from collections import defaultdict

from scipy.stats import binomtest

from scenarios.report import wilson
from scenarios.store import ResultStore


def load(path: str) -> dict[str, dict[tuple, dict]]:
    """``{stack: {(scenario, params, planner, seed): result}}`` of the finished episodes."""
    out: dict[str, dict[tuple, dict]] = defaultdict(dict)
    with ResultStore(path, readonly=True) as store:
        for row in store.rows():
            if row.status == "ok" and row.result is not None:
                k = row.key
                out[k.stack][(k.scenario, k.params, k.planner, k.seed)] = row.result
    return out


def table(runs: dict[str, dict[tuple, dict]], baseline: str) -> list[str]:
    common = set.intersection(*(set(r) for r in runs.values())) if runs else set()
    runs = {s: {k: v for k, v in r.items() if k in common} for s, r in runs.items()}
    base = runs.get(baseline, {})
    lines = ["| stack | episodes | contact rate (95 % CI) | mean impact km/h | McNemar p vs "
             f"{baseline} (+/-) | false brakes/km (by cause) | filter rate | B∩C/B |",
             "|---|---|---|---|---|---|---|---|"]
    for stack, res in runs.items():
        crit = {k: r for k, r in res.items() if k[0] != "benign"}
        n = len(crit)
        hits = [r for r in crit.values() if r["contact"]]
        lo, hi = wilson(len(hits), n)
        v = sum(r["impact_speed_mps"] for r in hits) / len(hits) * 3.6 if hits else 0.0
        better = sum(1 for k, r in crit.items() if k in base and base[k]["contact"]
                     and not r["contact"])
        worse = sum(1 for k, r in crit.items() if k in base and not base[k]["contact"]
                    and r["contact"])
        p = binomtest(better, better + worse, 0.5).pvalue if better + worse else 1.0
        km = sum(r["distance_m"] for r in res.values()) / 1000
        fb = sum(r["false_brakes"] for r in res.values()) / km if km else float("nan")
        causes: dict[str, float] = defaultdict(float)
        for r in res.values():
            for cause, k in (r.get("false_brakes_by_cause") or {}).items():
                causes[cause] += k / km
        by = ", ".join(f"{c} {v:.2f}" for c, v in sorted(causes.items()) if v)
        sc = [r["set_counts"] for r in res.values() if r.get("set_counts")]
        f_rate = sum(s["F"] for s in sc) / max(1, sum(s["R"] for s in sc)) if sc else None
        bc = sum(s["BC"] for s in sc) / max(1, sum(s["B"] for s in sc)) if sc else None
        pct = (lambda x: "–" if x is None else f"{100 * x:.1f} %")  # noqa: E731
        lines.append(f"| `{stack}` | {n} | {100 * len(hits) / n:.1f} % "
                     f"({100 * lo:.1f}–{100 * hi:.1f}) | {v:.1f} | "
                     f"{'–' if stack == baseline else f'{p:.3g} (+{better}/-{worse})'} | "
                     f"{fb:.2f}{f' ({by})' if by else ''} | {pct(f_rate)} | {pct(bc)} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--baseline", default="saferad@-10")
    args = ap.parse_args()
    print("\n".join(table(load(args.store), args.baseline)))


if __name__ == "__main__":
    main()
