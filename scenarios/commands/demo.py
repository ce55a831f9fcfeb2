"""``saferad demo``: the main job on embedded defaults.

Until the simulator and campaigns land, it runs the conventional and the SAFERad pipeline
over a generated pedestrian-crossing sequence (:func:`saferad.synthetic.crossing_sequence`)
and writes a bird's-eye PNG of one cycle for each, and a text summary with SPEC 10's figures.
"""

from __future__ import annotations

import argparse
from pathlib import Path as FsPath

import numpy as np

from saferad import Pipeline, SaferadParams, SetCounts
from saferad.plotting import new_figure, plot_cycle
from saferad.synthetic import crossing_sequence


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="demo_out", help="output folder (default: demo_out)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    parser.add_argument("--cycles", type=int, default=70, help="cycles (default: 70)")
    parser.add_argument("--rcs", type=float, default=-10.0,
                        help="RCS threshold, dBsm (default: -10)")


def run(args: argparse.Namespace) -> int:
    if args.cycles < 1:
        raise ValueError(f"--cycles must be >= 1, got {args.cycles}")
    out = FsPath(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = SaferadParams(rcs_thresh=args.rcs)
    seq = crossing_sequence(args.cycles, seed=args.seed)
    stacks = {"conventional (no regions)": Pipeline(params, treatment="none"),
              "SAFERad (posteriori regions)": Pipeline(params, treatment="posteriori")}
    counts = {name: SetCounts() for name in stacks}
    results = {name: [] for name in stacks}
    for cycle in seq:
        for name, pipe in stacks.items():
            r = pipe.step(cycle.cloud, cycle.ego_pose, cycle.path)
            counts[name].update(r, cycle.truth)
            results[name].append(r)

    # show the cycle where SAFERad clusters the most ground-truth points
    saferad_name = "SAFERad (posteriori regions)"
    gain = [int(np.count_nonzero(r.clustered & c.truth)) + 0.01 * int(r.critical.sum())
            for r, c in zip(results[saferad_name], seq, strict=True)]
    k = int(np.argmax(gain))
    fig = new_figure(ncols=2)
    for ax, name in zip(fig.subplots(1, 2), stacks, strict=True):
        plot_cycle(ax, seq[k].cloud, results[name][k], seq[k].path, params,
                   title=f"{name}, cycle {k} (t = {seq[k].time:.2f} s), "
                         f"rcs >= {params.rcs_thresh:g} dBsm")
    png = out / "birdseye.png"
    fig.savefig(png, dpi=110)

    lines = [
        "saferad demo: generated pedestrian-crossing sequence "
        f"({len(seq)} cycles, seed {args.seed}, rcs_thresh {params.rcs_thresh:g} dBsm)",
        "B = detections of the pedestrian while its straight-line motion meets the ego's "
        "within 3 s.", "",
    ]
    for name, c in counts.items():
        lines += [f"== {name}", c.table(), ""]
    base, ours = counts["conventional (no regions)"].as_dict(), counts[saferad_name].as_dict()
    lines.append(f"B not clustered: {100 * base['share_B_not_clustered']:.1f} % -> "
                 f"{100 * ours['share_B_not_clustered']:.1f} %, at filter rate "
                 f"{100 * base['filter_rate']:.2f} % -> {100 * ours['filter_rate']:.2f} %")
    summary = "\n".join(lines) + "\n"
    (out / "summary.txt").write_text(summary)
    print(summary)
    print(f"wrote {png} and {out / 'summary.txt'}")
    return 0
