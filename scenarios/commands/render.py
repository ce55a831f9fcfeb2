"""``saferad render``: a bird's-eye GIF of one episode per perception stack."""

from __future__ import annotations

import argparse
from pathlib import Path as FsPath

from saferad.units import KMH_PER_MPS
from scenarios.catalogue import get_scenario
from scenarios.episode import run_episode
from scenarios.render import render_episode


def parse_param(text: str) -> tuple[str, float]:
    key, sep, value = text.partition("=")
    if not sep:
        raise ValueError(f"--param takes NAME=VALUE, got {text!r}")
    try:
        return key.strip(), float(value)
    except ValueError:
        raise ValueError(f"--param {key}: {value!r} is not a number") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="catalogue name (see 'saferad scenarios list')")
    parser.add_argument("--stacks", default="rcs@-10,saferad@-10,oracle,blind",
                        help="comma list of stacks (default: rcs@-10,saferad@-10,oracle,blind)")
    parser.add_argument("--planner", default="brake", help="planner (default: brake)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="scenario parameter, repeatable")
    parser.add_argument("--seed", type=int, default=0, help="seed (default: 0)")
    parser.add_argument("--every", type=int, default=2, help="keep one cycle in N (default 2)")
    parser.add_argument("--out", default="renders", help="output folder (default: renders)")


def run(args: argparse.Namespace) -> int:
    get_scenario(args.scenario)
    params = dict(parse_param(p) for p in args.param)
    stacks = [s.strip() for s in args.stacks.split(",") if s.strip()]
    if not stacks:
        raise ValueError("--stacks is empty")
    for stack in stacks:
        result = run_episode(args.scenario, stack, args.planner, args.seed, params=params,
                             trace=True)
        name = f"{args.scenario}_{result.stack.replace('@', '_at')}_seed{args.seed}.gif"
        path = render_episode(result, FsPath(args.out) / name, every=args.every)
        outcome = (f"contact at {result.impact_speed_mps * KMH_PER_MPS:.1f} km/h" if result.contact
                   else f"no contact (min gap {result.min_gap_m:.2f} m)")
        print(f"{result.stack:>18}: {outcome}, {result.brake_events} brake event(s) -> {path}")
    return 0
