"""Read RadarScenes sequences with plain h5py + json (the format: :mod:`.format`).

A data folder (``.../data``) holds ``sequence_<N>/radar_data.h5`` (compound datasets
``radar_data``, one row per detection, and ``odometry``) and ``sequence_<N>/scenes.json``
(one entry per scan of one radar). See ``research/radarscenes-format.md`` for the format.

This module is the boundary: every problem with a file is raised here as a
:class:`RadarScenesFormatError` naming the sequence, the file and the field. It reads each
dataset once per sequence and works on whole-sequence columns afterwards (no per-scan h5
access). Framing is :mod:`saferad.radarscenes.framing`; the replay
(:mod:`saferad.openloop.replay`) runs the pipeline.

Scan order is the ``next_timestamp`` chain from ``first_timestamp`` (the official reader's
order); it must visit every scan, with strictly increasing timestamps and row ranges that
do not go back in the file. Points keep file order within a frame (scans by time, rows as
stored): the reachability tie-break depends on it.

Decisions [decided]: the chain must end at ``last_timestamp``; every row of a scan must
carry the scan's ``timestamp`` and ``sensor_id``; rows outside every scan's range are
ignored (not counted as dropped); a non-finite odometry row that a scan uses is an error
(the format notes report NaN only in ``radar_data``).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import h5py
import numpy as np

from saferad.radarscenes.format import (
    ODOMETRY_FIELDS,
    PIPELINE_FIELDS,
    RADAR_FIELDS,
    RadarScenesFormatError,
)

_SEQ_RE = re.compile(r"^sequence_(\d+)$")


# --------------------------------------------------------------------------------- data set
def list_sequences(data_dir: str | os.PathLike[str]) -> list[str]:
    """Names of the ``sequence_<N>`` folders in ``data_dir``, by ascending N.

    ``data_dir`` is the ``data`` folder; a folder holding ``data/`` (the unpacked ZIP's
    ``RadarScenes/``) is accepted too.
    """
    root = resolve_data_dir(data_dir)
    found = []
    for entry in os.scandir(root):
        m = _SEQ_RE.match(entry.name)
        if m and entry.is_dir():
            found.append((int(m.group(1)), entry.name))
    return [name for _, name in sorted(found)]


def resolve_data_dir(data_dir: str | os.PathLike[str]) -> FsPath:
    """The folder that holds the ``sequence_<N>`` folders, or a clear error."""
    root = FsPath(data_dir)
    if not root.is_dir():
        raise FileNotFoundError(f"RadarScenes data folder {str(root)!r} does not exist")
    if not any(_SEQ_RE.match(p.name) for p in root.iterdir()) and (root / "data").is_dir():
        root = root / "data"
    if not any(_SEQ_RE.match(p.name) and p.is_dir() for p in root.iterdir()):
        raise FileNotFoundError(f"no sequence_<N> folders in {str(root)!r}")
    return root


# --------------------------------------------------------------------------------- sequence
@dataclass(frozen=True)
class ScanTable:
    """The scans of one sequence in time order; every array has shape (n_scans,).

    ``timestamp`` (µs), ``sensor_id``, ``start``/``end`` (rows ``start:end`` of
    ``radar_data``), ``odometry_index`` (row of ``odometry`` for the scan's pose).
    """

    timestamp: np.ndarray
    sensor_id: np.ndarray
    start: np.ndarray
    end: np.ndarray
    odometry_index: np.ndarray

    def __len__(self) -> int:
        return self.timestamp.shape[0]


@dataclass(frozen=True)
class RadarSequence:
    """One sequence read into memory: scan table and whole-sequence columns.

    ``radar`` maps each of :data:`RADAR_FIELDS` (and ``uuid`` when present) to a column of
    all rows (floats as float64, ints as int64, ids as stored). ``track_code`` is an int64
    code per row, equal codes = equal ``track_id``, ``-1`` for the empty id (no object).
    ``valid`` marks the rows inside a scan with no NaN in :data:`PIPELINE_FIELDS`;
    ``rows_dropped_nan`` counts the in-scan rows that failed that test.
    ``duplicate_scans`` counts the scans lost to a repeated timestamp key in ``scenes.json``
    (JSON keeps the last entry of a key; the earlier scan's rows then lie outside every
    scan and are not read).
    """

    name: str
    folder: FsPath
    scans: ScanTable
    radar: Mapping[str, np.ndarray]
    track_code: np.ndarray
    odometry: Mapping[str, np.ndarray]
    valid: np.ndarray
    rows_dropped_nan: int
    duplicate_scans: int = 0

    @property
    def n_rows(self) -> int:
        return self.valid.shape[0]

    def __len__(self) -> int:
        return len(self.scans)

    def scan(self, i: int) -> ScanView:
        """Scan ``i`` (time order): its rows of every column, NaN rows included, and pose."""
        a, b = int(self.scans.start[i]), int(self.scans.end[i])
        o = int(self.scans.odometry_index[i])
        return ScanView(int(self.scans.timestamp[i]), int(self.scans.sensor_id[i]),
                        {k: v[a:b] for k, v in self.radar.items()}, self.valid[a:b],
                        {k: v[o] for k, v in self.odometry.items()})

    def iter_scans(self) -> Iterator[ScanView]:
        """Every scan in time order (a view per scan; the data are read already)."""
        for i in range(len(self.scans)):
            yield self.scan(i)


@dataclass(frozen=True)
class ScanView:
    """One radar scan: ``radar`` maps each column to the scan's rows (file order), ``valid``
    marks rows without NaN in the pipeline fields, ``odometry`` is the scan's pose row."""

    timestamp: int
    sensor_id: int
    radar: Mapping[str, np.ndarray]
    valid: np.ndarray
    odometry: Mapping[str, Any]


def read_sequence(folder: str | os.PathLike[str]) -> RadarSequence:
    """Read ``folder/scenes.json`` and ``folder/radar_data.h5`` and validate them."""
    folder = FsPath(folder)
    name = folder.name
    scenes_path = folder / "scenes.json"
    h5_path = folder / "radar_data.h5"
    for path in (scenes_path, h5_path):
        if not path.is_file():
            raise RadarScenesFormatError(name, path.name, "-", f"file missing in {str(folder)!r}")
    try:
        with open(scenes_path, encoding="utf-8") as fh:
            text = fh.read()
        meta = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RadarScenesFormatError(name, "scenes.json", "-", f"not valid JSON: {exc}") from None
    radar_rec, odo_rec = _read_h5(name, h5_path)
    radar = _columns(name, "radar_data", radar_rec, RADAR_FIELDS)
    if "uuid" in (radar_rec.dtype.names or ()):
        radar["uuid"] = radar_rec["uuid"]
    odometry = _columns(name, "odometry", odo_rec, ODOMETRY_FIELDS)
    n_rows = radar_rec.shape[0]
    scans = _scan_table(name, meta, n_rows, odo_rec.shape[0])
    _check_rows_match_scans(name, scans, radar)
    _check_odometry(name, scans, odometry)

    in_scan = np.zeros(n_rows, dtype=bool)
    _mark_ranges(in_scan, scans.start, scans.end)
    finite = np.ones(n_rows, dtype=bool)
    for f in PIPELINE_FIELDS:
        finite &= np.isfinite(radar[f])
    valid = in_scan & finite
    dropped = int(np.count_nonzero(in_scan & ~finite))
    return RadarSequence(name, folder, scans, radar, _track_codes(radar["track_id"]), odometry,
                         valid, dropped, _duplicate_scans(text, meta))


def _duplicate_scans(text: str, meta: Any) -> int:
    """Scan entries of ``scenes.json`` hidden by a later entry with the same timestamp key."""
    scenes = meta.get("scenes") if isinstance(meta, dict) else None
    if not isinstance(scenes, dict) or text.count('"next_timestamp"') <= len(scenes):
        return 0  # one "next_timestamp" per scan entry: no key was repeated (the fast path)
    hidden = 0

    def pairs_hook(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        nonlocal hidden
        obj = dict(pairs)
        if pairs and all(isinstance(v, dict) and "next_timestamp" in v for _, v in pairs):
            hidden += len(pairs) - len(obj)  # the scenes object: timestamp -> scan entry
        return obj

    json.loads(text, object_pairs_hook=pairs_hook)
    return hidden


def iter_sequences(data_dir: str | os.PathLike[str], names: Sequence[str] | None = None
                   ) -> Iterator[RadarSequence]:
    """Read the sequences of ``data_dir`` one after the other (all, or ``names``)."""
    root = resolve_data_dir(data_dir)
    for name in list_sequences(root) if names is None else names:
        yield read_sequence(root / name)


def _read_h5(name: str, path: FsPath) -> tuple[np.ndarray, np.ndarray]:
    try:
        fh = h5py.File(path, "r")
    except OSError as exc:
        raise RadarScenesFormatError(name, "radar_data.h5", "-", f"cannot open: {exc}") from None
    out = []
    with fh:
        for key in ("radar_data", "odometry"):
            if key not in fh:
                raise RadarScenesFormatError(name, "radar_data.h5", key, "dataset missing")
            ds = fh[key]
            if not isinstance(ds, h5py.Dataset) or ds.dtype.names is None or ds.ndim != 1:
                raise RadarScenesFormatError(name, "radar_data.h5", key,
                                             "expected a 1-D compound dataset")
            # one read per dataset; everything else slices memory. read_direct into a
            # preallocated array is ~5x faster than ds[()] for compound rows
            arr = np.empty(ds.shape, dtype=ds.dtype)
            if arr.shape[0]:
                try:
                    ds.read_direct(arr)
                except (TypeError, ValueError):  # e.g. variable-length fields
                    arr = ds[()]
            out.append(arr)
    return out[0], out[1]


def _columns(name: str, dataset: str, rec: np.ndarray, spec: Mapping[str, str]
             ) -> dict[str, np.ndarray]:
    cols: dict[str, np.ndarray] = {}
    names = rec.dtype.names or ()
    for field, kinds in spec.items():
        if field not in names:
            raise RadarScenesFormatError(name, f"radar_data.h5/{dataset}", field,
                                         f"column missing (have {list(names)})")
        col = rec[field]
        if col.dtype.kind not in kinds:
            want = {"iu": "integer", "f": "floating point", "SOU": "bytes or string"}[kinds]
            raise RadarScenesFormatError(name, f"radar_data.h5/{dataset}", field,
                                         f"dtype {col.dtype} is not {want}")
        if kinds == "f":
            col = col.astype(np.float64)
        elif kinds == "iu":
            col = col.astype(np.int64)
        cols[field] = col
    return cols


def _scan_table(name: str, meta: Any, n_rows: int, n_odo: int) -> ScanTable:
    """The scan table; a vectorised check accepts well-formed files, anything it does not
    accept goes through :func:`_scan_table_checked`, which names the problem."""
    try:
        table = _scan_table_fast(meta, n_rows, n_odo)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError):
        table = None
    return table if table is not None else _scan_table_checked(name, meta, n_rows, n_odo)


def _scan_table_fast(meta: Any, n_rows: int, n_odo: int) -> ScanTable | None:
    """Accepts exactly what the checked walk accepts: when the chain from first_timestamp
    visits every scan with rising times, it is the scans sorted by time."""
    scenes = meta["scenes"]
    if not scenes:
        return None
    keys = list(scenes)
    ts = np.array([int(k) for k in keys], dtype=np.int64)
    if [str(t) for t in ts.tolist()] != keys:  # keys must be plain decimal integers
        return None
    order = np.argsort(ts, kind="stable")
    ts = ts[order]
    vals = [scenes[keys[i]] for i in order.tolist()]
    cols = {}
    for key in ("sensor_id", "odometry_index"):
        raw = [v[key] for v in vals]
        if not all(type(x) is int for x in raw):
            return None
        cols[key] = np.array(raw, dtype=np.int64)
    idx = [v["radar_indices"] for v in vals]
    if not all(type(x) is list and len(x) == 2 and type(x[0]) is int and type(x[1]) is int
               for x in idx):
        return None
    se = np.array(idx, dtype=np.int64).reshape(-1, 2)
    nxt = [v["next_timestamp"] for v in vals]
    first, last = meta["first_timestamp"], meta["last_timestamp"]
    if type(first) is not int or type(last) is not int or nxt[-1] is not None \
            or not all(type(x) is int for x in nxt[:-1]):
        return None
    ok = (first == ts[0] and last == ts[-1] and np.all(np.diff(ts) > 0)
          and np.array_equal(np.array(nxt[:-1], dtype=np.int64), ts[1:])
          and np.all(se[:, 0] >= 0) and np.all(se[:, 0] <= se[:, 1])
          and np.all(se[:, 1] <= n_rows) and np.all(se[1:, 0] >= se[:-1, 1])
          and np.all(cols["odometry_index"] >= 0) and np.all(cols["odometry_index"] < n_odo))
    if not ok:
        return None
    return ScanTable(ts, cols["sensor_id"], se[:, 0].copy(), se[:, 1].copy(),
                     cols["odometry_index"])


def _scan_table_checked(name: str, meta: Any, n_rows: int, n_odo: int) -> ScanTable:
    file = "scenes.json"
    if not isinstance(meta, dict):
        raise RadarScenesFormatError(name, file, "-", "top level must be an object")
    for key in ("first_timestamp", "last_timestamp", "scenes"):
        if key not in meta:
            raise RadarScenesFormatError(name, file, key, "key missing")
    scenes = meta["scenes"]
    if not isinstance(scenes, dict) or not scenes:
        raise RadarScenesFormatError(name, file, "scenes", "must be a non-empty object")
    first = _as_int(name, "first_timestamp", meta["first_timestamp"])
    last = _as_int(name, "last_timestamp", meta["last_timestamp"])
    n = len(scenes)
    ts = np.empty(n, dtype=np.int64)
    cols = {k: np.empty(n, dtype=np.int64) for k in ("sensor_id", "start", "end", "odo")}
    cur: int | None = first
    i = 0
    while cur is not None:
        scene = scenes.get(str(cur))
        if scene is None:
            where = "first_timestamp" if i == 0 else f"scenes[{ts[i - 1]}].next_timestamp"
            raise RadarScenesFormatError(name, file, where, f"timestamp {cur} is not a scene key")
        if i == n:
            raise RadarScenesFormatError(name, file, f"scenes[{cur}].next_timestamp",
                                         "the next_timestamp chain loops")
        if i and cur <= ts[i - 1]:
            raise RadarScenesFormatError(
                name, file, f"scenes[{ts[i - 1]}].next_timestamp",
                f"scans out of order: next scan {cur} is not after {ts[i - 1]}")
        where = f"scenes[{cur}]"
        if not isinstance(scene, dict):
            raise RadarScenesFormatError(name, file, where,
                                         f"must be an object, got {type(scene).__name__}")
        for key in ("sensor_id", "radar_indices", "odometry_index", "next_timestamp"):
            if key not in scene:
                raise RadarScenesFormatError(name, file, f"{where}.{key}", "key missing")
        idx = scene["radar_indices"]
        if not isinstance(idx, list) or len(idx) != 2:
            raise RadarScenesFormatError(name, file, f"{where}.radar_indices",
                                         f"must be [start, end], got {idx!r}")
        start = _as_int(name, f"{where}.radar_indices[0]", idx[0])
        end = _as_int(name, f"{where}.radar_indices[1]", idx[1])
        if not 0 <= start <= end <= n_rows:
            raise RadarScenesFormatError(
                name, file, f"{where}.radar_indices",
                f"[{start}, {end}] is not a row range of radar_data ({n_rows} rows)")
        if i and start < cols["end"][i - 1]:
            raise RadarScenesFormatError(
                name, file, f"{where}.radar_indices",
                f"scans out of order: rows [{start}, {end}] start before the end "
                f"({cols['end'][i - 1]}) of the previous scan {ts[i - 1]}")
        odo = _as_int(name, f"{where}.odometry_index", scene["odometry_index"])
        if not 0 <= odo < n_odo:
            raise RadarScenesFormatError(name, file, f"{where}.odometry_index",
                                         f"{odo} is not a row of odometry ({n_odo} rows)")
        ts[i] = cur
        cols["sensor_id"][i] = _as_int(name, f"{where}.sensor_id", scene["sensor_id"])
        cols["start"][i], cols["end"][i], cols["odo"][i] = start, end, odo
        nxt = scene["next_timestamp"]
        cur = None if nxt is None else _as_int(name, f"{where}.next_timestamp", nxt)
        i += 1
    if i != n:
        raise RadarScenesFormatError(name, file, "scenes",
                                     f"the next_timestamp chain from first_timestamp visits "
                                     f"{i} of {n} scans")
    if ts[-1] != last:
        raise RadarScenesFormatError(name, file, "last_timestamp",
                                     f"{last} is not the last scan of the chain ({ts[-1]})")
    return ScanTable(ts, cols["sensor_id"], cols["start"], cols["end"], cols["odo"])


def _as_int(name: str, where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise RadarScenesFormatError(name, "scenes.json", where,
                                     f"must be an integer, got {value!r}")
    return value


def _check_rows_match_scans(name: str, scans: ScanTable, radar: Mapping[str, np.ndarray]
                            ) -> None:
    lengths = scans.end - scans.start
    rows = range_rows(scans.start, scans.end)
    scan_of_row = np.repeat(np.arange(len(scans)), lengths)
    for field, expected in (("timestamp", scans.timestamp), ("sensor_id", scans.sensor_id)):
        bad = np.flatnonzero(radar[field][rows] != expected[scan_of_row])
        if bad.shape[0]:
            k = scan_of_row[bad[0]]
            raise RadarScenesFormatError(
                name, "radar_data.h5/radar_data", field,
                f"row {rows[bad[0]]} has {field} {radar[field][rows[bad[0]]]} but lies in scan "
                f"{scans.timestamp[k]} (scenes.json {field} {expected[k]}); "
                f"{bad.shape[0]} such rows")


def _check_odometry(name: str, scans: ScanTable, odometry: Mapping[str, np.ndarray]) -> None:
    used = np.unique(scans.odometry_index)
    for field in ("x_seq", "y_seq", "yaw_seq", "vx", "yaw_rate"):
        bad = used[~np.isfinite(odometry[field][used])]
        if bad.shape[0]:
            raise RadarScenesFormatError(
                name, "radar_data.h5/odometry", field,
                f"row {bad[0]} (used by a scan) is not finite; {bad.shape[0]} such rows")


def range_rows(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(start[i], end[i])`` without a Python loop."""
    lengths = end - start
    total = int(lengths.sum())
    if total == 0:
        return np.empty(0, dtype=np.int64)
    offsets = np.cumsum(lengths) - lengths
    return np.repeat(start - offsets, lengths) + np.arange(total)


def _mark_ranges(mask: np.ndarray, start: np.ndarray, end: np.ndarray) -> None:
    mask[range_rows(start, end)] = True


def _track_codes(track_id: np.ndarray) -> np.ndarray:
    """int64 code per row: equal ids share a code, the empty id (no object) is -1."""
    if track_id.dtype.kind == "O":
        track_id = np.array([t.encode() if isinstance(t, str) else bytes(t) for t in track_id],
                            dtype=bytes)
    elif track_id.dtype.kind == "U":
        track_id = np.char.encode(track_id)
    # only moving objects carry an id (a few % of rows): sort those, not every row.
    # An S id is empty when its first byte is NUL (numpy pads with NULs)
    if track_id.dtype.itemsize:
        tracked = np.flatnonzero(track_id[:, None].view(np.uint8)[:, 0] != 0)
    else:
        tracked = np.empty(0, dtype=np.int64)
    codes = np.full(track_id.shape[0], -1, dtype=np.int64)
    if tracked.shape[0]:
        _, inv = np.unique(track_id[tracked], return_inverse=True)
        codes[tracked] = inv.ravel()
    return codes


