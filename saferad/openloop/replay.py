"""Open-loop replay of RadarScenes-format sequences: the paper's evaluation grid (SPEC 10-11).

For every sequence (:mod:`saferad.openloop.sequence`): read, frame and compute the
reachability ground truth once, then run the pipeline of every configuration over the same
frames and accumulate SPEC 10's sets over the evaluated frames (``|vx| <= 30 km/h``).
Sequences run in parallel through any ``concurrent.futures.Executor``; each finished
sequence is cached as JSON in ``out/cache`` so an interrupted run resumes; its key holds
the SHA-256 of the two files (not size and mtime) and every setting. The aggregate goes
to ``out/results.json``; the Markdown report and plots are
:mod:`saferad.openloop.replay_report`.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from concurrent.futures import Executor, Future, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path as FsPath
from typing import Any

from saferad import SaferadParams, SetCounts
from saferad.evaluation import COUNT_KEYS
from saferad.openloop.reachability import ReachabilityParams
from saferad.openloop.sequence import (  # noqa: F401  (re-exported: the replay's public names)
    CURVE_THRESHOLDS,
    DEFAULT_CRIT,
    DEFAULT_RCS,
    EXTENSION_FIELDS,
    ReplayConfig,
    SequenceResult,
    config_grid,
    evaluate_sequence,
    parse_extensions,
    with_extensions,
)
from saferad.parallel import local_executor
from saferad.radarscenes import (
    FRAME_MODES,
    RadarScenesFormatError,
    list_sequences,
    resolve_data_dir,
)

CACHE_VERSION = 3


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
            "duplicate_scans": sum(s.duplicate_scans for s in seqs),
            "detections": sum(s.detections for s in seqs),
            "points_B": sum(s.points_B for s in seqs),
            "points_evaluated": sum(s.counts[self.configs[0].key].R for s in seqs),
            "points_vru": sum(s.points_vru for s in seqs),
            "configs": configs,
            "curves": {"thresholds": list(CURVE_THRESHOLDS), **self.curves()},
            "sequences": [{"name": s.name, "frames_total": s.frames_total,
                           "frames_with_B": s.frames_with_B, "points_B": s.points_B,
                           "detections": s.detections, "rows_dropped_nan": s.rows_dropped_nan,
                           "duplicate_scans": s.duplicate_scans,
                           "frames_excluded_speed": s.frames_excluded_speed}
                          for s in seqs],
            "params": _params_json(self.params),
            "reachability": _params_json(self.reach_params),
        }


def _finite_or_none(v: float) -> float | None:
    return None if v != v else float(v)


def _params_json(p: Any) -> dict[str, Any]:
    items = p.as_flat_dict() if isinstance(p, SaferadParams) else asdict(p)
    return {k: (sorted(v) if isinstance(v, frozenset) else v) for k, v in items.items()}


def _fingerprint(folder: FsPath, configs: Sequence[ReplayConfig], frames_mode: str,
                 params: SaferadParams, reach_params: ReachabilityParams, share: bool) -> str:
    """Changes when anything that decides a sequence's result changes (inputs or settings)."""
    stats = []
    for name in ("radar_data.h5", "scenes.json"):
        path = folder / name
        if not path.is_file():
            raise RadarScenesFormatError(folder.name, name, "-", "file missing")
        with open(path, "rb") as fh:  # content, not size and mtime: a file rewritten in
            digest = hashlib.file_digest(fh, "sha256").hexdigest()  # place keeps both
        stats.append((name, digest))
    doc = {"v": CACHE_VERSION, "code": _code_hash(), "files": stats, "frames": frames_mode,
           "share": share,
           "configs": [c.key for c in configs], "params": _params_json(params),
           "reach": _params_json(reach_params)}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


_CODE_HASH: str | None = None


def _code_hash() -> str:
    """Hash of the saferad sources, subpackages included: a cached result never outlives the
    code that made it."""
    global _CODE_HASH
    if _CODE_HASH is None:
        h = hashlib.sha256()
        root = FsPath(__file__).resolve().parent.parent
        for path in sorted(root.rglob("*.py")):
            h.update(path.relative_to(root).as_posix().encode())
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
    except KeyboardInterrupt:
        if own and pool is not None:
            pool.terminate()  # Ctrl-C: stop now (the workers ignore SIGINT)
        raise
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
