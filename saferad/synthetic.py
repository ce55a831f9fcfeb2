"""Small synthetic radar data for demos and benchmarks (not a sensor model: see ``sim``).

Two generators:

* :func:`random_frame` — one cloud with a realistic mix for timing: a few dense objects of
  2-30 points, many static points on lines (parked cars, walls), uniform low-RCS clutter.
* :func:`crossing_sequence` — the ego drives straight along a lane of parked cars while a
  pedestrian crosses its path; each cycle carries the cloud, the ego pose, the plan and a
  ground-truth mask of detections of the pedestrian while it is in conflict with the ego.

The radar is idealised as one sensor at the rear-axle centre: radial directions are taken
from the VF origin. Pedestrian returns carry micro-doppler spread in ``vr_comp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from saferad.frames import world_to_vehicle
from saferad.path import Path
from saferad.pointcloud import PointCloud
from saferad.radarscenes.format import Label
from saferad.units import KMH_PER_MPS
from saferad.vehicle import DEFAULT_VEHICLE


def _radial(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """Component of velocity (vx, vy) along the line of sight from the VF origin."""
    r = np.hypot(x, y)
    r = np.where(r > 1e-9, r, 1.0)
    return (vx * x + vy * y) / r


def _cloud(x, y, vx, vy, rcs, v_ego, rng, label, track_id, vr_noise=0.05) -> PointCloud:
    vr_comp = _radial(x, y, vx, vy) + rng.normal(0.0, vr_noise, x.shape[0])
    vr = vr_comp - _radial(x, y, np.full_like(x, v_ego), np.zeros_like(x))
    return PointCloud(x, y, vr, vr_comp, rcs, label=label, track_id=track_id)


def random_frame(n: int, rng: np.random.Generator, v_ego: float = 4.0) -> PointCloud:
    """A cloud of exactly ``n`` points: ~20 % on objects, ~60 % static, the rest clutter."""
    n_obj = int(0.2 * n)
    n_static = int(0.6 * n)
    n_clutter = n - n_obj - n_static
    parts = []
    # objects of 2-30 points, moving at pedestrian to car speeds
    left = n_obj
    track = 1
    while left > 0:
        k = min(left, int(rng.integers(2, 31)))
        cx, cy = rng.uniform(2, 30), rng.uniform(-8, 8)
        x = cx + rng.normal(0, 0.4, k)
        y = cy + rng.normal(0, 0.4, k)
        speed, heading = rng.uniform(0.5, 6.0), rng.uniform(-np.pi, np.pi)
        vx = np.full(k, speed * np.cos(heading))
        vy = np.full(k, speed * np.sin(heading))
        parts.append(_cloud(x, y, vx, vy, rng.normal(-5, 6, k), v_ego, rng,
                            np.full(k, Label.PEDESTRIAN), np.full(k, track), vr_noise=0.3))
        left -= k
        track += 1
    # static points along lines at y = +-4 (parked cars) and y = +-12 (walls)
    side = rng.choice([-12.0, -4.0, 4.0, 12.0], n_static)
    x = rng.uniform(-10, 40, n_static)
    y = side + rng.normal(0, 0.3, n_static)
    z = np.zeros(n_static)
    parts.append(_cloud(x, y, z, z, rng.normal(5, 6, n_static), v_ego, rng,
                        np.full(n_static, Label.STATIC), np.zeros(n_static, dtype=int)))
    # clutter
    x = rng.uniform(-20, 60, n_clutter)
    y = rng.uniform(-20, 20, n_clutter)
    vx, vy = rng.normal(0, 1.5, n_clutter), rng.normal(0, 1.5, n_clutter)
    parts.append(_cloud(x, y, vx, vy, rng.uniform(-25, -5, n_clutter), v_ego, rng,
                        np.full(n_clutter, Label.STATIC), np.zeros(n_clutter, dtype=int)))
    return PointCloud.concatenate(parts)


@dataclass(frozen=True)
class SyntheticCycle:
    """One cycle of a synthetic sequence: the raw cloud (VF), ego pose (world), the plan,
    the ground-truth conflict mask B (per point), the time (s) and the pedestrian's world
    position (m)."""

    cloud: PointCloud
    ego_pose: tuple[float, float, float]
    path: Path
    truth: np.ndarray
    time: float
    pedestrian_xy: tuple[float, float]


def crossing_sequence(n_cycles: int = 70, seed: int = 0, *, v_ego: float = 15 / KMH_PER_MPS,
                      v_ped: float = 1.4, ped_heading: float = np.deg2rad(120.0),
                      cycle_time: float = 0.075,
                      conflict_time: float = 4.0, ped_rcs_db: float = -11.0,
                      clutter_rate: float = 8.0) -> list[SyntheticCycle]:
    """A pedestrian crossing from the right, timed to reach the ego's lane centre at
    ``conflict_time`` (s) where the ego's front bumper arrives at that moment. It walks at
    ``v_ped`` (m/s) with world heading ``ped_heading`` (rad; 90 deg = straight across,
    larger = also towards the ego, which gives its returns a radial velocity).

    The ego drives along world +x from the origin at ``v_ego`` (m/s) and plans constant
    motion. Parked cars line both sides at world y = +-4.5 m. The truth mask marks the
    pedestrian's detections in cycles where, moving straight on, pedestrian and ego
    footprints (each inflated by 0.3 m) meet within the plan's 3 s horizon.
    """
    rng = np.random.default_rng(seed)
    ped_vx, ped_vy = v_ped * np.cos(ped_heading), v_ped * np.sin(ped_heading)
    meet_x = DEFAULT_VEHICLE.d_front + v_ego * conflict_time
    ped_x0, ped_y0 = meet_x - ped_vx * conflict_time, -ped_vy * conflict_time
    car_x = np.arange(-5.0, 80.0, 2.7)
    cycles = []
    plan = Path.constant_motion(v_ego, 0.0)
    for i in range(n_cycles):
        t = i * cycle_time
        pose = (v_ego * t, 0.0, 0.0)
        px, py = ped_x0 + ped_vx * t, ped_y0 + ped_vy * t
        parts = []
        # parked cars: 1-2 points on the aisle-side edge of each car in view
        wx = np.repeat(car_x, 2) + rng.uniform(0, 2.0, 2 * car_x.size)
        wy = np.tile([-3.6, 3.6], car_x.size) + rng.normal(0, 0.1, 2 * car_x.size)
        keep = rng.random(wx.size) < 0.6
        sx, sy = world_to_vehicle(wx[keep], wy[keep], pose)
        z = np.zeros(sx.size)
        parts.append(_cloud(sx, sy, z, z, rng.normal(8, 5, sx.size), v_ego, rng,
                            np.full(sx.size, Label.STATIC), np.zeros(sx.size, dtype=int)))
        # the pedestrian: 2-6 returns of a merged multi-radar cycle, weak, micro-doppler
        k = int(rng.integers(2, 7))
        qx, qy = world_to_vehicle(np.array([px]), np.array([py]), pose)
        x = qx[0] + rng.normal(0, 0.15, k)
        y = qy[0] + rng.normal(0, 0.15, k)
        cloud = _cloud(x, y, np.full(k, ped_vx), np.full(k, ped_vy),
                       rng.normal(ped_rcs_db, 4, k),
                       v_ego, rng, np.full(k, Label.PEDESTRIAN), np.ones(k, dtype=int))
        micro = PointCloud(cloud.x, cloud.y, cloud.vr + (md := rng.normal(0, 0.8, k)),
                           cloud.vr_comp + md, cloud.rcs, label=cloud.label,
                           track_id=cloud.track_id)
        parts.append(micro)
        n_ped = k
        # clutter
        m = int(rng.poisson(clutter_rate))
        cx, cy = rng.uniform(0, 40, m), rng.uniform(-15, 15, m)
        parts.append(_cloud(cx, cy, rng.normal(0, 1.5, m), rng.normal(0, 1.5, m),
                            rng.uniform(-25, -8, m), v_ego, rng, np.full(m, Label.STATIC),
                            np.zeros(m, dtype=int)))
        full = PointCloud.concatenate(parts)
        truth = np.zeros(len(full), dtype=bool)
        if _in_conflict(pose[0], v_ego, px, py, ped_vx, ped_vy):
            start = len(parts[0])
            truth[start:start + n_ped] = True
        cycles.append(SyntheticCycle(full, pose, plan, truth, t, (px, py)))
    return cycles


def _in_conflict(ego_x: float, v_ego: float, ped_x: float, ped_y: float, ped_vx: float,
                 ped_vy: float, horizon: float = 3.0, margin: float = 0.3) -> bool:
    tau = np.linspace(0.0, horizon, 31)
    front = ego_x + DEFAULT_VEHICLE.d_front + v_ego * tau + margin
    rear = ego_x - DEFAULT_VEHICLE.d_rear + v_ego * tau - margin
    x = ped_x + ped_vx * tau
    y = ped_y + ped_vy * tau
    ped_half_l, ped_half_w = 0.25, 0.3
    overlap_x = (x + ped_half_l >= rear) & (x - ped_half_l <= front)
    overlap_y = np.abs(y) <= DEFAULT_VEHICLE.width / 2 + margin + ped_half_w
    return bool(np.any(overlap_x & overlap_y))
