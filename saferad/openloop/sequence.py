"""Open-loop replay of one RadarScenes-format sequence over a grid of configurations
(SPEC 10-11): read, frame and compute the reachability ground truth once, then run the
pipeline of every configuration over the same frames. A whole run over many sequences, its
cache and its results document are :mod:`saferad.openloop.replay`.

Sharing across configurations [decided, exact]: the paper's grid runs in one compiled call
per sequence (:mod:`saferad.openloop.grid`): criticality once per frame, one region history
per (metric, crit_thresh), one filter + DBSCAN pass per (history, RCS threshold), set A per
configuration — exactly what each configuration's own pipeline computes. ``share=False``
runs one :class:`saferad.Pipeline` pass per configuration; the tests hold both to the same
counts.

Extensions (SPEC 14.1-14.3: ``accumulate``, ``min_pts_critical``, ``a_priori``) are extra
configurations: a grid cell with ``extensions`` set (see :func:`with_extensions`); each runs
its own pipeline pass. 14.4's prior discs need a map, which RadarScenes data do not carry,
and 14.5 acts at the sensor, so neither applies to replay.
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
from saferad.openloop.grid import grid_counts
from saferad.openloop.reachability import ReachabilityParams, reachability
from saferad.pipeline import METRICS, TREATMENTS
from saferad.radarscenes import build_frames, read_sequence

DEFAULT_RCS: tuple[float, ...] = (0.0, -5.0, -10.0, -15.0)
DEFAULT_CRIT: tuple[float, ...] = (0.1, 0.35)
#: Thresholds of the recall / precision / F1 curves: ``crit >= t``.
CURVE_THRESHOLDS: tuple[float, ...] = tuple(round(0.01 * k, 2) for k in range(1, 101))

#: SaferadParams fields a replay configuration may set as extensions (SPEC 14.1-14.3).
EXTENSION_FIELDS: tuple[str, ...] = ("accumulate", "min_pts_critical", "a_priori")


@dataclass(frozen=True)
class ReplayConfig:
    """One cell of the evaluation grid; ``extensions``: sorted ``(field, value)`` pairs of
    :data:`EXTENSION_FIELDS` (empty: the paper's pipeline)."""

    metric: str
    treatment: str
    rcs_thresh: float
    crit_thresh: float
    extensions: tuple[tuple[str, int], ...] = ()

    def __post_init__(self) -> None:
        if self.metric not in METRICS:
            raise ValueError(f"metric must be one of {list(METRICS)}, got {self.metric!r}")
        if self.treatment not in TREATMENTS:
            raise ValueError(f"treatment must be one of {list(TREATMENTS)}, "
                             f"got {self.treatment!r}")
        object.__setattr__(self, "rcs_thresh", float(self.rcs_thresh))
        object.__setattr__(self, "crit_thresh", float(self.crit_thresh))
        ext = dict(self.extensions)
        unknown = sorted(set(ext) - set(EXTENSION_FIELDS))
        if unknown or len(ext) != len(self.extensions):
            raise ValueError(f"extensions must be distinct fields of {list(EXTENSION_FIELDS)}, "
                             f"got {list(self.extensions)}")
        object.__setattr__(self, "extensions", tuple(sorted(ext.items())))
        SaferadParams(rcs_thresh=self.rcs_thresh, crit_thresh=self.crit_thresh,
                      **ext)  # validates

    @property
    def key(self) -> str:
        key = f"{self.metric}/{self.treatment}/rcs{self.rcs_thresh!r}/crit{self.crit_thresh!r}"
        if self.extensions:
            key += "/" + ",".join(f"{k}={v}" for k, v in self.extensions)
        return key

    @property
    def order(self) -> tuple:
        """Canonical position in a grid: the paper's configurations first, then each
        extension set; within them metric (drive tube first), treatment (none first),
        RCS threshold falling (0, -5, ...), criticality threshold rising."""
        return (self.extensions, ("drive_tube", "velocity").index(self.metric),
                ("none", "posteriori").index(self.treatment), -self.rcs_thresh,
                self.crit_thresh)

    def params(self, base: SaferadParams) -> SaferadParams:
        return base.replace(rcs_thresh=self.rcs_thresh, crit_thresh=self.crit_thresh,
                            **dict(self.extensions))


def parse_extensions(text: str) -> tuple[tuple[str, int], ...]:
    """``"accumulate=3,min_pts_critical=2"`` -> sorted ``(field, value)`` pairs."""
    out: dict[str, int] = {}
    for item in filter(None, (i.strip() for i in str(text).split(","))):
        key, sep, value = (v.strip() for v in item.partition("="))
        if not sep or key not in EXTENSION_FIELDS or key in out:
            raise ValueError(f"extension {item!r} must be FIELD=INTEGER with FIELD one of "
                             f"{', '.join(EXTENSION_FIELDS)}, each once")
        try:
            out[key] = int(value)
        except ValueError:
            raise ValueError(f"extension {item!r}: {key} needs an integer") from None
    if not out:
        raise ValueError(f"an extension set needs at least one FIELD=INTEGER, got {text!r}")
    ReplayConfig("drive_tube", "posteriori", -10.0, 0.1, tuple(out.items()))  # validates
    return tuple(sorted(out.items()))


def with_extensions(configs: Iterable[ReplayConfig],
                    extension_sets: Iterable[tuple[tuple[str, int], ...]]
                    ) -> tuple[ReplayConfig, ...]:
    """The grid ``configs`` followed by every configuration again with each extension set."""
    base = tuple(configs)
    extra = tuple(ReplayConfig(c.metric, c.treatment, c.rcs_thresh, c.crit_thresh, e)
                  for e in extension_sets for c in base)
    grid = base + extra
    if len({c.key for c in grid}) != len(grid):
        raise ValueError("the configuration grid has duplicate entries")
    return tuple(sorted(grid, key=lambda c: c.order))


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
    B_ev = rc.B[ev]
    cycles = out.frames_evaluated
    inputs: list[tuple[PointCloud, tuple[float, float, float], Any]] = []

    def run(pipe: Pipeline, want_crit: bool) -> tuple[np.ndarray, ...]:
        if not inputs:  # per-frame pipeline inputs, built only when a pass needs them
            poses = zip(frames.pose_x.tolist(), frames.pose_y.tolist(),
                        frames.pose_yaw.tolist(), strict=True)
            inputs.extend(
                (PointCloud(frames.x[a:b], frames.y[a:b], frames.vr[a:b], frames.vr_comp[a:b],
                            frames.rcs[a:b]), pose, rc.path(i))
                for i, (a, b, pose) in enumerate(zip(off[:-1], off[1:], poses, strict=True)))
        A = np.empty(npts, dtype=bool)
        F = np.empty(npts, dtype=bool)
        C = np.empty(npts, dtype=bool)
        crit = np.empty(npts) if want_crit else None
        step = pipe.step
        for i in range(n):  # per frame: the pipeline's state carries across frames
            res = step(*inputs[i])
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
    metrics = {c.metric for c in configs}
    plain = [c for c in configs if not c.extensions]
    todo = [c for c in configs if c.extensions]
    if share and plain:  # the whole paper grid in one compiled call (saferad.openloop.grid)
        counts, grid_crits = grid_counts(frames, rc.states, ev_frame, rc.B, plain, base)
        out.counts.update(counts)
        crits.update({m: v for m, v in grid_crits.items() if m in metrics})
    else:
        todo = list(configs)
        if "velocity" in metrics:
            crits["velocity"] = velocity_criticality(frames.vr_comp, base) if npts else \
                np.empty(0)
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
