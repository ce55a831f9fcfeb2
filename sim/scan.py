"""Radar scans as a struct of arrays with every RadarScenes detection field.

:class:`RadarScan` holds the detections of one or more scans: the 14 RadarScenes fields
(radarscenes-format notes section 2) plus ``actor`` (index of the world target a detection
came from: VRUs ``0..A-1``; ``-1`` for parked cars, walls, ground and noise), which is
ground truth for the simulator and is never exported. ``to_pointcloud()`` gives the
``saferad.PointCloud`` of the car-frame fields.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from saferad import PointCloud
from saferad.frames import world_to_vehicle

#: Fields in RadarScenes order, with the dtype used here and on export.
FIELDS: tuple[tuple[str, str], ...] = (
    ("timestamp", "int64"),        # µs, the scan's time on every row
    ("sensor_id", "uint8"),        # radar id
    ("range_sc", "float64"),       # m, sensor frame
    ("azimuth_sc", "float64"),     # rad, sensor frame, CCW, 0 = boresight
    ("rcs", "float64"),            # dBsm
    ("vr", "float64"),             # m/s, measured range rate, negative = approaching
    ("vr_compensated", "float64"),  # m/s, ego motion removed
    ("x_cc", "float64"),           # m, car frame at the scan's time
    ("y_cc", "float64"),
    ("x_seq", "float64"),          # m, world (sequence) frame
    ("y_seq", "float64"),
    ("uuid", "int64"),             # detection counter; exported as a 36-char id
    ("track_id", "S36"),           # b"" when no moving object
    ("label_id", "uint8"),         # RadarScenes raw label id
)
FIELD_NAMES: tuple[str, ...] = tuple(n for n, _ in FIELDS) + ("actor",)
_DTYPES: tuple[tuple[str, np.dtype], ...] = tuple(
    (n, np.dtype(d)) for n, d in (*FIELDS, ("actor", "int32")))
_FIELD_SET = frozenset(FIELD_NAMES)
_set = object.__setattr__


class RadarScan:
    """Detections (struct of arrays, length ``n``); see :data:`FIELDS` for units.

    A single scan carries the scan's ``timestamp`` and ``sensor_id`` on every row plus
    ``ego_pose`` (world x, y, yaw of the rear-axle centre at the scan time), ``ego_speed``
    (m/s) and ``ego_yaw_rate`` (rad/s) as scalars; a merged cloud may mix scans.
    """

    __slots__ = (*FIELD_NAMES, "ego_pose", "ego_speed", "ego_yaw_rate", "sensor",
                 "timestamp_us", "time_s", "_span", "_lazy")

    def __setattr__(self, name: str, value: Any) -> None:
        # a field rebound is no longer its radar block's rows (merge_cycle then takes the
        # field itself); the trusted constructors set their slots directly
        if name in _FIELD_SET:
            if getattr(self, "_lazy", False):  # (unset while unpickling)
                self._fill()
            _set(self, "_span", None)
        _set(self, name, value)

    def __getattr__(self, name: str) -> Any:
        # only reached for an unset slot: the fields of a scan cut from a radar block are
        # its rows, made (as views) when first read
        if name in _FIELD_SET and self._lazy:
            self._fill()
            return object.__getattribute__(self, name)
        raise AttributeError(f"'RadarScan' object has no attribute {name!r}")

    def _fill(self) -> None:
        """Set the fields of a block scan (:meth:`_in_block`) to its block's rows."""
        block, lo, hi = self._span
        for name, arr in zip(FIELD_NAMES, block.rows(lo, hi), strict=True):
            _set(self, name, arr)
        _set(self, "_lazy", False)

    def __init__(self, ego_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 ego_speed: float = 0.0, ego_yaw_rate: float = 0.0, *,
                 sensor: int | None = None, timestamp_us: int | None = None,
                 time_s: float | None = None, **fields: np.ndarray) -> None:
        _set(self, "_lazy", False)
        n = None
        for name, dtype in _DTYPES:
            if name not in fields:
                raise ValueError(f"RadarScan is missing field {name!r}")
            arr = fields.pop(name)
            if type(arr) is not np.ndarray or (arr.dtype is not dtype and arr.dtype != dtype):
                arr = np.asarray(arr, dtype=dtype)  # (an array of the dtype is kept as is)
            if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
                raise ValueError(f"RadarScan field {name!r} has shape {arr.shape}, expected "
                                 f"({n if n is not None else 'n'},)")
            n = arr.shape[0]
            setattr(self, name, arr)
        if fields:
            raise ValueError(f"unknown RadarScan field(s) {sorted(fields)}")
        self.ego_pose = tuple(float(v) for v in ego_pose)
        self.ego_speed = float(ego_speed)
        self.ego_yaw_rate = float(ego_yaw_rate)
        self.sensor = sensor
        self.timestamp_us = timestamp_us
        self.time_s = time_s
        self._span = None

    @classmethod
    def _trusted(cls, like: RadarScan, sensor: int | None, timestamp_us: int | None,
                 arrays: Iterable[np.ndarray]) -> RadarScan:
        """A scan of ``arrays`` (in :data:`FIELD_NAMES` order, of the right dtypes and one
        length, as made from valid scans) with the ego scalars of ``like``: no checks."""
        return cls._of(arrays, like.ego_pose, like.ego_speed, like.ego_yaw_rate, sensor,
                       timestamp_us, like.time_s)

    @classmethod
    def _of(cls, arrays: Iterable[np.ndarray], ego_pose: tuple[float, float, float],
            ego_speed: float, ego_yaw_rate: float, sensor: int | None,
            timestamp_us: int | None, time_s: float | None) -> RadarScan:
        """A scan of ``arrays`` (in :data:`FIELD_NAMES` order, of the right dtypes and one
        length) and the given scalars (Python floats and ints): no checks."""
        out = cls._bare(ego_pose, ego_speed, ego_yaw_rate, sensor, timestamp_us, time_s, None)
        for name, arr in zip(FIELD_NAMES, arrays, strict=True):
            _set(out, name, arr)
        return out

    @classmethod
    def _bare(cls, ego_pose: tuple[float, float, float], ego_speed: float,
              ego_yaw_rate: float, sensor: int | None, timestamp_us: int | None,
              time_s: float | None, span: tuple[ScanBlock, int, int] | None) -> RadarScan:
        """A scan with its scalars and no field arrays: lazy views of ``span`` if given."""
        out = object.__new__(cls)
        _set(out, "ego_pose", ego_pose)
        _set(out, "ego_speed", ego_speed)
        _set(out, "ego_yaw_rate", ego_yaw_rate)
        _set(out, "sensor", sensor)
        _set(out, "timestamp_us", timestamp_us)
        _set(out, "time_s", time_s)
        _set(out, "_span", span)
        _set(out, "_lazy", span is not None)
        return out

    @classmethod
    def _in_block(cls, block: ScanBlock, lo: int, hi: int, ego_pose: tuple[float, float, float],
                  ego_speed: float, ego_yaw_rate: float, sensor: int, timestamp_us: int,
                  time_s: float) -> RadarScan:
        """The rows ``lo:hi`` of ``block`` as one scan (views, made when a field is first
        read: :func:`merge_cycle` gathers from the block without them), with its scalars."""
        return cls._bare(ego_pose, ego_speed, ego_yaw_rate, sensor, timestamp_us, time_s,
                         (block, lo, hi))

    timestamp: np.ndarray
    sensor_id: np.ndarray
    range_sc: np.ndarray
    azimuth_sc: np.ndarray
    rcs: np.ndarray
    vr: np.ndarray
    vr_compensated: np.ndarray
    x_cc: np.ndarray
    y_cc: np.ndarray
    x_seq: np.ndarray
    y_seq: np.ndarray
    uuid: np.ndarray
    track_id: np.ndarray
    label_id: np.ndarray
    actor: np.ndarray

    def __len__(self) -> int:
        if self._lazy:
            return self._span[2] - self._span[1]
        return self.range_sc.shape[0]

    def __repr__(self) -> str:
        sid = sorted(set(self.sensor_id.tolist()))
        return f"RadarScan(n={len(self)}, sensors={sid})"

    @classmethod
    def empty(cls) -> RadarScan:
        return cls(**{n: np.empty(0, dtype=d) for n, d in (*FIELDS, ("actor", "int32"))})

    def fields(self) -> dict[str, np.ndarray]:
        return {n: getattr(self, n) for n in FIELD_NAMES}

    def select(self, index) -> RadarScan:
        """The detections picked by a boolean mask or an index array."""
        index = np.asarray(index)
        if index.dtype == bool and index.shape != (len(self),):
            raise ValueError(f"mask has shape {index.shape}, expected ({len(self)},)")
        return RadarScan._trusted(self, self.sensor, self.timestamp_us,
                                  [getattr(self, n)[index] for n in FIELD_NAMES])

    @classmethod
    def concatenate(cls, scans: Iterable[RadarScan]) -> RadarScan:
        """All detections in order; the ego scalars are taken from the last scan."""
        scans = list(scans)
        if not scans:
            return cls.empty()
        last = scans[-1]
        one = len(scans) == 1
        return cls._trusted(last, last.sensor if one else None,
                            last.timestamp_us if one else None,
                            [np.concatenate([getattr(s, n) for s in scans]) for n in FIELD_NAMES])

    def in_frame_of(self, pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        """Positions re-projected from the world frame into the car frame at ``pose``, m.

        Use this, not ``x_cc``, to merge scans taken at different poses (notes section 10).
        """
        return world_to_vehicle(self.x_seq, self.y_seq, pose)

    def to_pointcloud(self, pose: tuple[float, float, float] | None = None) -> PointCloud:
        """A ``saferad.PointCloud`` in the car frame (the scan's own, or ``pose``'s)."""
        if pose is None:
            x, y = self.x_cc, self.y_cc
        else:
            x, y = self.in_frame_of(pose)
        return PointCloud(x, y, self.vr, self.vr_compensated, self.rcs,
                          timestamp=self.timestamp, sensor_id=self.sensor_id,
                          label=self.label_id, track_id=self.track_id, uuid=self.uuid)


class ScanBlock:
    """The detections of several scans in one set of arrays, as the radar returns them:
    ``floats`` (9, n), the float fields' rows in :data:`FIELDS` order (``range_sc`` ..
    ``y_seq``), and the other fields, shape (n,) each. Its scans are slices
    (:meth:`RadarScan._in_block`); :func:`merge_cycle` gathers from it in one indexing per
    field instead of concatenating."""

    __slots__ = ("floats", "timestamp", "sensor_id", "uuid", "track_id", "label_id", "actor")

    def __init__(self, floats: np.ndarray, timestamp: np.ndarray, sensor_id: np.ndarray,
                 uuid: np.ndarray, track_id: np.ndarray, label_id: np.ndarray,
                 actor: np.ndarray) -> None:
        self.floats, self.timestamp, self.sensor_id, self.uuid = floats, timestamp, sensor_id, uuid
        self.track_id, self.label_id, self.actor = track_id, label_id, actor

    def rows(self, lo: int, hi: int) -> list[np.ndarray]:
        """Every field (in :data:`FIELD_NAMES` order) of the rows ``lo:hi`` (views)."""
        return [self.timestamp[lo:hi], self.sensor_id[lo:hi], *self.floats[:, lo:hi],
                self.uuid[lo:hi], self.track_id[lo:hi], self.label_id[lo:hi],
                self.actor[lo:hi]]

    def gather(self, spans: list[tuple[int, int]]) -> list[np.ndarray]:
        """Every field of the row ranges ``spans`` one after the other (new arrays)."""
        # (one index and one take per field: cheaper than a concatenation of slices each)
        idx = np.concatenate([np.arange(lo, hi) for lo, hi in spans]) if spans else \
            np.empty(0, dtype=np.int64)
        return [self.timestamp.take(idx), self.sensor_id.take(idx),
                *self.floats.take(idx, axis=1), self.uuid.take(idx), self.track_id.take(idx),
                self.label_id.take(idx), self.actor.take(idx)]


def merge_cycle(scans: Iterable[RadarScan]) -> RadarScan:
    """The one rule for a perception cycle's cloud: of the scans completed in the last world
    step (time order), the latest of each sensor, sensors by ascending id (at most one scan
    per radar, as the replay's merged frames). Re-project it into the ego's frame now with
    ``merge_cycle(step.scans).to_pointcloud(pose=ego.pose)``: static points line up, a
    moving target's points keep the position of their own scan (up to one cycle old)."""
    latest: dict[int, RadarScan] = {}
    for s in scans:
        latest[s.sensor] = s
    chosen = [latest[k] for k in sorted(latest)]
    spans = [s._span for s in chosen]
    if chosen and all(sp is not None and sp[0] is spans[0][0] for sp in spans):
        # scans of one radar block: the float fields gathered in one go (the same arrays
        # as concatenating field by field)
        last = chosen[-1]
        one = len(chosen) == 1
        return RadarScan._of(spans[0][0].gather([(lo, hi) for _, lo, hi in spans]),
                             last.ego_pose, last.ego_speed,
                             last.ego_yaw_rate, last.sensor if one else None,
                             last.timestamp_us if one else None, last.time_s)
    return RadarScan.concatenate(chosen)

