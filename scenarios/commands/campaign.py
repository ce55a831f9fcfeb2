"""``saferad campaign run|export|report``: campaigns into a results store, and out of it."""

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
    rep = sub.add_parser("report", help="HTML report (index.html) and Markdown report "
                                        "(report.md) with tables and plots")
    rep.add_argument("store", help="results store (SQLite)")
    rep.add_argument("--out", required=True, help="output folder")


def _existing_store(path: str) -> ResultStore:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"results store {path} does not exist")
    return ResultStore(path)


def run(args: argparse.Namespace) -> int:
    if args.action == "run":
        return _run(args)
    if args.action == "export":
        from scenarios.export import export

        with _existing_store(args.store) as store:
            n = export(store, args.out, args.format)
        print(f"wrote {n} episodes to {args.out}")
        return 0
    from scenarios.html_report import write_html_report
    from scenarios.report import write_report

    with _existing_store(args.store) as store:
        rows = list(iter_results(store))
    md = write_report(rows, args.out, source=args.store, html=True)
    page = write_html_report(rows, args.out, source=args.store)
    print(f"wrote {page} and {md}")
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
