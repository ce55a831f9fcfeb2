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
from sim.radar.rngbox import rng_box  # noqa: E402
from sim.scan import RadarScan, ScanBlock  # noqa: E402

__all__ = ["RADARSCENES_MOUNTINGS", "REAR_MOUNTINGS", "Mounting", "RadarParams", "ScanRequests",
           "TargetTables", "Targets", "detection_probability", "draw_received_power",
           "monte_carlo_pd", "simulate_scans"]

LABEL_STATIC = int(Label.STATIC)  # ghosts, ground, noise
_VEHICLE_LABELS = np.array([int(Label.CAR), int(Label.TRUCK)])


@dataclass
class Targets:
    """Per-target constants, shape ``(M,)``: scattering model and radar properties.

    ``rcs_db`` the target's own log-normal draw (dBsm); ``model`` codes of
    :data:`sim.radar.scatterers.MODELS`; ``spacing`` of outline / diffuse scatterers (m);
    ``z_lo, z_hi`` scatterer heights (m); ``height`` top of the target (m, for occlusion and
    body scaling); ``phase`` gait phase offset in [0, 1); ``actor`` the VRU index or -1;
    ``track_id`` bytes; ``mirror`` walls that make multipath ghosts (parked vehicles,
    labelled CAR or TRUCK without an actor, are mirrors too); ``centres`` each class's
    ``TargetClass.centres`` share and ``wheels`` its ``(wheelbase, hub_height)`` (m), shape
    (M, 2) (None: no centres for any target).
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
    centres: np.ndarray | None = None
    wheels: np.ndarray | None = None

    def __len__(self) -> int:
        return self.rcs_db.shape[0]

    def constants(self) -> np.ndarray:
        """The kernel's per-target table, shape (M, 13) (see ``kernel._scatter``): column 9
        flags the vehicles (outline targets labelled CAR or TRUCK), whose outline
        ``RadarParams.vehicle_cells`` samples per resolution cell and whose scatterers
        ``RadarParams.vehicle_extent`` spreads in height; column 10 a vehicle's share of
        its RCS in its dominant centres (``TargetClass.centres``; 0 for other targets),
        columns 11 and 12 its wheelbase and hub height (m; 0 without centres)."""
        if not len(self):
            return np.zeros((0, 13))
        vehicle = (np.asarray(self.model) == 0) & np.isin(self.label, _VEHICLE_LABELS)
        if self.centres is None:
            centres, wheels = np.zeros(len(self)), np.zeros((len(self), 2))
        else:
            centres = np.where(vehicle, np.asarray(self.centres, dtype=float), 0.0)
            wheels = np.asarray(self.wheels, dtype=float).reshape(len(self), 2)
            if np.any((centres > 0) & ~(wheels > 0).all(axis=1)):
                raise ValueError("targets with centres need wheels (wheelbase, hub height) > 0")
            wheels = np.where((centres > 0)[:, None], wheels, 0.0)
        return np.column_stack([
            self.model.astype(float), self.spacing, self.z_lo, self.z_hi,
            10.0 ** (self.rcs_db / 10.0), self.aspect_db, self.swerling.astype(float),
            self.height, self.phase, vehicle.astype(float), centres, wheels])

    def tables(self) -> TargetTables:
        """What :func:`simulate_scans` derives from the targets, to build once per world."""
        # reflectors of multipath ghosts: walls and the flanks of parked vehicles (Kraus 2020)
        mirror = np.asarray(self.mirror, dtype=np.bool_) | (
            (np.asarray(self.actor) < 0) & np.isin(self.label, _VEHICLE_LABELS))
        return TargetTables(
            constants=self.constants(), mirror=mirror,
            label=np.append(self.label, LABEL_STATIC).astype(np.uint8),
            actor=np.append(self.actor, -1).astype(np.int32),
            track_id=np.append(np.asarray(self.track_id, dtype="S36"),
                               np.array([b""], dtype="S36")))


@dataclass(frozen=True)
class TargetTables:
    """:meth:`Targets.tables`: the kernel's per-target ``constants`` (M, 13) and ``mirror``
    flags (M,; walls and parked vehicles), and the detections' ``label`` (uint8), ``actor``
    (int32) and ``track_id`` (S36) per target, shape (M + 1,): the last row is the one of
    ghosts, ground returns and noise (static, no actor, no track)."""

    constants: np.ndarray
    mirror: np.ndarray
    label: np.ndarray
    actor: np.ndarray
    track_id: np.ndarray


@dataclass
class ScanRequests:
    """``S`` scans to simulate: mounting index, time (s), timestamp (µs), ego rear-axle pose
    ``(ex, ey, eyaw)`` (world), speed ``ev`` (m/s) and yaw rate ``ew`` (rad/s) at that time;
    target boxes ``(cx, cy, h, a, b)`` of shape ``(S, M, 5)`` and velocities ``(vx, vy)``
    of shape ``(S, M, 2)``; ``arc`` the arc length each target has walked, ``(S, M)`` (m,
    drives the gait phase; None: 0)."""

    mount: np.ndarray
    t: np.ndarray
    timestamp: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    eyaw: np.ndarray
    ev: np.ndarray
    ew: np.ndarray
    box: np.ndarray
    vel: np.ndarray
    arc: np.ndarray | None = None


def simulate_scans(params: RadarParams, targets: Targets, req: ScanRequests,
                   rng: np.random.Generator, uuid_start: int = 0,
                   tables: TargetTables | None = None, lift: ThresholdLift | None = None
                   ) -> list[RadarScan]:
    """Simulate ``S`` scans at once; returns them in request order, each with its sensor,
    timestamp, time and ego pose, speed and yaw rate, detections numbered from
    ``uuid_start`` on. ``tables`` may pass ``targets.tables()`` precomputed. ``lift``: the
    threshold lowering of SPEC 14.5 inside world discs (:mod:`sim.cfar_lift`); inactive or
    None, nothing changes."""
    n_scans = req.t.shape[0]
    m = len(targets)
    tab = targets.tables() if tables is None else tables
    boxes = np.ascontiguousarray(req.box, dtype=float).reshape(n_scans, m, 5)
    vel = np.ascontiguousarray(req.vel, dtype=float).reshape(n_scans, m, 2)
    arc = (np.zeros((n_scans, m)) if req.arc is None
           else np.ascontiguousarray(req.arc, dtype=float))
    ego = np.column_stack([req.ex, req.ey, req.eyaw, req.ev, req.ew]).astype(float)
    mount = np.asarray(req.mount, dtype=np.int64)
    discs, factor, extra_d = _NO_DISCS, 1.0, 0
    if lift is not None and lift.active:
        discs, factor = lift.discs, lift.factor()
        thr = -math.log(params.pfa)
        extra = params.n_cells * (math.exp(-factor * thr) - math.exp(-thr))
        extra_d = int(extra + 8.0 * math.sqrt(extra) + 20)
    M, owner, counts = scan_kernel(params._packed, params._mount, mount, ego, boxes, vel, arc,
                                   tab.constants, tab.mirror, extra_d, rng_box(rng), discs,
                                   factor)
    return _to_scans(params, tab, req, ego, mount, M, owner, counts.tolist(), uuid_start)


_NO_DISCS = np.zeros((0, 3))


def _to_scans(params: RadarParams, tab: TargetTables, req: ScanRequests, ego: np.ndarray,
              mount: np.ndarray, M: np.ndarray, owner: np.ndarray, counts: list[int],
              uuid_start: int) -> list[RadarScan]:
    """The kernel's detections (measured rows ``M`` in RadarScan's field order, target row
    ``owner`` of ``tab``) as one :class:`~sim.scan.ScanBlock`, cut into one
    :class:`RadarScan` per request (``counts`` detections each)."""
    sensor_ids = params.sensor_ids
    sids = [sensor_ids[k] for k in mount.tolist()]
    us = np.asarray(req.timestamp).tolist()
    block = ScanBlock(
        M, np.repeat(np.asarray(us, dtype=np.int64), counts),
        np.repeat(np.asarray(sids, dtype=np.uint8), counts),
        np.arange(uuid_start, uuid_start + owner.shape[0], dtype=np.int64),
        tab.track_id[owner], tab.label[owner], tab.actor[owner])
    out = []
    lo = 0
    for c, e, sid, u, t in zip(counts, ego.tolist(), sids, us, np.asarray(req.t).tolist(),
                               strict=True):
        out.append(RadarScan._in_block(block, lo, lo + c, (e[0], e[1], e[2]), e[3], e[4],
                                       sid, u, t))
        lo += c
    return out
