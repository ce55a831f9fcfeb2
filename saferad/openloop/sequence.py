"""Open-loop replay of one RadarScenes-format sequence over a grid of configurations
(SPEC 10-11): read, frame and compute the reachability ground truth once, then run the
pipeline of every configuration over the same frames. A whole run over many sequences, its
cache and its results document are :mod:`saferad.openloop.replay`.

Sharing across configurations [decided, exact]: without treatment, the filter and DBSCAN do
not depend on the metric or ``crit_thresh``, so one pipeline pass per RCS threshold serves
every (metric, crit_thresh) of that threshold; ``A`` is then ``crit >= crit_thresh`` with
the drive-tube ``crit`` of that pass or the velocity metric of SPEC 5, exactly what each
pipeline would compute. With the posteriori treatment every configuration gets its own
pass (its regions depend on its ``A``). ``share=False`` runs one pass per configuration;
the tests hold both to the same counts.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from saferad import Pipeline, PointCloud, SaferadParams, SetCounts, velocity_criticality
from saferad.evaluation import COUNT_KEYS
from saferad.openloop.reachability import ReachabilityParams, reachability
from saferad.pipeline import METRICS, TREATMENTS
from saferad.radarscenes import build_frames, read_sequence

DEFAULT_RCS: tuple[float, ...] = (0.0, -5.0, -10.0, -15.0)
DEFAULT_CRIT: tuple[float, ...] = (0.1, 0.35)
#: Thresholds of the recall / precision / F1 curves: ``crit >= t``.
CURVE_THRESHOLDS: tuple[float, ...] = tuple(round(0.01 * k, 2) for k in range(1, 101))

@dataclass(frozen=True)
class ReplayConfig:
    """One cell of the evaluation grid."""

    metric: str
    treatment: str
    rcs_thresh: float
    crit_thresh: float

    def __post_init__(self) -> None:
        if self.metric not in METRICS:
            raise ValueError(f"metric must be one of {list(METRICS)}, got {self.metric!r}")
        if self.treatment not in TREATMENTS:
            raise ValueError(f"treatment must be one of {list(TREATMENTS)}, "
                             f"got {self.treatment!r}")
        object.__setattr__(self, "rcs_thresh", float(self.rcs_thresh))
        object.__setattr__(self, "crit_thresh", float(self.crit_thresh))
        SaferadParams(rcs_thresh=self.rcs_thresh, crit_thresh=self.crit_thresh)  # validates

    @property
    def key(self) -> str:
        return f"{self.metric}/{self.treatment}/rcs{self.rcs_thresh!r}/crit{self.crit_thresh!r}"

    @property
    def order(self) -> tuple:
        """Canonical position in a grid: metric (drive tube first), treatment (none first),
        RCS threshold falling (0, -5, ...), criticality threshold rising."""
        return (("drive_tube", "velocity").index(self.metric),
                ("none", "posteriori").index(self.treatment), -self.rcs_thresh,
                self.crit_thresh)

    def params(self, base: SaferadParams) -> SaferadParams:
        return base.replace(rcs_thresh=self.rcs_thresh, crit_thresh=self.crit_thresh)


def config_grid(rcs: Iterable[float] = DEFAULT_RCS, crit: Iterable[float] = DEFAULT_CRIT,
                metrics: Iterable[str] = METRICS, treatments: Iterable[str] = TREATMENTS
                ) -> tuple[ReplayConfig, ...]:
    """Every combination, in the canonical order (:attr:`ReplayConfig.order`), whatever the
    order of the arguments — so caches and ``results.json`` do not depend on it."""
    grid = tuple(ReplayConfig(m, t, r, c) for m in metrics for t in treatments for r in rcs
                 for c in crit)
    if not grid:
        raise ValueError("the configuration grid is empty")
    if len({c.key for c in grid}) != len(grid):
        raise ValueError("the configuration grid has duplicate entries")
    return tuple(sorted(grid, key=lambda c: c.order))


# ------------------------------------------------------------------------ one sequence
@dataclass
class SequenceResult:
    """What one sequence contributes; every figure is an integer count."""

    name: str
    frames_total: int = 0
    frames_evaluated: int = 0
    frames_with_B: int = 0
    frames_excluded_speed: int = 0
    rows_dropped_nan: int = 0
    #: scans hidden by a repeated timestamp key in scenes.json (see RadarSequence)
    duplicate_scans: int = 0
    detections: int = 0
    points_B: int = 0
    #: evaluated points with a VRU label (pedestrian, group, bicycle): the paper's 1.20 %
    points_vru: int = 0
    counts: dict[str, SetCounts] = field(default_factory=dict)
    #: per metric: points with crit >= t and B points with crit >= t, t in CURVE_THRESHOLDS
    curves: dict[str, dict[str, list[int]]] = field(default_factory=dict)
    seconds: float = 0.0

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["counts"] = {k: _counts_dict(v) for k, v in self.counts.items()}
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> SequenceResult:
        d = dict(d)
        d["counts"] = {k: SetCounts(**v) for k, v in d["counts"].items()}
        return cls(**d)


def _counts_dict(c: SetCounts) -> dict[str, int]:
    return {k: int(getattr(c, k)) for k in (*COUNT_KEYS, "cycles")}


def evaluate_sequence(folder: str | os.PathLike[str], configs: Sequence[ReplayConfig],
                      frames_mode: str = "merged", params: SaferadParams | None = None,
                      reach_params: ReachabilityParams | None = None, *, share: bool = True
                      ) -> SequenceResult:
    """Read one sequence, frame it, find its ground truth, run every configuration."""
    t0 = time.perf_counter()
    base = SaferadParams() if params is None else params
    seq = read_sequence(folder)
    frames = build_frames(seq, frames_mode)
    rc = reachability(frames, reach_params)
    n, npts = len(frames), frames.n_points
    ev_frame = rc.evaluated
    ev = ev_frame[frames.frame]
    out = SequenceResult(
        seq.name, frames_total=n, frames_evaluated=int(ev_frame.sum()),
        frames_with_B=int(np.count_nonzero(ev_frame & rc.has_B)),
        frames_excluded_speed=int(np.count_nonzero(~ev_frame)),
        rows_dropped_nan=seq.rows_dropped_nan, duplicate_scans=seq.duplicate_scans,
        detections=int(npts),
        points_B=int(np.count_nonzero(rc.B & ev)),
        points_vru=int(np.count_nonzero(
            ev & np.isin(frames.label, (reach_params or ReachabilityParams()).candidate_labels))))

    off = frames.offsets.tolist()
    clouds = [PointCloud(frames.x[a:b], frames.y[a:b], frames.vr[a:b], frames.vr_comp[a:b],
                         frames.rcs[a:b]) for a, b in zip(off[:-1], off[1:], strict=True)]
    poses = list(zip(frames.pose_x.tolist(), frames.pose_y.tolist(), frames.pose_yaw.tolist(),
                     strict=True))
    paths = [rc.path(i) for i in range(n)]
    B_ev = rc.B[ev]
    cycles = out.frames_evaluated

    def run(pipe: Pipeline, want_crit: bool) -> tuple[np.ndarray, ...]:
        A = np.empty(npts, dtype=bool)
        F = np.empty(npts, dtype=bool)
        C = np.empty(npts, dtype=bool)
        crit = np.empty(npts) if want_crit else None
        step = pipe.step
        for i in range(n):  # per frame: the pipeline's state carries across frames
            res = step(clouds[i], poses[i], paths[i])
            a, b = off[i], off[i + 1]
            A[a:b] = res.critical
            F[a:b] = res.kept
            C[a:b] = res.labels >= 0
            if crit is not None:
                crit[a:b] = res.crit
        return A, F, C, crit

    def count(A: np.ndarray, F: np.ndarray, C: np.ndarray) -> SetCounts:
        sc = SetCounts()
        sc.update(A=A[ev], B=B_ev, F=F[ev], C=C[ev])
        sc.cycles = cycles
        return sc

    crits: dict[str, np.ndarray] = {}
    if "velocity" in {c.metric for c in configs}:
        crits["velocity"] = velocity_criticality(frames.vr_comp, base) if npts else np.empty(0)
    todo = list(configs)
    if share:
        none_by_rcs: dict[float, list[ReplayConfig]] = {}
        for c in configs:
            if c.treatment == "none":
                none_by_rcs.setdefault(c.rcs_thresh, []).append(c)
        # the pass's metric only decides which crit it returns; F and C do not depend on it
        metric = "drive_tube" if any(c.metric == "drive_tube" for c in configs) else "velocity"
        for rcs, group in none_by_rcs.items():
            _, F, C, crit = run(Pipeline(base.replace(rcs_thresh=rcs), "none", metric),
                                metric == "drive_tube")
            if metric == "drive_tube":
                crits.setdefault("drive_tube", crit)
            for c in group:
                out.counts[c.key] = count(crits[c.metric] >= c.crit_thresh, F, C)
        todo = [c for c in configs if c.treatment != "none"]
    for c in todo:
        want = c.metric == "drive_tube" and "drive_tube" not in crits
        A, F, C, crit = run(Pipeline(c.params(base), c.treatment, c.metric), want)
        if want:
            crits["drive_tube"] = crit
        out.counts[c.key] = count(A, F, C)
    for metric, crit in crits.items():
        ce, cb = crit[ev], crit[ev & rc.B]
        out.curves[metric] = {"all": _count_ge(ce), "B": _count_ge(cb)}
    out.seconds = time.perf_counter() - t0
    return out


def _count_ge(values: np.ndarray) -> list[int]:
    """How many ``values`` are ``>= t`` for every t of CURVE_THRESHOLDS."""
    srt = np.sort(values)
    thr = np.asarray(CURVE_THRESHOLDS)
    return (srt.shape[0] - np.searchsorted(srt, thr, side="left")).astype(int).tolist()
