"""``saferad scenarios list``: the catalogue with every parameter, default and range."""

from __future__ import annotations

import argparse

from scenarios.catalogue import CATALOGUE


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    sub.add_parser("list", help="list scenarios, parameters, defaults and ranges")


def run(args: argparse.Namespace) -> int:
    for sdef in CATALOGUE.values():
        print(f"{sdef.name}: {sdef.summary}")
        for key, p in sdef.params.items():
            unit = f" {p.unit}" if p.unit else ""
            print(f"    {key:<14} default {p.default:g}{unit}, range [{p.lo:g}, {p.hi:g}]"
                  f" — {p.help}")
    return 0
