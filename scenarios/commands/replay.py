"""``saferad replay``: the paper's open-loop evaluation over a RadarScenes-format folder."""

from __future__ import annotations

import argparse
import os
import sys


def _floats(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a comma list of numbers, got {text!r}") from None


def _words(text: str) -> tuple[str, ...]:
    return tuple(v.strip() for v in text.split(",") if v.strip())


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("data_dir", metavar="DATA_DIR",
                        help="RadarScenes data folder (holding sequence_<N>/)")
    parser.add_argument("--out", required=True, help="output folder (results.json, report.md)")
    parser.add_argument("--sequences", type=_words, default=None,
                        help="comma list of sequences (names or numbers); default all")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="parallel workers over sequences (default: the number of cores; "
                             "1 runs in this process)")
    parser.add_argument("--executor", choices=("local", "dask"), default="local",
                        help="local process pool (default) or Dask, as for campaigns")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler address (tcp://host:8786; its workers must see "
                             "DATA_DIR and --out); without it a local Dask cluster of "
                             "--workers processes is started")
    parser.add_argument("--frames", choices=("merged", "per-scan"), default="merged",
                        help="one cloud per cycle of all radars (default) or per scan")
    parser.add_argument("--rcs", type=_floats, default=(0.0, -5.0, -10.0, -15.0),
                        help="RCS thresholds, dBsm (default 0,-5,-10,-15; write --rcs=-10,-15)")
    parser.add_argument("--crit", type=_floats, default=(0.1, 0.35),
                        help="criticality thresholds (default 0.1,0.35)")
    parser.add_argument("--metric", type=_words, default=("drive_tube", "velocity"),
                        help="drive_tube,velocity (default both)")
    parser.add_argument("--treatment", type=_words, default=("none", "posteriori"),
                        help="none,posteriori (default both)")
    parser.add_argument("--extensions", action="append", default=[], metavar="FIELD=N,...",
                        help="SPEC 14 extensions as extra configurations: every grid cell "
                             "again with these SaferadParams fields (accumulate, "
                             "min_pts_critical, a_priori), e.g. accumulate=3,min_pts_critical=2; "
                             "repeat the option for several sets")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from saferad.openloop.replay import (
        config_grid,
        parse_extensions,
        run_replay,
        with_extensions,
    )
    from saferad.openloop.replay_report import write_report
    from saferad.parallel import open_executor

    ext = [parse_extensions(e) for e in args.extensions]
    configs = with_extensions(config_grid(args.rcs, args.crit, args.metric, args.treatment),
                              ext)
    kwargs = dict(sequences=args.sequences, configs=configs, frames_mode=args.frames,
                  progress=not args.no_progress)
    if args.executor == "local" and args.workers == 1 and not args.scheduler:
        result = run_replay(args.data_dir, args.out, **kwargs)  # in this process
    else:
        with open_executor(args.executor, args.workers, args.scheduler) as ex:
            result = run_replay(args.data_dir, args.out, executor=ex, **kwargs)
    doc = result.to_json()
    report = write_report(doc, args.out)
    print(f"{doc['sequences_total']} sequences, {doc['detections']:,} detections, "
          f"{doc['frames_with_B']:,} frames with B; wrote {args.out}/results.json and {report}")
    if doc.get("duplicate_scans"):
        print(f"warning: {doc['duplicate_scans']:,} scans were lost to a repeated timestamp "
              "in scenes.json (see results.json, per sequence)", file=sys.stderr)
    return 0
