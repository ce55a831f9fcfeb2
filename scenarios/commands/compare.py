"""``saferad compare``: two RadarScenes-format data sets side by side (e.g. real vs simulated)."""

from __future__ import annotations

import argparse


def _words(text: str) -> tuple[str, ...]:
    return tuple(v.strip() for v in text.split(",") if v.strip())


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir_a", metavar="DIR_A", help="first data folder (e.g. RadarScenes)")
    parser.add_argument("dir_b", metavar="DIR_B", help="second data folder (e.g. an export)")
    parser.add_argument("--out", required=True, help="output folder (compare.md, plots)")
    parser.add_argument("--names", type=_words, default=None,
                        help="labels for A and B, comma separated (default: folder names)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from saferad.openloop.compare import dataset_stats, write_comparison

    names = args.names or (None, None)
    if len(names) != 2:
        raise ValueError(f"--names needs two labels, got {list(names)}")
    a = dataset_stats(args.dir_a, names[0], progress=not args.no_progress)
    b = dataset_stats(args.dir_b, names[1], progress=not args.no_progress)
    if a.name == b.name:
        a.name, b.name = f"A: {a.name}", f"B: {b.name}"
    path = write_comparison(a, b, args.out)
    print(f"{a.name}: {a.detections:,} detections, {b.name}: {b.detections:,}; wrote {path}")
    return 0
