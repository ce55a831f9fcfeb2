"""Open-loop replay of RadarScenes-format sequences: the paper's evaluation grid (SPEC 10-11).

For every sequence: read, frame and compute the reachability ground truth once, then run
the pipeline of every configuration over the same frames and accumulate SPEC 10's sets over
the evaluated frames (``|vx| <= 30 km/h``). Sequences run in parallel through any
``concurrent.futures.Executor``; each finished sequence is cached as JSON in ``out/cache``
so an interrupted run resumes. The aggregate goes to ``out/results.json``; the Markdown
report and plots are :mod:`saferad.replay_report`.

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

import hashlib
import json
import os
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor, Future, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from saferad import Pipeline, PointCloud, SaferadParams, SetCounts, velocity_criticality
from saferad.evaluation import COUNT_KEYS
from saferad.openloop.grid import grid_counts
from saferad.parallel import local_executor
from saferad.pipeline import METRICS, TREATMENTS
from saferad.radarscenes import (
    FRAME_MODES,
    RadarScenesFormatError,
    build_frames,
    list_sequences,
    read_sequence,
    resolve_data_dir,
)
from saferad.reachability import ReachabilityParams, reachability

DEFAULT_RCS: tuple[float, ...] = (0.0, -5.0, -10.0, -15.0)
DEFAULT_CRIT: tuple[float, ...] = (0.1, 0.35)
#: Thresholds of the recall / precision / F1 curves: ``crit >= t``.
CURVE_THRESHOLDS: tuple[float, ...] = tuple(round(0.01 * k, 2) for k in range(1, 101))
CACHE_VERSION = 2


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
        rows_dropped_nan=seq.rows_dropped_nan, detections=int(npts),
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


# ------------------------------------------------------------------------- a whole run
@dataclass
class ReplayRun:
    """Aggregate of a replay: the per-sequence results and their sum per configuration."""

    frames_mode: str
    configs: tuple[ReplayConfig, ...]
    sequences: list[SequenceResult]
    params: SaferadParams
    reach_params: ReachabilityParams

    def totals(self) -> dict[str, SetCounts]:
        out = {c.key: SetCounts() for c in self.configs}
        for s in self.sequences:
            for k in out:
                out[k] = out[k] + s.counts[k]
        return out

    def curves(self) -> dict[str, dict[str, list[int]]]:
        out: dict[str, dict[str, list[int]]] = {}
        for s in self.sequences:
            for metric, cur in s.curves.items():
                acc = out.setdefault(metric, {"all": [0] * len(CURVE_THRESHOLDS),
                                              "B": [0] * len(CURVE_THRESHOLDS)})
                for k in ("all", "B"):
                    acc[k] = [a + b for a, b in zip(acc[k], cur[k], strict=True)]
        return out

    def to_json(self) -> dict[str, Any]:
        """The ``results.json`` document (NaN ratios are written as null)."""
        seqs = self.sequences
        totals = self.totals()
        configs = []
        for c in self.configs:
            d = totals[c.key].as_dict()
            entry: dict[str, Any] = {"metric": c.metric, "treatment": c.treatment,
                                     "rcs_thresh": c.rcs_thresh, "crit_thresh": c.crit_thresh}
            if c.extensions:
                entry["extensions"] = dict(c.extensions)
            entry.update({k: int(d[k]) for k in COUNT_KEYS})
            entry.update({k: _finite_or_none(d[k])
                          for k in ("recall", "precision", "f1", "filter_rate")})
            configs.append(entry)
        return {
            "frames": self.frames_mode,
            "sequences_total": len(seqs),
            "sequences_used": sum(1 for s in seqs if s.frames_with_B > 0),
            "frames_total": sum(s.frames_total for s in seqs),
            "frames_evaluated": sum(s.frames_evaluated for s in seqs),
            "frames_with_B": sum(s.frames_with_B for s in seqs),
            "frames_excluded_speed": sum(s.frames_excluded_speed for s in seqs),
            "rows_dropped_nan": sum(s.rows_dropped_nan for s in seqs),
            "detections": sum(s.detections for s in seqs),
            "points_B": sum(s.points_B for s in seqs),
            "points_evaluated": sum(s.counts[self.configs[0].key].R for s in seqs),
            "points_vru": sum(s.points_vru for s in seqs),
            "configs": configs,
            "curves": {"thresholds": list(CURVE_THRESHOLDS), **self.curves()},
            "sequences": [{"name": s.name, "frames_total": s.frames_total,
                           "frames_with_B": s.frames_with_B, "points_B": s.points_B,
                           "detections": s.detections, "rows_dropped_nan": s.rows_dropped_nan,
                           "frames_excluded_speed": s.frames_excluded_speed}
                          for s in seqs],
            "params": _params_json(self.params),
            "reachability": _params_json(self.reach_params),
        }


def _finite_or_none(v: float) -> float | None:
    return None if v != v else float(v)


def _params_json(p: Any) -> dict[str, Any]:
    return {k: (sorted(v) if isinstance(v, frozenset) else v) for k, v in asdict(p).items()}


def _fingerprint(folder: FsPath, configs: Sequence[ReplayConfig], frames_mode: str,
                 params: SaferadParams, reach_params: ReachabilityParams, share: bool) -> str:
    """Changes when anything that decides a sequence's result changes (inputs or settings)."""
    stats = []
    for name in ("radar_data.h5", "scenes.json"):
        path = folder / name
        if not path.is_file():
            raise RadarScenesFormatError(folder.name, name, "-", "file missing")
        st = path.stat()
        stats.append((name, st.st_size, st.st_mtime_ns))
    doc = {"v": CACHE_VERSION, "code": _code_hash(), "files": stats, "frames": frames_mode,
           "share": share,
           "configs": [c.key for c in configs], "params": _params_json(params),
           "reach": _params_json(reach_params)}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


_CODE_HASH: str | None = None


def _code_hash() -> str:
    """Hash of the saferad sources: a cached result never outlives the code that made it."""
    global _CODE_HASH
    if _CODE_HASH is None:
        h = hashlib.sha256()
        for path in sorted(FsPath(__file__).parent.glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
        _CODE_HASH = h.hexdigest()
    return _CODE_HASH


def _evaluate_and_cache(folder: str, cache_file: str, key: str,
                        configs: tuple[ReplayConfig, ...], frames_mode: str,
                        params: SaferadParams, reach_params: ReachabilityParams, share: bool
                        ) -> dict[str, Any]:
    res = evaluate_sequence(folder, configs, frames_mode, params, reach_params, share=share)
    doc = res.to_json()
    tmp = f"{cache_file}.{os.getpid()}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump({"key": key, "result": doc}, fh)
    os.replace(tmp, cache_file)  # atomic: a killed run never leaves half a cache file
    return doc


def run_replay(data_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
               sequences: Sequence[str] | None = None,
               configs: Sequence[ReplayConfig] | None = None, frames_mode: str = "merged",
               workers: int = 1, executor: Executor | None = None,
               params: SaferadParams | None = None,
               reach_params: ReachabilityParams | None = None, share: bool = True,
               progress: bool = True) -> ReplayRun:
    """Evaluate every sequence (cached in ``out_dir/cache``) and write ``results.json``.

    ``executor`` (any ``concurrent.futures.Executor``) wins over ``workers``; with neither
    (``workers=1``) the sequences run in this process. Results do not depend on the number
    of workers: per-sequence counts are integers summed in sequence order.
    """
    from tqdm import tqdm

    if frames_mode not in FRAME_MODES:
        raise ValueError(f"frames must be one of {list(FRAME_MODES)}, got {frames_mode!r}")
    configs = tuple(sorted(config_grid() if configs is None else configs, key=lambda c: c.order))
    params = SaferadParams() if params is None else params
    reach_params = ReachabilityParams() if reach_params is None else reach_params
    root = resolve_data_dir(data_dir)
    available = list_sequences(root)
    names = available if sequences is None else [_sequence_name(s, available) for s in sequences]
    if len(set(names)) != len(names):
        raise ValueError(f"a sequence is given twice in {list(sequences or [])}")
    out = FsPath(out_dir)
    cache = out / "cache"
    cache.mkdir(parents=True, exist_ok=True)

    results: dict[str, dict[str, Any]] = {}
    pending: list[tuple[str, str, str, str]] = []
    for name in names:
        folder = root / name
        key = _fingerprint(folder, configs, frames_mode, params, reach_params, share)
        cache_file = cache / f"{name}.json"
        if cache_file.is_file():
            try:
                doc = json.loads(cache_file.read_text(encoding="utf-8"))
                if doc.get("key") == key:
                    results[name] = doc["result"]
                    continue
            except (json.JSONDecodeError, KeyError, AttributeError):
                pass  # a damaged cache file is recomputed
        pending.append((name, str(folder), str(cache_file), key))
        results[name] = {}

    bar = tqdm(total=len(names), initial=len(names) - len(pending), unit="seq",
               desc="replay", disable=not progress)
    done_det = 0

    def _advance(doc: dict[str, Any]) -> None:
        nonlocal done_det
        done_det += doc["detections"]
        elapsed = bar.format_dict.get("elapsed", 0.0) or 1e-9
        bar.update()
        bar.set_postfix_str(f"{done_det / 1e6:.2f} M det, {done_det / elapsed / 1e6:.2f} M det/s")

    args = (configs, frames_mode, params, reach_params, share)
    own = executor is None and workers > 1
    pool = local_executor(workers) if own else executor
    try:
        if pool is None:
            for name, folder, cache_file, key in pending:
                results[name] = _evaluate_and_cache(folder, cache_file, key, *args)
                _advance(results[name])
        else:
            futures: dict[Future, str] = {}
            for name, folder, cache_file, key in pending:
                futures[pool.submit(_evaluate_and_cache, folder, cache_file, key, *args)] = name
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                _advance(results[futures[fut]])
    finally:
        bar.close()
        if own and pool is not None:
            pool.shutdown(cancel_futures=True)

    run = ReplayRun(frames_mode, configs, [SequenceResult.from_json(results[n]) for n in names],
                    params, reach_params)
    doc = run.to_json()
    tmp = out / "results.json.tmp"
    tmp.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    os.replace(tmp, out / "results.json")
    return run


def _sequence_name(spec: str, available: Sequence[str]) -> str:
    name = f"sequence_{spec}" if str(spec).isdigit() else str(spec)
    if name not in available:
        raise ValueError(f"sequence {name!r} is not in the data folder "
                         f"({len(available)} sequences, e.g. {list(available[:3])})")
    return name
