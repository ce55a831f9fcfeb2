"""The synthetic corner radar: turns world targets into RadarScenes-style detections.

A statistical detection-level model (as MathWorks ``radarDataGenerator``) with explicit
parking-lot mechanisms (radar-model notes sections 1-3, 7). Per scan of one sensor:

1. scattering centres on the *visible* outline of every target in range and field of view
   (1 + Poisson(n - 1) per target; cars fewer with range);
2. line-of-sight occlusion by every other target (2-D slab test, [decided]: occluders are
   opaque whatever their height);
3. SNR from the radar equation against a reference, with aspect loss and the two-way
   near-range elevation-beam loss ``20 log10 eta(R)``;
4. per-cycle Swerling fluctuation and detection of ``|sqrt(SNR) + noise|^2 > -ln Pfa``
   (a Monte Carlo of the receiver, matching :func:`detection_probability`);
5. masking of detections within one resolution cell of one >= ``masking_db`` stronger;
6. ground returns (diffuse, static) and noise false alarms (Poisson ``n_cells * Pfa``);
7. measurement noise on range, azimuth, radial velocity and RCS; micro-Doppler for VRUs.

The RCS a detection reports is the one the radar infers from the received power, so
fades, aspect and the near-range loss show in it, as in RadarScenes. Not here: where the
targets are (``sim.world``) and file formats (``sim.recording``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.cfar_lift import ThresholdLift
from sim.detection import detection_probability, draw_received_power, monte_carlo_pd
from sim.geometry import box_corners, segment_hits_box, wrap_angle
from sim.scan import RadarScan


@dataclass(frozen=True)
class Mounting:
    """A radar on the ego: ``sensor_id``, position ``x, y`` (car frame, m), ``yaw`` (rad)."""

    sensor_id: int
    x: float
    y: float
    yaw: float


#: The four RadarScenes mountings (radarscenes-format notes section 4, sensors.json).
RADARSCENES_MOUNTINGS: tuple[Mounting, ...] = (
    Mounting(1, 3.663, -0.873, -1.48418552),
    Mounting(2, 3.86, -0.70, -0.436185662),
    Mounting(3, 3.86, 0.70, 0.436185662),
    Mounting(4, 3.663, 0.873, 1.48418552),
)
#: Optional rear corner radars for reversing [K]: 5 cm inside the rear bumper (d_rear 1.0 m),
#: looking 135 degrees from the heading. Ids 5 and 6 are outside RadarScenes' 1..4.
REAR_MOUNTINGS: tuple[Mounting, ...] = (
    Mounting(5, -0.95, -0.75, -2.35619449),
    Mounting(6, -0.95, 0.75, 2.35619449),
)


__all__ = ["RADARSCENES_MOUNTINGS", "REAR_MOUNTINGS", "Mounting", "RadarParams", "ScanRequests",
           "Targets", "detection_probability", "draw_received_power", "elevation_eta",
           "monte_carlo_pd", "simulate_scans"]


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ValueError(msg)


@dataclass(frozen=True)
class RadarParams:
    """Every radar parameter, with its source (radar-model notes, section 1 unless said).

    Timing: ``cycle_time`` 0.0735 s nominal per sensor (RadarScenes ≈73.5 ms measured,
    format notes section 9), each sensor's period drawn in ``cycle_time * (1 ± cycle_spread)``
    (0.03: real files show 72-75 ms) with a random phase (free-running, unsynchronised) and
    ``cycle_jitter`` 0.5 ms per cycle [K].
    Coverage: ``fov_deg`` ±60, ``max_range`` 100 m (RadarScenes), ``min_range`` 0.2 m [K].
    Resolution: ``range_res`` 0.15 m; ``az_res_deg`` 0.5 at boresight widening as 1/cos to
    ``az_res_max_deg`` 2.0; ``vr_res`` 0.028 m/s (RadarScenes).
    Noise: range ``max(range_noise_floor 0.05, range_res/sqrt(2 SNR))``, azimuth likewise
    with floor 0.25 deg (Skolnik; floors [K]); ``vr_noise`` 0.05 m/s (nuScenes ±0.1 km/h
    [S]); ``rcs_noise_db`` 1.0 dB calibration spread [K].
    Detection: ``pfa`` 1e-4 per cell over ``n_range_cells * n_doppler_cells`` = 256 x 128
    cells (≈3.3 false alarms per scan); reference ``snr_ref_db`` 19.4 dB for ``rcs_ref``
    0 dBsm at ``range_ref`` 100 m (Pd 0.9, Swerling I); ``interference_db`` 0 (a scenario
    parameter, 0-10 dB, Longman 2026).
    Near-range loss: sensor at ``sensor_height`` 0.5 m with an elevation beam of
    ±``elevation_half_beam_deg`` 10 deg; ``eta`` = lit fraction of the target's height, at
    least ``eta_floor`` 0.05 [K].
    Masking: a detection within one cell (range, azimuth, Doppler) of one at least
    ``masking_db`` 10 dB stronger is dropped [K]; neighbours are searched among the
    ``masking_neighbours`` 6 nearest in range of the same scan.
    Ground and other static scatterers (kerbs, markings, drains): Poisson ``ground_rate``
    20 patches per scan at ``ground_min_range`` (where the beam meets the ground,
    h / tan(el) ≈ 2.8 m) to ``ground_max_range`` 30 m, RCS ``ground_rcs_mean`` -20 ±
    ``ground_rcs_std`` 5 dBsm, Swerling I [K] (Kurz 2021: diffuse, Rayleigh). With it a scan
    of the default lot holds ≈30-40 detections (most ground behind parked cars is occluded),
    fewer than RadarScenes' ≈95 (ego stationary) to ≈205 (moving, city streets) (format
    notes section 9), whose scenes hold buildings, kerbs and vegetation.
    Cars: points per scan ``max(2, n_1m * R^-car_points_exp)``, exponent 0.35 fitted to
    RadarScenes' ≈12 at 1 m and ≈5 at 15 m (notes section 4) [K].
    Visibility: ``visibility_oversample`` (default 1) candidate centres are drawn per wanted
    one and the first visible ones kept, so a partly hidden target keeps its point count on
    its visible part (a parked car seen past its neighbour shows its aisle-side end) [K]; 1
    draws the points on the whole outline and drops the hidden ones. Measured on the
    default lively lot: 3 raises the mean from 42 to 55 detections per scan (a car 1 m away:
    4.6 -> 9.3, RadarScenes ≈12) and costs about 23 % of the environment's step rate.
    False alarms: uniform in range, azimuth and ``vr`` within ±``clutter_vr_max`` 20 m/s [K].
    Multipath ghosts: each detection of a target, mirrored in each wall the sensor sees on
    the same side, appears behind the wall with probability ``ghost_prob`` 0.05 per cycle,
    ``ghost_loss_db`` 10 dB weaker, with the mirrored velocity's Doppler (notes section 1:
    Kraus 2020 qualitative, values [K]); ghosts are labelled STATIC.
    """

    mountings: tuple[Mounting, ...] = RADARSCENES_MOUNTINGS
    cycle_time: float = 0.0735
    cycle_spread: float = 0.03
    cycle_jitter: float = 0.0005
    fov_deg: float = 60.0
    max_range: float = 100.0
    min_range: float = 0.2
    range_res: float = 0.15
    az_res_deg: float = 0.5
    az_res_max_deg: float = 2.0
    vr_res: float = 0.028
    range_noise_floor: float = 0.05
    az_noise_floor_deg: float = 0.25
    vr_noise: float = 0.05
    rcs_noise_db: float = 1.0
    pfa: float = 1e-4
    n_range_cells: int = 256
    n_doppler_cells: int = 128
    snr_ref_db: float = 19.4
    rcs_ref: float = 0.0
    range_ref: float = 100.0
    interference_db: float = 0.0
    sensor_height: float = 0.5
    elevation_half_beam_deg: float = 10.0
    eta_floor: float = 0.05
    masking_db: float = 10.0
    masking_neighbours: int = 6
    ground_rate: float = 20.0
    ground_min_range: float = 2.8
    ground_max_range: float = 30.0
    ground_rcs_mean: float = -20.0
    ground_rcs_std: float = 5.0
    car_points_exp: float = 0.35
    visibility_oversample: int = 1
    clutter_vr_max: float = 20.0
    ghost_prob: float = 0.05
    ghost_loss_db: float = 10.0
    micro_doppler: bool = True
    _mount: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check(0.0 < self.pfa < 1.0, f"pfa must be in (0, 1), got {self.pfa}")
        _check(len(self.mountings) >= 1, "mountings must hold at least one Mounting")
        ids = [m.sensor_id for m in self.mountings]
        _check(len(set(ids)) == len(ids), f"mounting sensor ids must be unique, got {ids}")
        for name in ("cycle_time", "max_range", "range_res", "az_res_deg", "az_res_max_deg",
                     "vr_res", "range_ref", "sensor_height", "elevation_half_beam_deg",
                     "ground_max_range"):
            _check(getattr(self, name) > 0, f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("cycle_jitter", "min_range", "range_noise_floor", "az_noise_floor_deg",
                     "vr_noise", "rcs_noise_db", "interference_db", "ground_rate",
                     "ground_rcs_std", "car_points_exp", "clutter_vr_max", "masking_db"):
            _check(getattr(self, name) >= 0, f"{name} must be >= 0, got {getattr(self, name)}")
        _check(0.0 <= self.cycle_spread < 0.5,
               f"cycle_spread must be in [0, 0.5), got {self.cycle_spread}")
        _check(self.cycle_jitter < 0.25 * self.cycle_time,
               f"cycle_jitter must be < cycle_time / 4, got {self.cycle_jitter}")
        _check(0.0 < self.fov_deg <= 90.0, f"fov_deg must be in (0, 90], got {self.fov_deg}")
        _check(self.min_range < self.max_range, "min_range must be < max_range")
        _check(self.ground_min_range < self.ground_max_range,
               "ground_min_range must be < ground_max_range")
        _check(0.0 < self.eta_floor <= 1.0, f"eta_floor must be in (0, 1], got {self.eta_floor}")
        _check(self.n_range_cells >= 1 and self.n_doppler_cells >= 1, "cell counts must be >= 1")
        _check(self.masking_neighbours >= 0, "masking_neighbours must be >= 0")
        _check(isinstance(self.visibility_oversample, int) and self.visibility_oversample >= 1,
               f"visibility_oversample must be an integer >= 1, got {self.visibility_oversample}")
        _check(0.0 <= self.ghost_prob <= 1.0, f"ghost_prob must be in [0, 1], got "
               f"{self.ghost_prob}")
        _check(self.ghost_loss_db >= 0, f"ghost_loss_db must be >= 0, got {self.ghost_loss_db}")
        mount = np.array([[m.x, m.y, m.yaw] for m in self.mountings], dtype=float)
        object.__setattr__(self, "_mount", mount)

    @property
    def n_cells(self) -> int:
        """Range-Doppler cells per scan (false alarms per scan = ``n_cells * pfa``)."""
        return self.n_range_cells * self.n_doppler_cells

    @property
    def sensor_ids(self) -> tuple[int, ...]:
        return tuple(m.sensor_id for m in self.mountings)


def elevation_eta(r: np.ndarray, height: np.ndarray, params: RadarParams) -> np.ndarray:
    """Lit fraction of a target's height inside the elevation beam at range ``r`` (m)."""
    spread = r * math.tan(math.radians(params.elevation_half_beam_deg))
    lo = np.maximum(0.0, params.sensor_height - spread)
    hi = np.minimum(height, params.sensor_height + spread)
    return np.clip((hi - lo) / height, params.eta_floor, 1.0)


# -- targets and scan requests --------------------------------------------------------------

@dataclass
class Targets:
    """Per-target constants, shape ``(M,)``: radar properties and identity.

    ``rcs_db`` is the target's own log-normal draw; ``range_points`` marks targets whose point
    count falls with range (cars); ``actor`` is the VRU index or -1; ``track_id`` bytes;
    ``mirror`` marks walls that reflect multipath ghosts (None: none).
    """

    rcs_db: np.ndarray
    swerling: np.ndarray
    n_points: np.ndarray
    range_points: np.ndarray
    aspect_db: np.ndarray
    micro_doppler: np.ndarray
    height: np.ndarray
    label: np.ndarray
    actor: np.ndarray
    track_id: np.ndarray
    mirror: np.ndarray | None = None  # bool: a wall that makes multipath ghosts

    def __len__(self) -> int:
        return self.rcs_db.shape[0]


@dataclass
class ScanRequests:
    """``S`` scans to simulate: mounting index, time (s), timestamp (µs), ego rear-axle pose
    ``(ex, ey, eyaw)`` (world), speed ``ev`` (m/s) and yaw rate ``ew`` (rad/s) at that time;
    target boxes ``(cx, cy, h, a, b)`` and velocities ``(vx, vy)`` of shape ``(S, M)``."""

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


_EMPTY_ID = np.array([b""], dtype="S36")


def simulate_scans(params: RadarParams, targets: Targets, req: ScanRequests,
                   rng: np.random.Generator, uuid_start: int = 0,
                   lift: ThresholdLift | None = None) -> tuple[RadarScan, np.ndarray]:
    """Simulate ``S`` scans at once; returns all detections (grouped by scan, in request
    order) and the detection count per scan, shape ``(S,)``. ``lift``: threshold lowering
    inside world discs (SPEC 14.5, :mod:`sim.cfar_lift`); inactive, it draws nothing."""
    lifted = lift is not None and lift.active
    p = params
    n_scans = req.t.shape[0]
    fov = math.radians(p.fov_deg)
    mx, my, myaw = p._mount[req.mount].T
    cps, sps = np.cos(req.eyaw), np.sin(req.eyaw)
    rxw, ryw = cps * mx - sps * my, sps * mx + cps * my
    sx, sy, syaw = req.ex + rxw, req.ey + ryw, req.eyaw + myaw
    svx, svy = req.ev * cps - req.ew * ryw, req.ev * sps + req.ew * rxw
    cx, cy, ch, ca, cb = req.box
    tvx, tvy = req.vel

    # 1. targets in range and field of view -> (scan, target) pairs
    if len(targets):
        dx, dy = cx - sx[:, None], cy - sy[:, None]
        rc = np.hypot(dx, dy)
        half = np.hypot(ca, cb)
        azc = wrap_angle(np.arctan2(dy, dx) - syaw[:, None])
        margin = np.arcsin(np.minimum(1.0, half / np.maximum(rc, 1e-9)))
        seen = (rc - half < p.max_range) & ((np.abs(azc) < fov + margin) | (rc <= half))
        ps, pm = np.nonzero(seen)
    else:
        rc = np.zeros((n_scans, 0))
        ps = pm = np.empty(0, dtype=int)
    mean_n = targets.n_points[pm] if len(targets) else np.empty(0)
    if len(pm):
        car = targets.range_points[pm]
        rp = np.maximum(rc[ps, pm], 1.0)
        mean_n = np.where(car, np.maximum(2.0, mean_n * rp ** (-p.car_points_exp)), mean_n)
    n_pts = 1 + rng.poisson(np.maximum(mean_n - 1.0, 0.0))
    n_cand = n_pts * p.visibility_oversample  # candidates; the first n_pts visible are kept
    qs = np.repeat(ps, n_cand)
    qm = np.repeat(pm, n_cand)

    # scattering centres on the visible outline, in each target's box frame
    bx, by, bh, ba, bb = cx[qs, qm], cy[qs, qm], ch[qs, qm], ca[qs, qm], cb[qs, qm]
    c, s = np.cos(bh), np.sin(bh)
    rx, ry = sx[qs] - bx, sy[qs] - by
    ux, uy = c * rx + s * ry, -s * rx + c * ry  # sensor in the box frame
    # edges: front (+x), rear (-x), left (+y), right (-y)
    nx = np.array([1.0, -1.0, 0.0, 0.0])
    ny = np.array([0.0, 0.0, 1.0, -1.0])
    midx = nx * ba[:, None]
    midy = ny * bb[:, None]
    vx_, vy_ = ux[:, None] - midx, uy[:, None] - midy
    cos_e = (nx * vx_ + ny * vy_) / np.maximum(np.hypot(vx_, vy_), 1e-9)
    elen = np.where(nx != 0, bb[:, None], ba[:, None])
    w = elen * np.maximum(cos_e, 0.0)
    w = np.where(w.sum(axis=1, keepdims=True) > 0, w, 1.0)
    cw = np.cumsum(w, axis=1)
    pick = np.minimum((cw < rng.random(qs.shape[0])[:, None] * cw[:, -1:]).sum(axis=1), 3)
    along = rng.uniform(-1.0, 1.0, qs.shape[0])
    pnx, pny = nx[pick], ny[pick]
    lx = np.where(pnx != 0, pnx * ba, along * ba)
    ly = np.where(pny != 0, pny * bb, along * bb)
    tx, ty = ux - lx, uy - ly
    cos_inc = np.clip((pnx * tx + pny * ty) / np.maximum(np.hypot(tx, ty), 1e-9), 0.0, 1.0)
    px = bx + c * lx - s * ly
    py = by + s * lx + c * ly
    aspect = targets.aspect_db[qm] * (1.0 - cos_inc ** 2) if len(qm) else np.empty(0)

    # ground patches (static, diffuse)
    n_ground = rng.poisson(p.ground_rate, n_scans)
    gs = np.repeat(np.arange(n_scans), n_ground)
    g_r = rng.uniform(p.ground_min_range, p.ground_max_range, gs.shape[0])
    g_az = rng.uniform(-fov, fov, gs.shape[0]) + syaw[gs]
    g_rcs = rng.normal(p.ground_rcs_mean, p.ground_rcs_std, gs.shape[0])

    # candidate points: targets then ground
    pt_s = np.concatenate([qs, gs])
    pt_m = np.concatenate([qm, np.full(gs.shape[0], -1)])
    pt_x = np.concatenate([px, sx[gs] + g_r * np.cos(g_az)])
    pt_y = np.concatenate([py, sy[gs] + g_r * np.sin(g_az)])
    has_t = pt_m >= 0
    mi = np.where(has_t, pt_m, 0)
    if len(targets):
        rcs_db = np.where(has_t, targets.rcs_db[mi], 0.0)
        sw = np.where(has_t, targets.swerling[mi], 1)
        height = np.where(has_t, targets.height[mi], np.inf)
    else:
        rcs_db = np.zeros(pt_s.shape[0])
        sw = np.ones(pt_s.shape[0], dtype=int)
        height = np.full(pt_s.shape[0], np.inf)
    rcs_db[~has_t] = g_rcs
    loss = np.concatenate([aspect, np.zeros(gs.shape[0])])
    vx_t = np.where(has_t, tvx[pt_s, mi] if len(targets) else 0.0, 0.0)
    vy_t = np.where(has_t, tvy[pt_s, mi] if len(targets) else 0.0, 0.0)

    # polar in the sensor frame; keep what the sensor covers
    dx, dy = pt_x - sx[pt_s], pt_y - sy[pt_s]
    r = np.hypot(dx, dy)
    az = wrap_angle(np.arctan2(dy, dx) - syaw[pt_s])
    keep = (r <= p.max_range) & (r >= p.min_range) & (np.abs(az) <= fov)

    # 2. line-of-sight occlusion by the other targets seen in the same scan
    if len(ps) and keep.any():
        counts = np.bincount(ps, minlength=n_scans)
        start = np.concatenate(([0], np.cumsum(counts)[:-1]))
        k = int(counts.max())
        slot = np.arange(ps.shape[0]) - start[ps]
        occ = np.full((n_scans, k), -1)
        occ[ps, slot] = np.arange(ps.shape[0])
        # cheap candidate test first: the point lies in the occluder's angular shadow
        # (corner azimuths about the centre direction) and beyond its nearest corner
        th_c = np.arctan2(cy[ps, pm] - sy[ps], cx[ps, pm] - sx[ps])
        corners = box_corners(cx[ps, pm], cy[ps, pm], ch[ps, pm], ca[ps, pm], cb[ps, pm])
        kx, ky = corners[..., 0] - sx[ps, None], corners[..., 1] - sy[ps, None]
        dth = wrap_angle(np.arctan2(ky, kx) - th_c[:, None])
        lo_p, hi_p = dth.min(axis=1) - 1e-9, dth.max(axis=1) + 1e-9
        # a lower bound of the distance to any point of the box (not the nearest corner:
        # an edge's middle can be nearer than its corners)
        near_p = np.maximum(rc[ps, pm] - np.hypot(ca[ps, pm], cb[ps, pm]), 0.0)
        inside = near_p <= 0.0
        lo_p = np.where(inside, -np.inf, lo_p)
        hi_p = np.where(inside, np.inf, hi_p)
        near_p = np.where(inside, 0.0, near_p)
        idx = np.nonzero(keep)[0]
        slots = occ[pt_s[idx]]  # (P, K) pair index or -1
        valid = slots >= 0
        sc_ = np.where(valid, slots, 0)
        th_p = np.arctan2(pt_y[idx] - sy[pt_s[idx]], pt_x[idx] - sx[pt_s[idx]])
        d = wrap_angle(th_p[:, None] - th_c[sc_])
        cand = (valid & (d >= lo_p[sc_]) & (d <= hi_p[sc_]) & (r[idx, None] > near_p[sc_])
                & (pm[sc_] != pt_m[idx, None]))
        ci, ck = np.nonzero(cand)
        if ci.size:
            pr = sc_[ci, ck]
            box = (cx[ps[pr], pm[pr]], cy[ps[pr], pm[pr]], ch[ps[pr], pm[pr]],
                   ca[ps[pr], pm[pr]], cb[ps[pr], pm[pr]])
            pi = idx[ci]
            hit = segment_hits_box(sx[pt_s[pi]], sy[pt_s[pi]], pt_x[pi], pt_y[pi], box)
            keep[pi[hit]] = False

    # at most n_pts visible scattering centres per (scan, target): the first ones kept
    n_q = qs.shape[0]
    if n_q and p.visibility_oversample > 1:
        kq = keep[:n_q]
        run = np.cumsum(kq)
        first = np.concatenate(([0], np.cumsum(n_cand)[:-1]))
        before = np.where(first > 0, run[np.maximum(first - 1, 0)], 0)
        rank = run - np.repeat(before, n_cand)  # 1-based among the kept of its target
        keep[:n_q] = kq & (rank <= np.repeat(n_pts, n_cand))

    # 3. SNR and 4. detection
    idx = np.nonzero(keep)[0]
    r_k = r[idx]
    eta = np.where(np.isfinite(height[idx]), elevation_eta(r_k, np.where(
        np.isfinite(height[idx]), height[idx], 1.0), p), 1.0)
    snr_db = (p.snr_ref_db + rcs_db[idx] - p.rcs_ref - loss[idx] + 20.0 * np.log10(eta)
              - 40.0 * np.log10(r_k / p.range_ref) - p.interference_db)
    power = draw_received_power(10.0 ** (snr_db / 10.0), sw[idx], rng)
    thresh = -math.log(p.pfa)
    det = power > (lift.thresholds(thresh, pt_x[idx], pt_y[idx]) if lifted else thresh)
    idx, power = idx[det], power[det]

    # true radial velocity of each detection (negative = approaching)
    s_i = pt_s[idx]
    ux_, uy_ = dx[idx] / r[idx], dy[idx] / r[idx]
    vr_true = (vx_t[idx] - svx[s_i]) * ux_ + (vy_t[idx] - svy[s_i]) * uy_
    r_d, az_d = r[idx], az[idx]
    az_res = np.minimum(math.radians(p.az_res_max_deg),
                        math.radians(p.az_res_deg) / np.maximum(np.cos(az_d), 1e-3))

    # 5. masking by a much stronger neighbour in the same resolution cell
    if idx.shape[0] > 1 and p.masking_neighbours > 0:
        order = np.lexsort((r_d, s_i))
        masked = np.zeros(idx.shape[0], dtype=bool)
        ratio = 10.0 ** min(p.masking_db / 10.0, 300.0)
        for sh in range(1, min(p.masking_neighbours, idx.shape[0] - 1) + 1):
            i, j = order[:-sh], order[sh:]
            near = ((s_i[i] == s_i[j]) & (np.abs(r_d[i] - r_d[j]) < p.range_res)
                    & (np.abs(az_d[i] - az_d[j]) < np.maximum(az_res[i], az_res[j]))
                    & (np.abs(vr_true[i] - vr_true[j]) < p.vr_res))
            masked[j[near & (power[i] >= ratio * power[j])]] = True
            masked[i[near & (power[j] >= ratio * power[i])]] = True
        keep_m = ~masked
        idx, power, vr_true = idx[keep_m], power[keep_m], vr_true[keep_m]
        r_d, az_d, az_res, s_i = r_d[keep_m], az_d[keep_m], az_res[keep_m], s_i[keep_m]

    src = pt_m[idx]
    md = targets.micro_doppler[np.maximum(src, 0)] if len(targets) else np.zeros(idx.shape[0])
    # limbs and pedals of a moving VRU only (standing: none) [K]
    moving = np.hypot(vx_t[idx], vy_t[idx]) > 0.2
    md = np.where((src >= 0) & moving, md, 0.0) if p.micro_doppler else np.zeros(idx.shape[0])

    # 5b. multipath ghosts behind walls
    if p.ghost_prob > 0 and targets.mirror is not None and len(ps) and idx.shape[0]:
        wall = targets.mirror[pm]
        if wall.any():
            g = _ghosts(p, rng, ps[wall], pm[wall], req, sx, sy, syaw, svx, svy, s_i,
                        pt_x[idx], pt_y[idx], vx_t[idx], vy_t[idx], power, src, thresh)
            if g is not None:
                g_s, g_r, g_az, g_vr, g_pow = g
                s_i = np.concatenate([s_i, g_s])
                r_d = np.concatenate([r_d, g_r])
                az_d = np.concatenate([az_d, g_az])
                vr_true = np.concatenate([vr_true, g_vr])
                power = np.concatenate([power, g_pow])
                src = np.concatenate([src, np.full(g_s.shape[0], -1)])
                md = np.concatenate([md, np.zeros(g_s.shape[0])])
                az_res = np.minimum(math.radians(p.az_res_max_deg), math.radians(
                    p.az_res_deg) / np.maximum(np.cos(az_d), 1e-3))

    # 7. measurement noise
    n_d = s_i.shape[0]
    z = rng.standard_normal((4, n_d))
    root = np.sqrt(2.0 * power)
    r_m = np.maximum(r_d + z[0] * np.maximum(p.range_noise_floor, p.range_res / root), 0.0)
    az_m = az_d + z[1] * np.maximum(math.radians(p.az_noise_floor_deg), az_res / root)
    vr_m = vr_true + z[2] * np.hypot(p.vr_noise, md)
    # RCS from the absolute received power: interference raises the floor SNR is measured
    # against, not the power a target returns, so it is added back here
    rcs_m = (p.rcs_ref + 10.0 * np.log10(power) - p.snr_ref_db + p.interference_db
             + 40.0 * np.log10(np.maximum(r_m, p.min_range) / p.range_ref)
             + z[3] * p.rcs_noise_db)

    # 6. noise false alarms: uniform in range, azimuth and Doppler, power above threshold
    n_fa = rng.poisson(p.n_cells * p.pfa, n_scans)
    fs = np.repeat(np.arange(n_scans), n_fa)
    nf = fs.shape[0]
    f_r = rng.uniform(p.min_range, p.max_range, nf)
    f_az = rng.uniform(-fov, fov, nf)
    f_vr = rng.uniform(-p.clutter_vr_max, p.clutter_vr_max, nf)
    f_pow = thresh + rng.exponential(1.0, nf)
    if lifted:  # SPEC 14.5: the extra false alarms of the lowered threshold, in the discs
        es, er, eaz, evr, epow = lift.false_alarms(rng, n_scans, p.n_cells, thresh,
                                                   (p.min_range, p.max_range), fov,
                                                   p.clutter_vr_max, sx, sy, syaw)
        fs, f_r, f_az = np.concatenate([fs, es]), np.concatenate([f_r, er]), \
            np.concatenate([f_az, eaz])
        f_vr, f_pow = np.concatenate([f_vr, evr]), np.concatenate([f_pow, epow])
        nf = fs.shape[0]
    f_rcs = (p.rcs_ref + 10.0 * np.log10(f_pow) - p.snr_ref_db + p.interference_db
             + 40.0 * np.log10(f_r / p.range_ref))

    scan = np.concatenate([s_i, fs])
    order = np.argsort(scan, kind="stable")
    scan = scan[order]
    rng_out = np.concatenate([r_m, f_r])[order]
    az_out = np.concatenate([az_m, f_az])[order]
    vr_out = np.concatenate([vr_m, f_vr])[order]
    rcs_out = np.concatenate([rcs_m, f_rcs])[order]
    tgt = np.concatenate([src, np.full(nf, -1)])[order]

    # frames: sensor -> car -> world; Doppler compensation (format notes section 5)
    th = az_out + myaw[scan]
    x_cc = mx[scan] + rng_out * np.cos(th)
    y_cc = my[scan] + rng_out * np.sin(th)
    ev, ew = req.ev[scan], req.ew[scan]
    vr_comp = vr_out + (ev - ew * my[scan]) * np.cos(th) + ew * mx[scan] * np.sin(th)
    c, s = cps[scan], sps[scan]
    x_seq = req.ex[scan] + c * x_cc - s * y_cc
    y_seq = req.ey[scan] + s * x_cc + c * y_cc
    has = tgt >= 0
    if len(targets):
        tc = np.maximum(tgt, 0)
        label = np.where(has, targets.label[tc], 11)
        actor = np.where(has, targets.actor[tc], -1)
        track = np.where(has, targets.track_id[tc], _EMPTY_ID[0])
    else:
        label = np.full(scan.shape[0], 11)
        actor = np.full(scan.shape[0], -1)
        track = np.full(scan.shape[0], b"", dtype="S36")
    sensor_ids = np.array(p.sensor_ids, dtype=np.uint8)
    out = RadarScan(
        timestamp=req.timestamp[scan], sensor_id=sensor_ids[req.mount[scan]],
        range_sc=rng_out, azimuth_sc=az_out, rcs=rcs_out, vr=vr_out, vr_compensated=vr_comp,
        x_cc=x_cc, y_cc=y_cc, x_seq=x_seq, y_seq=y_seq,
        uuid=uuid_start + np.arange(scan.shape[0]), track_id=track, label_id=label,
        actor=actor)
    return out, np.bincount(scan, minlength=n_scans)


def _ghosts(p: RadarParams, rng: np.random.Generator, ws: np.ndarray, wm: np.ndarray,
            req: ScanRequests, sx, sy, syaw, svx, svy, det_s, qx, qy, qvx, qvy, power, src,
            thresh: float):
    """Mirror target detections in the walls seen in the same scan (see ``ghost_prob``).

    Returns ghost (scan, range, azimuth, true radial velocity, power) or None."""
    cx, cy, ch, ca, cb = (b[ws, wm] for b in req.box)
    # (detection, wall) pairs of the same scan, targets only
    pair = (det_s[:, None] == ws[None, :]) & (src[:, None] >= 0)
    di, wi = np.nonzero(pair)
    if not di.size:
        return None
    keep = rng.random(di.size) < p.ghost_prob
    di, wi = di[keep], wi[keep]
    if not di.size:
        return None
    nx, ny = -np.sin(ch[wi]), np.cos(ch[wi])  # wall normal
    ux, uy = np.cos(ch[wi]), np.sin(ch[wi])
    s_ = det_s[di]
    ds = (sx[s_] - cx[wi]) * nx + (sy[s_] - cy[wi]) * ny
    dq = (qx[di] - cx[wi]) * nx + (qy[di] - cy[wi]) * ny
    thick = cb[wi]
    ok = (ds * dq > 0) & (np.abs(ds) > thick) & (np.abs(dq) > thick)
    gx, gy = qx[di] - 2 * dq * nx, qy[di] - 2 * dq * ny
    # the specular point on the wall line must lie on the wall
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ds / (ds + dq)
    mx_, my_ = sx[s_] + t * (gx - sx[s_]), sy[s_] + t * (gy - sy[s_])
    along = (mx_ - cx[wi]) * ux + (my_ - cy[wi]) * uy
    ok &= np.abs(along) <= ca[wi]
    g_pow = power[di] * 10.0 ** (-p.ghost_loss_db / 10.0)
    ok &= g_pow > thresh
    dx, dy = gx - sx[s_], gy - sy[s_]
    r = np.hypot(dx, dy)
    az = wrap_angle(np.arctan2(dy, dx) - syaw[s_])
    ok &= (r <= p.max_range) & (np.abs(az) <= math.radians(p.fov_deg))
    if not ok.any():
        return None
    vn = qvx[di] * nx + qvy[di] * ny  # mirrored velocity
    gvx, gvy = qvx[di] - 2 * vn * nx, qvy[di] - 2 * vn * ny
    vr = ((gvx - svx[s_]) * dx + (gvy - svy[s_]) * dy) / np.maximum(r, 1e-9)
    return s_[ok], r[ok], az[ok], vr[ok], g_pow[ok]
