"""The synthetic corner radar: turns world targets into RadarScenes-style detections.

A detection-level model calibrated to RadarScenes (radar-calibration notes; figures from
``python -m sim.calibration``), compiled with numba. Per scan of one sensor, by stage:

1. :mod:`~sim.radar.scatterers`: scattering centres of every target in range and field of
   view — along the *visible* edges of cars, walls, kerbs, poles (spaced per class), inside
   vegetation, or the body segments of pedestrians and cyclists (:mod:`~sim.radar.gait`,
   with limb micro-Doppler); occlusion per scatterer, with heights;
2. :mod:`~sim.radar.clutter`: diffuse ground patches (before occlusion);
3. :mod:`~sim.radar.receiver`: merging per (range, azimuth, Doppler) resolution cell, SNR
   from the radar equation with a two-way elevation beam, per-cycle Swerling fluctuation and
   a square-law detector, and the angle estimator's limit of returns per range-Doppler cell;
4. :mod:`~sim.radar.clutter`: multipath ghosts of detections behind walls (moving targets
   too) and Poisson noise false alarms;
5. :mod:`~sim.radar.measurement`: noise on range, azimuth, radial velocity and RCS, and the
   sensor -> car -> world frames.

Parameters: :mod:`~sim.radar.params`. The kernel draws from the generator it is given only
(``World`` gives the radar its own stream), so the same seed gives bit-identical scans.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from saferad.radarscenes import Label
from sim.detection import detection_probability, draw_received_power, monte_carlo_pd
from sim.radar import _cache

_cache.refresh()  # before the kernels are imported (numba misses cross-module edits)

from sim.cfar_lift import ThresholdLift  # noqa: E402
from sim.radar.kernel import scan_kernel  # noqa: E402
from sim.radar.params import (  # noqa: E402
    RADARSCENES_MOUNTINGS,
    REAR_MOUNTINGS,
    Mounting,
    RadarParams,
)
from sim.radar.receiver import D_GHOST, D_SCAN, D_TGT  # noqa: E402
from sim.radar.scatterers import MODELS  # noqa: E402
from sim.scan import RadarScan  # noqa: E402

__all__ = ["RADARSCENES_MOUNTINGS", "REAR_MOUNTINGS", "Mounting", "RadarParams", "ScanRequests",
           "Targets", "detection_probability", "draw_received_power", "monte_carlo_pd",
           "simulate_scans"]

LABEL_STATIC = int(Label.STATIC)  # ghosts, ground, noise


@dataclass
class Targets:
    """Per-target constants, shape ``(M,)``: scattering model and radar properties.

    ``rcs_db`` the target's own log-normal draw (dBsm); ``model`` codes of
    :data:`sim.radar.scatterers.MODELS`; ``spacing`` of outline / diffuse scatterers (m);
    ``z_lo, z_hi`` scatterer heights (m); ``height`` top of the target (m, for occlusion and
    body scaling); ``phase`` gait phase offset in [0, 1); ``actor`` the VRU index or -1;
    ``track_id`` bytes; ``mirror`` walls that make multipath ghosts.
    """

    rcs_db: np.ndarray
    swerling: np.ndarray
    model: np.ndarray
    spacing: np.ndarray
    z_lo: np.ndarray
    z_hi: np.ndarray
    aspect_db: np.ndarray
    height: np.ndarray
    phase: np.ndarray
    label: np.ndarray
    actor: np.ndarray
    track_id: np.ndarray
    mirror: np.ndarray

    def __len__(self) -> int:
        return self.rcs_db.shape[0]

    def constants(self) -> np.ndarray:
        """The kernel's per-target table, shape (M, 9) (see ``kernel._scatter``)."""
        return np.column_stack([
            self.model.astype(float), self.spacing, self.z_lo, self.z_hi,
            10.0 ** (self.rcs_db / 10.0), self.aspect_db, self.swerling.astype(float),
            self.height, self.phase]) if len(self) else np.zeros((0, 9))

    def max_scatterers(self, box_a: np.ndarray, box_b: np.ndarray) -> int:
        """Upper bound of scatterers per scan over all targets (buffer size)."""
        sp = self.spacing
        outline = 2 * (np.rint(2 * box_a / sp) + np.rint(2 * box_b / sp)) + 4
        diffuse = np.rint(4 * box_a * box_b / sp ** 2) + 1
        n = np.select([self.model == MODELS["outline"], self.model == MODELS["diffuse"],
                       self.model == MODELS["group"]], [outline, diffuse, 24], 8)
        return int(n.sum())


@dataclass
class ScanRequests:
    """``S`` scans to simulate: mounting index, time (s), timestamp (µs), ego rear-axle pose
    ``(ex, ey, eyaw)`` (world), speed ``ev`` (m/s) and yaw rate ``ew`` (rad/s) at that time;
    target boxes ``(cx, cy, h, a, b)`` and velocities ``(vx, vy)`` of shape ``(S, M)``;
    ``arc`` the arc length each target has walked (m, drives the gait phase; None: 0)."""

    mount: np.ndarray
    t: np.ndarray
    timestamp: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    eyaw: np.ndarray
    ev: np.ndarray
    ew: np.ndarray
    box: tuple[np.ndarray, ...]
    vel: tuple[np.ndarray, np.ndarray]
    arc: np.ndarray | None = None


def simulate_scans(params: RadarParams, targets: Targets, req: ScanRequests,
                   rng: np.random.Generator, uuid_start: int = 0,
                   constants: np.ndarray | None = None, lift: ThresholdLift | None = None
                   ) -> tuple[RadarScan, np.ndarray]:
    """Simulate ``S`` scans at once; returns all detections (grouped by scan, in request
    order) and the detection count per scan, shape ``(S,)``. ``constants`` may pass
    ``targets.constants()`` precomputed. ``lift``: the threshold lowering of SPEC 14.5
    inside world discs (:mod:`sim.cfar_lift`); inactive or None, nothing changes."""
    n_scans = req.t.shape[0]
    m = len(targets)
    boxes = np.ascontiguousarray(np.stack(req.box, axis=-1), dtype=float).reshape(n_scans, m, 5)
    vel = np.ascontiguousarray(np.stack(req.vel, axis=-1), dtype=float).reshape(n_scans, m, 2)
    arc = (np.zeros((n_scans, m)) if req.arc is None
           else np.ascontiguousarray(req.arc, dtype=float))
    tc = targets.constants() if constants is None else constants
    ego = np.column_stack([req.ex, req.ey, req.eyaw, req.ev, req.ew]).astype(float)
    a_max = boxes[..., 3].max(axis=0) if n_scans else np.zeros(m)
    b_max = boxes[..., 4].max(axis=0) if n_scans else np.zeros(m)
    ground = params.ground_rate + 8.0 * np.sqrt(params.ground_rate) + 20
    cap_b = targets.max_scatterers(a_max, b_max) + int(ground) + 16
    cap_d = n_scans * (2 * cap_b + 64)
    discs, factor = np.zeros((0, 3)), 1.0
    if lift is not None and lift.active:
        discs, factor = lift.discs, lift.factor()
        thr = -math.log(params.pfa)
        extra = params.n_cells * (math.exp(-factor * thr) - math.exp(-thr))
        cap_d += n_scans * int(extra + 8.0 * math.sqrt(extra) + 20)
    D, M = scan_kernel(params._packed, params._mount, np.asarray(req.mount, dtype=np.int64),
                       ego, boxes, vel, arc, tc, np.asarray(targets.mirror, dtype=np.bool_),
                       cap_b, cap_d, rng, discs, factor)
    return _to_scan(params, targets, req, D, M, uuid_start), np.bincount(
        D[:, D_SCAN].astype(np.int64), minlength=n_scans)


def _to_scan(params: RadarParams, targets: Targets, req: ScanRequests, D: np.ndarray,
             M: np.ndarray, uuid_start: int) -> RadarScan:
    scan = D[:, D_SCAN].astype(np.int64)
    tgt = D[:, D_TGT].astype(np.int64)
    has = (tgt >= 0) & (D[:, D_GHOST] == 0)
    tc = np.maximum(tgt, 0)
    if len(targets):
        label = np.where(has, targets.label[tc], LABEL_STATIC)
        actor = np.where(has, targets.actor[tc], -1)
        track = np.where(has, targets.track_id[tc], np.array(b"", dtype="S36"))
    else:
        label = np.full(scan.shape[0], LABEL_STATIC)
        actor = np.full(scan.shape[0], -1)
        track = np.full(scan.shape[0], b"", dtype="S36")
    sensor_ids = np.array(params.sensor_ids, dtype=np.uint8)
    return RadarScan(
        timestamp=np.asarray(req.timestamp)[scan], sensor_id=sensor_ids[req.mount[scan]],
        range_sc=M[:, 0], azimuth_sc=M[:, 1], rcs=M[:, 4], vr=M[:, 2], vr_compensated=M[:, 3],
        x_cc=M[:, 5], y_cc=M[:, 6], x_seq=M[:, 7], y_seq=M[:, 8],
        uuid=uuid_start + np.arange(scan.shape[0]), track_id=track, label_id=label,
        actor=actor)
