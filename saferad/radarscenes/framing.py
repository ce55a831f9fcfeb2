"""Group a sequence's scans into frames (one cloud per cycle), merged or one per scan.

Merged and per-scan frames alike take car-frame positions from ``x_seq, y_seq`` and the
reference scan's odometry row (not ``x_cc``), so both modes share one transform. Points keep
file order within a frame (scans by time, rows as stored): the reachability tie-break
depends on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from saferad.frames import world_to_vehicle
from saferad.radarscenes.format import FRAME_MODES
from saferad.radarscenes.reader import RadarSequence, range_rows


@dataclass(frozen=True)
class Frames:
    """One cloud per cycle for a whole sequence, as flat struct-of-arrays.

    Points of frame ``i`` are ``offsets[i]:offsets[i+1]`` of the point arrays, in file order.
    Point arrays, shape (n_points,): ``x, y`` (m, car frame of the frame's reference scan),
    ``vr, vr_comp`` (m/s), ``rcs`` (dBsm), ``label`` (RadarScenes label id), ``track``
    (track code, -1 = none), ``row`` (row of ``radar_data``), ``frame`` (frame index).
    Frame arrays, shape (n_frames,): ``timestamp`` (µs, reference scan), ``n_scans``,
    ``pose_x, pose_y, pose_yaw`` (world = sequence frame, m, rad), ``vx`` (m/s),
    ``yaw_rate`` (rad/s), all from the reference scan's odometry row.
    """

    mode: str
    offsets: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vr: np.ndarray
    vr_comp: np.ndarray
    rcs: np.ndarray
    label: np.ndarray
    track: np.ndarray
    row: np.ndarray
    frame: np.ndarray
    timestamp: np.ndarray
    n_scans: np.ndarray
    pose_x: np.ndarray
    pose_y: np.ndarray
    pose_yaw: np.ndarray
    vx: np.ndarray
    yaw_rate: np.ndarray

    def __len__(self) -> int:
        return self.timestamp.shape[0]

    @property
    def n_points(self) -> int:
        return self.x.shape[0]


def frame_of_scans(sensor_id: np.ndarray, mode: str = "merged") -> np.ndarray:
    """Frame index of every scan (time order).

    ``"merged"``: consecutive scans share a frame while no sensor repeats; a new frame
    starts when a sensor id recurs. ``"per-scan"``: one frame per scan.
    """
    if mode not in FRAME_MODES:
        raise ValueError(f"frames must be one of {list(FRAME_MODES)}, got {mode!r}")
    n = sensor_id.shape[0]
    if mode == "per-scan":
        return np.arange(n, dtype=np.int64)
    out = np.empty(n, dtype=np.int64)
    seen: set[int] = set()
    frame = -1
    for i, s in enumerate(sensor_id.tolist()):  # per scan, not per point
        if frame < 0 or s in seen:
            frame += 1
            seen = set()
        seen.add(s)
        out[i] = frame
    return out


def build_frames(seq: RadarSequence, mode: str = "merged") -> Frames:
    """Group the scans of ``seq`` into frames and express each frame's points in its car frame.

    The reference of a frame is its last scan: its odometry row gives the pose (the points'
    ``x_seq, y_seq`` are transformed into that car frame), ``vx`` and ``yaw_rate``. Rows
    dropped for NaN are absent; a frame may be empty.
    """
    scans = seq.scans
    fid_scan = frame_of_scans(scans.sensor_id, mode)
    n_frames = int(fid_scan[-1]) + 1 if len(scans) else 0
    last_scan = np.empty(n_frames, dtype=np.int64)
    last_scan[fid_scan] = np.arange(len(scans))  # later scans overwrite: the last one stays
    odo = scans.odometry_index[last_scan]
    o = seq.odometry
    pose_x, pose_y, pose_yaw = o["x_seq"][odo], o["y_seq"][odo], o["yaw_seq"][odo]

    rows = range_rows(scans.start, scans.end)
    fid_row = np.repeat(fid_scan, scans.end - scans.start)
    keep = seq.valid[rows]
    rows, fid_row = rows[keep], fid_row[keep]
    r = seq.radar
    x, y = world_to_vehicle(r["x_seq"][rows], r["y_seq"][rows],
                            (pose_x[fid_row], pose_y[fid_row], pose_yaw[fid_row]))
    offsets = np.zeros(n_frames + 1, dtype=np.int64)
    np.cumsum(np.bincount(fid_row, minlength=n_frames), out=offsets[1:])
    return Frames(
        mode=mode, offsets=offsets, x=x, y=y,
        vr=r["vr"][rows], vr_comp=r["vr_compensated"][rows], rcs=r["rcs"][rows],
        label=r["label_id"][rows], track=seq.track_code[rows], row=rows, frame=fid_row,
        timestamp=scans.timestamp[last_scan], n_scans=np.bincount(fid_scan, minlength=n_frames),
        pose_x=pose_x, pose_y=pose_y, pose_yaw=pose_yaw,
        vx=o["vx"][odo], yaw_rate=o["yaw_rate"][odo])
