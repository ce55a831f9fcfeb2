"""``saferad campaign run|export|report``: campaigns into a results store, and out of it.

Exit codes of ``campaign run``: 0 every episode stored ok; 1 the run finished but some
episodes failed (stored as failed; ``--retry-failed`` runs them again); 2 an error, one
line on stderr, nothing written; 130 / 143 stopped by SIGINT (Ctrl-C) / SIGTERM: queued
episodes cancelled, finished ones kept, the same command resumes.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

#: exit codes of ``campaign run``
EXIT_OK, EXIT_FAILED, EXIT_ERROR = 0, 1, 2
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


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
    run.add_argument("--append", action="store_true",
                     help="add a different campaign to a store that already holds one")
    run.add_argument("--dry-run", action="store_true",
                     help="print the episode count and an ETA; run and write nothing")
    exp = sub.add_parser("export", help="one row per episode to CSV or Parquet")
    exp.add_argument("store", help="results store (SQLite)")
    exp.add_argument("--format", choices=("csv", "parquet"), default=None,
                     help="default: from the extension of --out (.csv, .parquet)")
    exp.add_argument("--out", required=True, help="output file")
    rep = sub.add_parser("report", help="HTML report (index.html) and Markdown report "
                                        "(report.md) with tables and plots")
    rep.add_argument("store", help="results store (SQLite)")
    rep.add_argument("--out", required=True, help="output folder")


def run(args: argparse.Namespace) -> int:
    from scenarios.store import ResultStore

    if args.action == "run":
        return _run(args)
    if args.action == "export":
        from scenarios.export import export, export_format

        fmt = export_format(args.out, args.format)
        with ResultStore(args.store, readonly=True) as store:
            n = export(store, args.out, fmt, source=args.store)
        print(f"wrote {n} episodes to {args.out}")
        return 0
    from scenarios.campaign import iter_results
    from scenarios.html_report import write_html_report
    from scenarios.provenance import provenance_lines
    from scenarios.report import write_report

    with ResultStore(args.store, readonly=True) as store:
        rows = list(iter_results(store))
        meta = store.meta()
    md = write_report(rows, args.out, source=args.store, extra=provenance_lines(meta), html=True)
    page = write_html_report(rows, args.out, source=args.store, provenance=meta)
    print(f"wrote {page} and {md}")
    return 0


@contextmanager
def _stop_on_signals() -> Iterator[tuple[threading.Event, list[int]]]:
    """SIGINT and SIGTERM set an event (the campaign loop stops at its next check). A signal
    this process was started with ignored (``nohup``, ``cmd &`` in a script) stays ignored."""
    stop, got = threading.Event(), []

    def handler(signum: int, _frame: object) -> None:
        got.append(signum)
        stop.set()

    old = {s: signal.signal(s, handler) for s in EXIT_SIGNAL
           if signal.getsignal(s) is not signal.SIG_IGN}
    try:
        yield stop, got
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _run(args: argparse.Namespace) -> int:
    from saferad.parallel import check_executor, open_executor
    from scenarios.campaign import CampaignInterrupted, load_campaign, run_campaign
    from scenarios.provenance import begin_run, end_run
    from scenarios.store import ResultStore

    check_executor(args.executor, args.workers, args.scheduler)
    campaign = load_campaign(args.file)
    n = len(campaign.episodes())
    if args.dry_run:
        return _dry_run(args, campaign, n)
    if os.path.isfile(args.out) and os.path.getsize(args.out):  # refuse before any write
        from scenarios.provenance import check_campaign

        with ResultStore(args.out, readonly=True) as probe:
            check_campaign(probe, campaign, args.file, append=args.append)
    with _stop_on_signals() as (stop, got), ResultStore(args.out) as store:
        record = begin_run(store, campaign, args.file, append=args.append,
                           argv=getattr(args, "command_line", None))
        try:
            with open_executor(args.executor, args.workers, args.scheduler) as ex:
                counts = run_campaign(campaign, store, ex, retry_failed=args.retry_failed,
                                      stop=stop)
        except CampaignInterrupted as exc:
            counts = exc.counts
            end_run(store, record, "interrupted", counts)
            stored = len(store.done_keys() & set(campaign.episodes()))
            name = signal.Signals(got[0]).name if got else "a signal"
            print(f"\nstopped by {name}: {counts['ran']} episodes run now, {stored} of {n} "
                  f"stored in {args.out}, {counts['cancelled']} not run; run the same "
                  "command again to resume", file=sys.stderr)
            return EXIT_SIGNAL.get(got[0] if got else signal.SIGINT, 130)
        except BaseException:
            end_run(store, record, "error")
            raise
        end_run(store, record, "failed" if counts["failed"] else "complete", counts)
    print(f"{n} episodes: {counts['skipped']} already stored, {counts['ran']} run, "
          f"{counts['failed']} failed -> {args.out}", file=sys.stderr)
    if counts["failed"]:
        print(f"{counts['failed']} episodes failed (their tracebacks are in the store's error "
              "column); fix the cause and run again with --retry-failed", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _dry_run(args: argparse.Namespace, campaign: object, n: int) -> int:
    """Print the episode count, what the store already holds and an ETA; write nothing."""
    from scenarios.campaign import run_key
    from scenarios.provenance import check_campaign
    from scenarios.store import ResultStore

    todo, per_episode, source = n, None, ""
    if os.path.exists(args.out):
        with ResultStore(args.out, readonly=True) as store:
            check_campaign(store, campaign, args.file, append=args.append)
            done = store.done_keys()
            if args.retry_failed:
                done -= store.failed_keys()
            todo = sum(k not in done for k in campaign.episodes())
            per_episode = store.mean_wall_time()
            source = "the mean of the stored episodes"
    if per_episode is None and todo:
        first = campaign.episodes()[0]
        run_key(first)  # warm-up (imports, compiled-code cache); nothing is stored
        t0 = time.perf_counter()
        run_key(first)
        per_episode, source = time.perf_counter() - t0, "one episode timed now"
    eta = (per_episode or 0.0) * todo / max(1, args.workers)
    print(f"{n} episodes ({len(campaign.scenarios)} scenario parameter sets x "
          f"{len(campaign.stacks)} stacks x {len(campaign.planners)} planners x "
          f"{len(campaign.seeds)} seeds); {n - todo} already stored, {todo} to run")
    if todo:
        print(f"ETA ~{_duration(eta)} with {args.workers} workers "
              f"({per_episode:.2f} s per episode, {source})")
    return EXIT_OK


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"
