"""``saferad replay``: the paper's open-loop evaluation over a RadarScenes-format folder."""

from __future__ import annotations

import argparse

HELP = "replay RadarScenes-format sequences: reachability ground truth and the paper's tables"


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
    parser.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on a dask.distributed scheduler instead (its workers must "
                             "see DATA_DIR and --out)")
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
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from saferad.replay import config_grid, run_replay
    from saferad.replay_report import write_report

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    configs = config_grid(args.rcs, args.crit, args.metric, args.treatment)
    kwargs = dict(sequences=args.sequences, configs=configs, frames_mode=args.frames,
                  workers=args.workers, progress=not args.no_progress)
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise ValueError("--scheduler needs dask.distributed: pip install "
                             "'saferad-testbed[dask]'") from None
        with Client(args.scheduler) as client:
            result = run_replay(args.data_dir, args.out,
                                executor=client.get_executor(pure=False), **kwargs)
    else:
        result = run_replay(args.data_dir, args.out, **kwargs)
    doc = result.to_json()
    report = write_report(doc, args.out)
    print(f"{doc['sequences_total']} sequences, {doc['detections']:,} detections, "
          f"{doc['frames_with_B']:,} frames with B; wrote {args.out}/results.json and {report}")
    return 0
