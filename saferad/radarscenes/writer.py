"""Write one sequence in the RadarScenes format: the project's only writer (tests,
benchmarks and the simulator's exporter :mod:`sim.recording` all call it)."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath

import h5py
import numpy as np


def write_sequence(folder: str | os.PathLike[str], radar: np.ndarray, odometry: np.ndarray,
                   scans: Sequence[tuple[int, int, int, int, int]], *,
                   sequence_name: str | None = None, category: str = "train",
                   image_names: Sequence[str] | None = None,
                   extra_datasets: Mapping[str, np.ndarray] | None = None) -> None:
    """Write one sequence in the RadarScenes format.

    ``radar`` and ``odometry`` are structured arrays (:data:`~.format.RADAR_DTYPE`,
    :data:`~.format.ODOMETRY_DTYPE` or any dtype h5py stores); ``scans`` lists
    ``(timestamp, sensor_id, start, end, odometry_index)`` in time order. ``scenes.json``
    gets all nine scene keys; ``odometry_timestamp`` comes from the odometry row;
    ``image_name`` is ``image_names[i]`` (default ``<timestamp>.jpg``). ``extra_datasets``
    are written to ``radar_data.h5`` after ``radar_data`` and ``odometry`` (the official
    reader ignores them).
    """
    n_dup = len(scans) - len({int(s[0]) for s in scans})
    if n_dup:  # scenes.json keys scans by timestamp: a repeated one would be lost
        raise ValueError(f"{n_dup} scans repeat an earlier scan's timestamp; RadarScenes keys "
                         "scans by timestamp, so each must be unique")
    folder = FsPath(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if image_names is not None and len(image_names) != len(scans):
        raise ValueError(f"image_names has {len(image_names)} entries for {len(scans)} scans")
    with h5py.File(folder / "radar_data.h5", "w") as fh:
        fh.create_dataset("radar_data", data=radar)
        fh.create_dataset("odometry", data=odometry)
        for name, data in (extra_datasets or {}).items():
            fh.create_dataset(name, data=data)
    ts = [int(s[0]) for s in scans]
    sensors = [int(s[1]) for s in scans]
    last_of: dict[int, int] = {}
    prev_same: list[int | None] = []
    for t, sid in zip(ts, sensors, strict=True):
        prev_same.append(last_of.get(sid))
        last_of[sid] = t
    next_same: list[int | None] = [None] * len(ts)
    first_of: dict[int, int] = {}
    for i in range(len(ts) - 1, -1, -1):
        next_same[i] = first_of.get(sensors[i])
        first_of[sensors[i]] = ts[i]
    odo_ts = np.asarray(odometry["timestamp"])
    scenes = {}
    for i, (t, sid, start, end, oi) in enumerate(scans):
        scenes[str(int(t))] = {
            "sensor_id": int(sid),
            "prev_timestamp": ts[i - 1] if i else None,
            "next_timestamp": ts[i + 1] if i + 1 < len(ts) else None,
            "prev_timestamp_same_sensor": prev_same[i],
            "next_timestamp_same_sensor": next_same[i],
            "odometry_timestamp": int(odo_ts[oi]),
            "odometry_index": int(oi),
            "image_name": image_names[i] if image_names is not None else f"{int(t)}.jpg",
            "radar_indices": [int(start), int(end)],
        }
    meta = {"sequence_name": sequence_name or folder.name, "category": category,
            "first_timestamp": ts[0] if ts else None, "last_timestamp": ts[-1] if ts else None,
            "scenes": scenes}
    with open(folder / "scenes.json", "w", encoding="utf-8") as fh:
        json.dump(meta, fh)
