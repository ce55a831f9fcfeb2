"""Compare two RadarScenes-format data sets on the statistics a radar engineer checks first.

For each data set, streamed sequence by sequence into fixed-bin histograms (constant memory,
so the full 100 M-detection set fits): detections per scan; detections per object per scan
by class and range; RCS by class and range; measured and compensated radial velocity;
clutter share. Two data sets are held against each other with the 1-D Wasserstein distance
of each histogram pair (computed on the shared bins, exact up to the bin width) and the
difference of the shares.

Definitions [decided]: a scan is one radar's scan (``scenes.json`` entry); an object is a
``track_id`` within one scan; range is the distance from the rear-axle centre in the scan's
car frame (m), for an object the mean over its points; classes are RadarScenes'
``ClassificationLabel`` groups; *clutter* is a STATIC-labelled detection with
``|vr_compensated| >= 0.5 m/s`` (it looks like a mover but belongs to no object). Rows with
NaN in a pipeline field are left out, as in the replay.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from scipy.stats import wasserstein_distance

from saferad.radarscenes import (
    LABEL_GROUPS,
    build_frames,
    list_sequences,
    read_sequence,
    resolve_data_dir,
)

#: ClassificationLabel groups of the raw label ids (plain ints, as the histograms key them).
CLASSES: dict[str, tuple[int, ...]] = {k: tuple(int(v) for v in ids)
                                       for k, ids in LABEL_GROUPS.items()}
RANGE_EDGES: tuple[float, ...] = (0.0, 5.0, 10.0, 20.0, 40.0, np.inf)
#: name -> (low, high, bin width); values outside are clipped into the end bins
BINS: dict[str, tuple[float, float, float]] = {
    "det_per_scan": (0.0, 400.0, 1.0), "pts_per_object": (0.0, 100.0, 1.0),
    "rcs": (-40.0, 40.0, 0.25), "vr": (-40.0, 40.0, 0.1), "vr_comp": (-20.0, 20.0, 0.05),
}
CLUTTER_VR = 0.5


def _edges(kind: str) -> np.ndarray:
    lo, hi, w = BINS[kind]
    return lo + w * np.arange(int(round((hi - lo) / w)) + 1)


def _hist(kind: str, values: np.ndarray) -> np.ndarray:
    lo, hi, w = BINS[kind]
    n = int(round((hi - lo) / w))
    idx = np.clip(np.floor((np.asarray(values, dtype=np.float64) - lo) / w), 0, n - 1)
    return np.bincount(idx.astype(np.int64), minlength=n)


def _range_bin(r: np.ndarray) -> np.ndarray:
    return np.searchsorted(np.asarray(RANGE_EDGES[1:-1]), r, side="right")


def _range_labels() -> list[str]:
    e = RANGE_EDGES
    return [f"{e[i]:g}-{e[i + 1]:g} m" if np.isfinite(e[i + 1]) else f">= {e[i]:g} m"
            for i in range(len(e) - 1)]


@dataclass
class DatasetStats:
    """Histograms of one data set; ``+`` merges two (e.g. from different sequences)."""

    name: str
    sequences: int = 0
    scans: int = 0
    detections: int = 0
    static: int = 0
    clutter: int = 0
    hists: dict[str, np.ndarray] = field(default_factory=dict)

    def add(self, key: str, kind: str, values: np.ndarray) -> None:
        h = _hist(kind, values)
        if key in self.hists:
            self.hists[key] += h
        else:
            self.hists[key] = h

    def __add__(self, other: DatasetStats) -> DatasetStats:
        out = DatasetStats(self.name, self.sequences + other.sequences, self.scans + other.scans,
                           self.detections + other.detections, self.static + other.static,
                           self.clutter + other.clutter, {k: v.copy() for k, v in
                                                          self.hists.items()})
        for k, v in other.hists.items():
            out.hists[k] = out.hists[k] + v if k in out.hists else v.copy()
        return out

    @property
    def clutter_share(self) -> float:
        return self.clutter / self.detections if self.detections else float("nan")

    @property
    def static_share(self) -> float:
        return self.static / self.detections if self.detections else float("nan")


def sequence_stats(folder: str | os.PathLike[str], name: str = "") -> DatasetStats:
    """The statistics of one sequence."""
    seq = read_sequence(folder)
    fr = build_frames(seq, "per-scan")
    st = DatasetStats(name, sequences=1, scans=len(fr), detections=fr.n_points)
    st.add("det_per_scan", "det_per_scan", np.diff(fr.offsets))
    rng = np.hypot(fr.x, fr.y)
    rbin = _range_bin(rng)
    static = np.isin(fr.label, CLASSES["static"])
    st.static = int(np.count_nonzero(static))
    st.clutter = int(np.count_nonzero(static & (np.abs(fr.vr_comp) >= CLUTTER_VR)))
    st.add("vr", "vr", fr.vr)
    st.add("vr_comp", "vr_comp", fr.vr_comp)
    st.add("vr_comp/static", "vr_comp", fr.vr_comp[static])
    st.add("vr_comp/object", "vr_comp", fr.vr_comp[~static])
    # objects per scan: (scan, track) groups
    tracked = np.flatnonzero(fr.track >= 0)
    if tracked.shape[0]:
        key = fr.frame[tracked] * (int(fr.track.max()) + 1) + fr.track[tracked]
        _, first, inv, cnt = np.unique(key, return_index=True, return_inverse=True,
                                       return_counts=True)
        obj_range = np.bincount(inv.ravel(), weights=rng[tracked]) / cnt
        obj_label = fr.label[tracked][first]
        obj_rbin = _range_bin(obj_range)
    for cls, ids in CLASSES.items():
        m = np.isin(fr.label, ids)
        if m.any():
            st.add(f"rcs/{cls}", "rcs", fr.rcs[m])
            for b in np.unique(rbin[m]).tolist():
                st.add(f"rcs/{cls}/{b}", "rcs", fr.rcs[m & (rbin == b)])
        if tracked.shape[0] and cls != "static":
            om = np.isin(obj_label, ids)
            if om.any():
                st.add(f"pts_per_object/{cls}", "pts_per_object", cnt[om])
                for b in np.unique(obj_rbin[om]).tolist():
                    st.add(f"pts_per_object/{cls}/{b}", "pts_per_object",
                           cnt[om & (obj_rbin == b)])
    return st


def dataset_stats(data_dir: str | os.PathLike[str], name: str | None = None,
                  sequences: Sequence[str] | None = None, progress: bool = False
                  ) -> DatasetStats:
    """Statistics of a whole data folder (all its sequences, or ``sequences``)."""
    from tqdm import tqdm

    root = resolve_data_dir(data_dir)
    names = list_sequences(root) if sequences is None else list(sequences)
    total = DatasetStats(name or root.name)
    for n in tqdm(names, desc=f"stats {total.name}", unit="seq", disable=not progress):
        total = total + sequence_stats(root / n, total.name)
    return total


# -------------------------------------------------------------------------- distances
def wasserstein(kind: str, ha: np.ndarray | None, hb: np.ndarray | None) -> float:
    """W1 between two histograms on the same bins (NaN when one is empty), in the unit."""
    if ha is None or hb is None or ha.sum() == 0 or hb.sum() == 0:
        return float("nan")
    lo, _, w = BINS[kind]
    centres = lo + w * np.arange(ha.shape[0])  # any common offset leaves W1 unchanged
    return float(wasserstein_distance(centres, centres, ha, hb))


def hist_mean(kind: str, h: np.ndarray | None) -> float:
    if h is None or h.sum() == 0:
        return float("nan")
    lo, _, w = BINS[kind]
    integer = kind in ("det_per_scan", "pts_per_object")
    centres = lo + w * np.arange(h.shape[0]) + (0.0 if integer else 0.5 * w)
    return float((centres * h).sum() / h.sum())


def _kind(key: str) -> str:
    head = key.split("/")[0]
    return head if head in BINS else "vr_comp"


def comparison_rows(a: DatasetStats, b: DatasetStats) -> list[dict[str, Any]]:
    """One row per statistic: key, mean of A, mean of B, distance, its unit, counts."""
    units = {"det_per_scan": "detections", "pts_per_object": "detections", "rcs": "dBsm",
             "vr": "m/s", "vr_comp": "m/s"}
    rows = []
    for key in sorted(set(a.hists) | set(b.hists), key=_sort_key):
        kind = _kind(key)
        ha, hb = a.hists.get(key), b.hists.get(key)
        rows.append({"statistic": _label(key), "key": key, "mean_a": hist_mean(kind, ha),
                     "mean_b": hist_mean(kind, hb), "n_a": int(0 if ha is None else ha.sum()),
                     "n_b": int(0 if hb is None else hb.sum()),
                     "distance": wasserstein(kind, ha, hb), "unit": units[kind]})
    for label, va, vb in (("clutter share (static, abs(vr_comp) >= 0.5 m/s)", a.clutter_share,
                           b.clutter_share),
                          ("static share", a.static_share, b.static_share)):
        rows.append({"statistic": label, "key": label, "mean_a": va, "mean_b": vb,
                     "n_a": a.detections, "n_b": b.detections, "distance": abs(va - vb),
                     "unit": "share"})
    return rows


def _sort_key(key: str) -> tuple:
    order = ["det_per_scan", "pts_per_object", "rcs", "vr", "vr_comp"]
    parts = key.split("/")
    return (order.index(parts[0]), parts[1] if len(parts) > 1 else "",
            int(parts[2]) if len(parts) > 2 else -1)


def _label(key: str) -> str:
    parts = key.split("/")
    names = {"det_per_scan": "detections per scan", "pts_per_object":
             "detections per object per scan", "rcs": "RCS", "vr": "vr (measured)",
             "vr_comp": "vr_compensated"}
    out = names[parts[0]]
    if len(parts) > 1:
        out += f", {parts[1]}"
    if len(parts) > 2:
        out += f", {_range_labels()[int(parts[2])]}"
    return out


# ---------------------------------------------------------------------------- report
def _fmt(v: float, unit: str) -> str:
    if v != v:
        return "n/a"
    return f"{100 * v:.2f} %" if unit == "share" else f"{v:.3g}"


def write_comparison(a: DatasetStats, b: DatasetStats, out_dir: str | os.PathLike[str]
                     ) -> FsPath:
    """Write ``compare.md``, ``compare.json`` and overlaid plots; returns the report path."""
    import json

    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = comparison_rows(a, b)
    (out / "compare.json").write_text(json.dumps(
        {"a": {"name": a.name, "sequences": a.sequences, "scans": a.scans,
               "detections": a.detections},
         "b": {"name": b.name, "sequences": b.sequences, "scans": b.scans,
               "detections": b.detections},
         "rows": [{k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()}
                  for r in rows]}, indent=1), encoding="utf-8")
    figs = _plots(a, b, out)
    lines = [f"# Data set comparison: {a.name} (A) vs {b.name} (B)", "",
             f"A: {a.sequences} sequences, {a.scans:,} scans, {a.detections:,} detections. "
             f"B: {b.sequences} sequences, {b.scans:,} scans, {b.detections:,} detections.", "",
             "Distance: 1-D Wasserstein (earth mover's) distance between the two "
             "distributions, in the statistic's unit (exact up to the bin width); for shares, "
             "the absolute difference. Means are of the binned values.", "",
             "## Overview", ""]
    header = ["| statistic | mean A | mean B | n A | n B | distance | unit |",
              "|---|---|---|---|---|---|---|"]
    by_range = [r for r in rows if r["key"].count("/") == 2]
    for title, part in (("", [r for r in rows if r["key"].count("/") < 2]),
                        ("## By class and range", by_range)):
        if title:
            lines += ["", title, ""]
        lines += header
        for r in part:
            lines.append(f"| {r['statistic']} | {_fmt(r['mean_a'], r['unit'])} | "
                         f"{_fmt(r['mean_b'], r['unit'])} | {r['n_a']:,} | {r['n_b']:,} | "
                         f"{_fmt(r['distance'], r['unit'])} | {r['unit']} |")
    lines += ["", "## Figures", ""] + [f"![{f}]({f})\n" for f in figs]
    path = out / "compare.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _plots(a: DatasetStats, b: DatasetStats, out: FsPath) -> list[str]:
    import matplotlib.pyplot as plt

    def overlay(ax, key: str, title: str, log: bool = False) -> None:
        kind = _kind(key)
        e = _edges(kind)
        for st, color in ((a, "tab:blue"), (b, "tab:orange")):
            h = st.hists.get(key)
            if h is not None and h.sum():
                ax.stairs(h / h.sum(), e, color=color, label=st.name)
        ax.set(title=title, ylabel="share")
        if log:
            ax.set_yscale("log")
        ax.legend(fontsize=7)

    figs = []
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    overlay(axes[0], "det_per_scan", "detections per scan")
    axes[0].set_xlim(0, max(50, _upper("det_per_scan", a, b)))
    overlay(axes[1], "vr", "measured radial velocity (m/s)", log=True)
    overlay(axes[2], "vr_comp", "compensated radial velocity (m/s)", log=True)
    fig.tight_layout()
    fig.savefig(out / "scans_and_doppler.png", dpi=100)
    plt.close(fig)
    figs.append("scans_and_doppler.png")

    classes = [c for c in CLASSES if f"rcs/{c}" in a.hists or f"rcs/{c}" in b.hists]
    if classes:
        fig, axes = plt.subplots(2, len(classes), figsize=(3.6 * len(classes), 7), squeeze=False)
        nb = len(RANGE_EDGES) - 1
        centres = [0.5 * (RANGE_EDGES[i] + min(RANGE_EDGES[i + 1], 70.0)) for i in range(nb)]
        for j, cls in enumerate(classes):
            overlay(axes[0, j], f"rcs/{cls}", f"RCS, {cls} (dBsm)")
            ax = axes[1, j]
            ax2 = ax.twinx() if cls != "static" else None
            for st, color in ((a, "tab:blue"), (b, "tab:orange")):
                rcs_m = [hist_mean("rcs", st.hists.get(f"rcs/{cls}/{k}")) for k in range(nb)]
                ax.plot(centres, rcs_m, "o-", color=color, label=f"{st.name} mean RCS")
                if ax2 is not None:
                    ppo = [hist_mean("pts_per_object",
                                     st.hists.get(f"pts_per_object/{cls}/{k}"))
                           for k in range(nb)]
                    ax2.plot(centres, ppo, "s--", color=color,
                             label=f"{st.name} det/object/scan")
            ax.set(title=f"{cls} against range", xlabel="range (m)", ylabel="mean RCS (dBsm)")
            ax.legend(fontsize=6, loc="upper left")
            if ax2 is not None:
                ax2.set_ylabel("detections per object per scan (dashed)")
                ax2.legend(fontsize=6, loc="upper right")
        fig.tight_layout()
        fig.savefig(out / "classes_vs_range.png", dpi=100)
        plt.close(fig)
        figs.append("classes_vs_range.png")

        # RCS histograms per class (rows) and range bin (columns)
        labels = _range_labels()
        fig, axes = plt.subplots(len(classes), nb, figsize=(2.6 * nb, 2.1 * len(classes)),
                                 squeeze=False, sharex=True)
        for j, cls in enumerate(classes):
            for k in range(nb):
                ax = axes[j, k]
                key = f"rcs/{cls}/{k}"
                if key in a.hists or key in b.hists:
                    overlay(ax, key, f"{cls}, {labels[k]}")
                    ax.title.set_fontsize(8)
                    ax.set_ylabel("")
                else:
                    ax.set_axis_off()
        fig.tight_layout()
        fig.savefig(out / "rcs_by_class_and_range.png", dpi=90)
        plt.close(fig)
        figs.append("rcs_by_class_and_range.png")
    return figs


def _upper(key: str, a: DatasetStats, b: DatasetStats) -> float:
    top = 0.0
    for st in (a, b):
        h = st.hists.get(key)
        if h is not None and h.sum():
            top = max(top, float(np.flatnonzero(h)[-1] + 1) * BINS[key][2])
    return top
