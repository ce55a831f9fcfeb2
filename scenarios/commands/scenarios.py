"""``saferad scenarios list``: the catalogue with every parameter, default and range, and
where each scenario comes from ("Euro NCAP <code>" or "testbed")."""

from __future__ import annotations

import argparse

from scenarios.catalogue import CATALOGUE, VARIATIONS, Choice


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    sub.add_parser("list", help="list scenarios, parameters, defaults and ranges")


def run(args: argparse.Namespace) -> int:
    for sdef in CATALOGUE.values():
        print(f"{sdef.name} [{sdef.source}]: {sdef.summary}")
        for key, p in sdef.params.items():
            if isinstance(p, Choice):
                print(f"    {key:<14} default {p.default}, one of {', '.join(p.options)}"
                      f" — {p.help}")
                continue
            unit = f" {p.unit}" if p.unit else ""
            values = ", ".join(f"{g:g}" for g in sorted(p.grid))
            grid = f"; protocol values {values}" if p.grid else ""
            print(f"    {key:<14} default {p.default:g}{unit}, range [{p.lo:g}, {p.hi:g}]"
                  f" — {p.help}{grid}")
    print(f"\nvariation (campaign key / run_episode argument): {', '.join(VARIATIONS)}")
    return 0
