"""``saferad campaign run|export|report|envelope``: campaigns into a results store, and out
of it; ``envelope`` searches the avoidance envelope (:mod:`scenarios.envelope`)."""

from __future__ import annotations

import argparse
import os
import sys

from saferad.parallel import open_executor
from scenarios.campaign import iter_results, load_campaign, run_campaign
from scenarios.store import ResultStore


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    run = sub.add_parser("run", help="run a campaign file into a results store (resumes)")
    run.add_argument("file", help="campaign TOML file")
    run.add_argument("--out", required=True, help="results store (SQLite), e.g. results.sqlite")
    run.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                     help="parallel workers (default: the number of cores)")
    run.add_argument("--executor", choices=("local", "dask"), default="local",
                     help="local process pool (default) or Dask")
    run.add_argument("--scheduler", default=None,
                     help="Dask scheduler address (tcp://host:8786); without it a local "
                          "Dask cluster of --workers processes is started")
    run.add_argument("--retry-failed", action="store_true",
                     help="run again the episodes recorded as failed")
    exp = sub.add_parser("export", help="one row per episode to CSV or Parquet")
    exp.add_argument("store", help="results store (SQLite)")
    exp.add_argument("--format", choices=("csv", "parquet"), default="csv")
    exp.add_argument("--out", required=True, help="output file")
    rep = sub.add_parser("report", help="Markdown report with tables and PNG plots")
    rep.add_argument("store", help="results store (SQLite)")
    rep.add_argument("--out", required=True, help="output folder")
    env = sub.add_parser("envelope", help="bisect for the highest ego speed (or parameter) at "
                         "which a stack avoids contact on >= 95 %% of seeds (resumes)")
    env.add_argument("scenario", help="catalogue scenario, e.g. cpna")
    env.add_argument("--stack", required=True, help="perception stack, e.g. saferad@-10")
    env.add_argument("--planner", default="brake", help="planner (default brake)")
    env.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per probe (10)")
    env.add_argument("--param", default=None, metavar="NAME=lo:hi",
                     help="parameter and range to search (default: ego_speed over its "
                          "catalogue range)")
    env.add_argument("--variation", default="protocol",
                     help="trial variation: none, protocol (default) or naturalistic")
    env.add_argument("--tol", type=float, default=0.5,
                     help="stop when the bracket is this narrow (parameter units; 0.5)")
    env.add_argument("--out", required=True, help="results store (SQLite), shared with "
                     "campaigns")
    env.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                     help="parallel workers (default: the number of cores)")


def _existing_store(path: str) -> ResultStore:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"results store {path} does not exist")
    return ResultStore(path)


def run(args: argparse.Namespace) -> int:
    if args.action == "run":
        return _run(args)
    if args.action == "envelope":
        return _envelope(args)
    if args.action == "export":
        from scenarios.export import export

        with _existing_store(args.store) as store:
            n = export(store, args.out, args.format)
        print(f"wrote {n} episodes to {args.out}")
        return 0
    from scenarios.report import write_report

    with _existing_store(args.store) as store:
        rows = list(iter_results(store))
        envelopes = store.envelopes()
    md = write_report(rows, args.out, source=args.store, envelopes=envelopes)
    print(f"wrote {md}")
    return 0


def _run(args: argparse.Namespace) -> int:
    campaign = load_campaign(args.file)
    n = len(campaign.episodes())
    with ResultStore(args.out) as store, \
            open_executor(args.executor, args.workers, args.scheduler) as ex:
        counts = run_campaign(campaign, store, ex, retry_failed=args.retry_failed)
    print(f"{n} episodes: {counts['skipped']} already stored, {counts['ran']} run, "
          f"{counts['failed']} failed -> {args.out}", file=sys.stderr)
    return 0


def _envelope(args: argparse.Namespace) -> int:
    from scenarios.envelope import EnvelopeSearch, find_envelope, parse_param_range

    name, lo, hi = ("ego_speed", None, None) if args.param is None \
        else parse_param_range(args.param)
    search = EnvelopeSearch(args.scenario, args.stack, args.planner, name, lo, hi,
                            args.seeds, args.variation, args.tol).checked()
    with ResultStore(args.out) as store, open_executor("local", args.workers, None) as ex:
        env = find_envelope(search, store, ex)
    if env["status"] == "found":
        what = f"{env['value']:.2f} (fails at {env['fail_at']:.2f})"
    elif env["status"] == "above":
        what = f">= {env['hi']:g} (avoided over the whole range)"
    else:
        what = f"< {env['lo']:g} (fails at the low end)"
    print(f"{search.scenario} {search.stack} / {search.planner}: {search.param} envelope "
          f"{what}; {len(env['probes'])} probes x {search.seeds} seeds -> {args.out}")
    return 0
