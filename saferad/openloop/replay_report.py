"""The replay report: the paper's tables in the paper's layout, plots, paper vs this data.

Works from the ``results.json`` document alone (:meth:`saferad.openloop.replay.ReplayRun.to_json`),
so a report can be rebuilt from a finished run. Tables whose configurations are not in the
grid say so instead of showing numbers.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import Any

import numpy as np

#: SPEC 12: the paper's figures on RadarScenes (shares in percent).
PAPER: dict[str, Any] = {
    "sequences_used": 109, "sequences_total": 158, "points_B": 187_106, "frames_with_B": 24_885,
    "crit": {0.1: (95.02, 3.69, 7.10), 0.35: (74.81, 4.37, 8.26)},
    "filter_rate": {0.0: (1.44, 6.83), -5.0: (2.83, 8.01), -10.0: (5.14, 10.04),
                    -15.0: (9.28, 13.66)},
    "BC": {0.0: (0.04, 76.30), -5.0: (0.42, 76.33), -10.0: (7.00, 76.60),
           -15.0: (32.29, 77.46)},
    "metric_cmp": {"FP": (3_880_000, 8_630_000), "FN": (36_243, 42_193), "BC": (76.60, 82.04)},
}
MAIN_CRIT = 0.1  # the paper continues with the safety setup


def _pct(num: float, den: float) -> str:
    return "n/a" if not den else f"{100.0 * num / den:.2f} %"


def _ratio(v: float | None) -> str:
    return "n/a" if v is None else f"{100.0 * v:.2f} %"


def _change(new: float, old: float) -> str:
    return "n/a" if not old else f"{100.0 * (new - old) / old:+.1f} %"


class _Grid:
    def __init__(self, doc: Mapping[str, Any]) -> None:
        self.cfg = {(c["metric"], c["treatment"], c["rcs_thresh"], c["crit_thresh"]): c
                    for c in doc["configs"] if not c.get("extensions")}
        self.rcs = sorted({k[2] for k in self.cfg}, reverse=True)
        self.crit = sorted({k[3] for k in self.cfg})

    def get(self, metric: str, treatment: str, rcs: float, crit: float
            ) -> Mapping[str, Any] | None:
        return self.cfg.get((metric, treatment, rcs, crit))

    def main_crit(self) -> float:
        return MAIN_CRIT if MAIN_CRIT in self.crit else self.crit[0]


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _missing(what: str) -> str:
    return f"*Not in this run's grid: {what}.*"


def tables(doc: Mapping[str, Any]) -> str:
    """The Markdown body: the paper's five tables and the paper-vs-data table."""
    g = _Grid(doc)
    crit0 = g.main_crit()
    rcs_main = -10.0 if -10.0 in g.rcs else g.rcs[0]
    out: list[str] = []

    out.append("## Criticality thresholds (drive tube)")
    cols = [c for c in g.crit if g.get("drive_tube", "posteriori", rcs_main, c)
            or g.get("drive_tube", "none", rcs_main, c)]
    if cols:
        cells = {c: g.get("drive_tube", "posteriori", rcs_main, c)
                 or g.get("drive_tube", "none", rcs_main, c) for c in cols}
        out.append(_table([""] + [f"crit_thresh = {c:g}" for c in cols], [
            ["Σ points in A"] + [f"{cells[c]['A']:,}" for c in cols],
            ["Recall"] + [_ratio(cells[c]["recall"]) for c in cols],
            ["Precision"] + [_ratio(cells[c]["precision"]) for c in cols],
            ["F1 score"] + [_ratio(cells[c]["f1"]) for c in cols]]))
    else:
        out.append(_missing("drive_tube metric"))

    out.append("## Filter thresholds and filter rate (no treatment)")
    rows = []
    for r in g.rcs:
        c = g.get("drive_tube", "none", r, crit0) or g.get("velocity", "none", r, crit0)
        if c:
            rows.append([f"{r:g} dBsm", f"{c['F']:,}", _pct(c["F"], c["R"])])
    out.append(_table(["Threshold", "Σ p_remaining", "Filter rate"], rows) if rows
               else _missing("treatment none"))

    out.append("## Clustering without safety-aware treatment")
    rows = []
    for r in g.rcs:
        c = g.get("drive_tube", "none", r, crit0)
        if c:
            rows.append([f"{r:g} dBsm", f"{c['C']:,}", f"{c['BC']:,} ({_pct(c['BC'], c['B'])})",
                         f"{c['B_notF']:,}", f"{c['BF_notC']:,}"])
    out.append(_table(["Threshold", "Σ C", "B ∩ C", "B ∩ F̄", "B ∩ F ∩ C̄"], rows) if rows
               else _missing("drive_tube / none"))

    out.append("## Clustering without vs with safety-aware processing (posteriori)")
    rows = []
    for r in g.rcs:
        a, b = g.get("drive_tube", "none", r, crit0), g.get("drive_tube", "posteriori", r, crit0)
        if a and b:
            rows.append([f"{r:g} dBsm", _pct(a["F"], a["R"]), _pct(b["F"], b["R"]),
                         f"{a['BC']:,} ({_pct(a['BC'], a['B'])})",
                         f"{b['BC']:,} ({_pct(b['BC'], b['B'])})",
                         f"{b['B_notF']:,} ({_change(b['B_notF'], a['B_notF'])})",
                         f"{b['C']:,} ({_change(b['C'], a['C'])})"])
    out.append(_table(["Threshold", "Filter rate (without)", "Filter rate (with)",
                       "Correctly treated B ∩ C (without)", "Correctly treated B ∩ C (with)",
                       "Incorrectly filtered B ∩ F̄ (with)", "Clustered Σ C (with)"], rows)
               if rows else _missing("drive_tube with both treatments"))

    out.append(f"## Drive tube vs velocity metric ({rcs_main:g} dBsm, posteriori, "
               f"crit_thresh {crit0:g})")
    d, v = (g.get("drive_tube", "posteriori", rcs_main, crit0),
            g.get("velocity", "posteriori", rcs_main, crit0))
    if d and v:
        out.append(_table(["", "Based on drive tube (ours)", "Based on relative velocity"], [
            ["Filter rate", _pct(d["F"], d["R"]), _pct(v["F"], v["R"])],
            ["False positives (A ∩ B̄)", f"{d['A'] - d['AB']:,}", f"{v['A'] - v['AB']:,}"],
            ["False negatives (Ā ∩ B)", f"{d['B'] - d['AB']:,}", f"{v['B'] - v['AB']:,}"],
            ["Total identified (Σ A)", f"{d['A']:,}", f"{v['A']:,}"],
            ["Correctly clustered (B ∩ C)", _pct(d["BC"], d["B"]), _pct(v["BC"], v["B"])],
            ["Total clustered (Σ C)", f"{d['C']:,}", f"{v['C']:,}"]]))
    else:
        out.append(_missing("both metrics with the posteriori treatment"))

    out.append("## Paper (RadarScenes, SPEC 12) vs this data")
    out.append(_table(["what", "paper", "this data"], _paper_rows(doc, g, crit0, rcs_main)))
    ext = [c for c in doc["configs"] if c.get("extensions")]
    if ext:
        out.append("## Extensions (SPEC 14) against the same cell without them")
        rows = []
        for c in ext:
            b = g.get(c["metric"], c["treatment"], c["rcs_thresh"], c["crit_thresh"])
            name = ", ".join(f"{k}={v}" for k, v in sorted(c["extensions"].items()))
            rows.append([name, f"{c['metric']} / {c['treatment']} / {c['rcs_thresh']:g} dBsm / "
                         f"{c['crit_thresh']:g}", _pct(c["F"], c["R"]),
                         f"{_pct(c['BC'], c['B'])}" + (f" ({_pct(b['BC'], b['B'])})" if b
                                                        else ""),
                         f"{c['C']:,}" + (f" ({b['C']:,})" if b else "")])
        out.append(_table(["extensions", "cell", "Filter rate", "B ∩ C / B (without)",
                           "Σ C (without)"], rows))
    return "\n\n".join(out) + "\n"


def _paper_rows(doc: Mapping[str, Any], g: _Grid, crit0: float, rcs_main: float
                ) -> list[list[str]]:
    P = PAPER
    rows = [["usable sequences / total",
             f"{P['sequences_used']} / {P['sequences_total']} (69.0 %)",
             f"{doc['sequences_used']} / {doc['sequences_total']} "
             f"({_pct(doc['sequences_used'], doc['sequences_total'])})"],
            ["points in B / clouds with B", f"{P['points_B']:,} / {P['frames_with_B']:,}",
             f"{doc['points_B']:,} / {doc['frames_with_B']:,}"],
            ["frames with a modified (critical) plan", "12.6 % of all timestamps",
             f"{_pct(doc['frames_with_B'], doc['frames_total'])} of all frames"],
            ["share of points on VRU classes", "1.20 %",
             _pct(doc["points_vru"], doc["points_evaluated"])]]
    for crit, (rec, prec, f1) in P["crit"].items():
        c = g.get("drive_tube", "posteriori", rcs_main, crit) or \
            g.get("drive_tube", "none", rcs_main, crit)
        mine = "not in grid" if c is None else \
            f"{_ratio(c['recall'])}, {_ratio(c['precision'])}, {_ratio(c['f1'])}"
        rows.append([f"recall, precision, F1 at crit_thresh {crit:g}",
                     f"{rec:.2f} %, {prec:.2f} %, {f1:.2f} %", mine])
    for key, label in (("filter_rate", "filter rate without → with"),
                       ("BC", "B ∩ C without → with")):
        for rcs, (p0, p1) in P[key].items():
            a = g.get("drive_tube", "none", rcs, crit0)
            b = g.get("drive_tube", "posteriori", rcs, crit0)
            if a and b:
                num, den = ("F", "R") if key == "filter_rate" else ("BC", "B")
                mine = f"{_pct(a[num], a[den])} → {_pct(b[num], b[den])}"
            else:
                mine = "not in grid"
            rows.append([f"{label}, {rcs:g} dBsm", f"{p0:.2f} → {p1:.2f} %", mine])
    a = g.get("drive_tube", "none", -10.0, crit0)
    b = g.get("drive_tube", "posteriori", -10.0, crit0)
    if a and b:
        na, nb = a["B"] - a["BC"], b["B"] - b["BC"]
        mine = (f"{_pct(na, a['B'])} → {_pct(nb, b['B'])}" if a["B"] and b["B"]
                else "n/a (no B)")
    else:
        mine = "not in grid"
    rows.append(["headline: B not clustered without → with, −10 dBsm", "93.0 → 23.4 % (−74.8 %)",
                 mine])
    d = g.get("drive_tube", "posteriori", -10.0, crit0)
    v = g.get("velocity", "posteriori", -10.0, crit0)
    mc = P["metric_cmp"]
    if d and v:
        rows += [["drive tube vs velocity at −10 dBsm: FP", "3.88 M vs 8.63 M",
                  f"{d['A'] - d['AB']:,} vs {v['A'] - v['AB']:,}"],
                 ["… FN", f"{mc['FN'][0]:,} vs {mc['FN'][1]:,}",
                  f"{d['B'] - d['AB']:,} vs {v['B'] - v['AB']:,}"],
                 ["… B ∩ C", f"{mc['BC'][0]:.2f} % vs {mc['BC'][1]:.2f} %",
                  f"{_pct(d['BC'], d['B'])} vs {_pct(v['BC'], v['B'])}"]]
    return rows


# ----------------------------------------------------------------------------------- plots
def plot_curves(doc: Mapping[str, Any], path: FsPath) -> bool:
    """Recall, precision and F1 against crit_thresh per metric; False if nothing to plot."""
    import matplotlib.pyplot as plt

    curves = doc["curves"]
    t = np.asarray(curves["thresholds"])
    metrics = [m for m in ("drive_tube", "velocity") if m in curves]
    if not metrics:
        return False
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.5 * len(metrics), 4), squeeze=False)
    for ax, m in zip(axes[0], metrics, strict=True):
        b = np.asarray(curves[m]["B"], dtype=float)
        a = np.asarray(curves[m]["all"], dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            recall = b / doc["points_B"] if doc["points_B"] else np.full_like(b, np.nan)
            precision = np.where(a > 0, b / a, np.nan)
            f1 = 2 * recall * precision / (recall + precision)
        ax.plot(t, recall, label="recall")
        ax.plot(t, precision, label="precision")
        ax.plot(t, f1, label="F1")
        ax.set(xlabel="crit_thresh", ylabel="share", title=f"{m} criticality", ylim=(0, 1.02))
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def plot_b_per_sequence(doc: Mapping[str, Any], path: FsPath) -> None:
    import matplotlib.pyplot as plt

    seqs = doc["sequences"]
    names = [s["name"].removeprefix("sequence_") for s in seqs]
    fig, ax = plt.subplots(figsize=(max(6, 0.08 * len(seqs) + 4), 3.5))
    ax.bar(range(len(seqs)), [s["points_B"] for s in seqs], color="tab:blue")
    step = max(1, len(seqs) // 30)
    ax.set_xticks(range(0, len(seqs), step), names[::step], rotation=90, fontsize=7)
    ax.set(xlabel="sequence", ylabel="points in B", title="Critical radar points (B) per sequence")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_treatment(doc: Mapping[str, Any], path: FsPath) -> bool:
    """B ∩ F̄, B ∩ F ∩ C̄ and B ∩ C without / with treatment per RCS threshold (drive tube)."""
    import matplotlib.pyplot as plt

    g = _Grid(doc)
    crit0 = g.main_crit()
    pairs = [(r, g.get("drive_tube", "none", r, crit0), g.get("drive_tube", "posteriori", r,
                                                              crit0)) for r in g.rcs]
    pairs = [p for p in pairs if p[1] and p[2]]
    if not pairs:
        return False
    fig, ax = plt.subplots(figsize=(7, 4.6))
    width = 0.38
    for j, (label, idx) in enumerate((("without", 1), ("with", 2))):
        x = np.arange(len(pairs)) + (j - 0.5) * width
        bottom = np.zeros(len(pairs))
        for key, color in (("B_notF", "tab:red"), ("BF_notC", "tab:orange"),
                           ("BC", "tab:green")):
            vals = np.array([p[idx][key] for p in pairs], dtype=float)
            ax.bar(x, vals, width, bottom=bottom, color=color, alpha=1.0 if j else 0.55,
                   label=f"{key} ({label})")
            bottom += vals
    ax.set_xticks(np.arange(len(pairs)), [f"{p[0]:g} dBsm" for p in pairs])
    ax.set(ylabel="points of B", title="B: filtered out / kept, not clustered / clustered")
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.1))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_report(doc: Mapping[str, Any], out_dir: str | os.PathLike[str]) -> FsPath:
    """Write ``report.md`` and its plots into ``out_dir``; returns the report's path."""
    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = []
    if plot_curves(doc, out / "criticality_thresholds.png"):
        figs.append(("Recall, precision and F1 against crit_thresh", "criticality_thresholds.png"))
    plot_b_per_sequence(doc, out / "b_per_sequence.png")
    figs.append(("Points in B per sequence", "b_per_sequence.png"))
    if plot_treatment(doc, out / "treatment.png"):
        figs.append(("Where B ends up, without and with treatment", "treatment.png"))
    head = [
        "# SAFERad open-loop replay",
        "",
        f"Frames: **{doc['frames']}**. Sequences: {doc['sequences_total']} "
        f"({doc['sequences_used']} with B). Detections: {doc['detections']:,} "
        f"({doc['rows_dropped_nan']:,} rows dropped for NaN"
        f"{_duplicates(doc.get('duplicate_scans', 0))}). Frames: {doc['frames_total']:,} "
        f"({doc['frames_excluded_speed']:,} above 30 km/h left out, "
        f"{doc['frames_with_B']:,} evaluated frames with B, {doc['points_B']:,} points in B).",
        "",
        "Counts are over the evaluated frames; shares of B are of |B|. The ground truth B comes "
        "from reachability (SPEC 11), so it does not depend on the configuration.",
        "",
    ]
    body = tables(doc)
    pics = "\n## Figures\n\n" + "\n\n".join(f"![{t}]({f})" for t, f in figs) + "\n"
    path = out / "report.md"
    path.write_text("\n".join(head) + "\n" + body + pics, encoding="utf-8")
    return path


def _duplicates(n: int) -> str:
    return (f"; **{n:,} scans lost to a repeated timestamp** in scenes.json, not read"
            if n else "")
