"""The fused kernels of the tracking planner's cycle against plain numpy references.

``sweep_kernel`` (footprint samples, their corners' bounding box, eligible tracks' TTC with
the lateral gate), the static points' track exclusion, and the grid's fused blind-zone
update and occupied-cell query. The references are written independently with numpy
(``np.interp``, ``sim.geometry.boxes_overlap``, distance matrices, whole-window masks).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents import PathFollower, Route
from agents.aeb import AebParams, footprint_samples, sample_times, sweep_kernel
from agents.grid import GridParams, OccupancyGrid, _freeze_kernel, _outside, _update_kernel
from agents.track_planner import _near_kernel, _static_world_kernel
from sim.geometry import boxes_overlap


def curved_plan(v: float, seed: int):
    rng = np.random.default_rng(seed)
    pts = np.cumsum(np.c_[np.full(6, 6.0), rng.uniform(-2.0, 2.0, 6)], axis=0)
    follower = PathFollower(Route(np.vstack([[0.0, 0.0], pts])), v)

    class Ego:
        x, y, yaw = 0.0, 0.0, 0.0

    Ego.v = v
    return follower.plan(Ego())


def random_tracks(rng, n):
    x, y = rng.uniform(-5, 25, n), rng.uniform(-8, 8, n)
    vx, vy = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
    heading = rng.uniform(-math.pi, math.pi, n)
    hl, hw = rng.uniform(0.25, 2.0, n), rng.uniform(0.25, 1.0, n)
    off_x, off_y = rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n)
    confirmed = rng.random(n) < 0.8
    age = rng.integers(1, 8, n)
    a = rng.normal(0, 1, (n, 4, 4))
    cov = np.einsum("nij,nkj->nik", a, a) * rng.uniform(0.01, 2.0, (n, 1, 1))
    return x, y, off_x, off_y, vx, vy, heading, hl, hw, confirmed, age, cov


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 12), st.floats(1.0, 8.0),
       st.floats(-math.pi, math.pi), st.sampled_from([0.0, 2.71, 50.0]))
def test_sweep_kernel_matches_a_numpy_reference(seed, n, v, yaw, gate):
    rng = np.random.default_rng(seed)
    plan = curved_plan(v, seed)
    p = AebParams(lateral_gate=gate)
    g = p.geometry
    px, py = rng.uniform(-3, 3, 2)
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, off_x, off_y, vx, vy, heading, hl, hw, confirmed, age, cov = random_tracks(rng, n)
    t, tk = sample_times(len(plan), plan.dt, p.sample_dt)
    eligible = confirmed & (age >= p.min_age)
    box, ttc, first, best = sweep_kernel(
        t, tk, plan.states, px, py, yaw, c, s, g.centre_offset, g.length / 2 + p.track_margin,
        g.width / 2 + p.track_margin, g.d_front, g.d_rear, g.width / 2, x, y, off_x, off_y,
        vx, vy, heading, hl, hw, eligible, cov if gate > 0 else np.empty((0, 4, 4)),
        p.lateral_gate)
    # the samples it sweeps
    _, ex, ey, eyaw = footprint_samples(plan, (px, py, yaw), p.sample_dt)

    # samples (footprint_samples, the same compiled interpolation as the sweep's): linear
    # interpolation of the states (from the origin at t = 0), into the world
    times = plan.dt * np.arange(len(plan) + 1)
    np.testing.assert_allclose(t, np.arange(len(t)) * p.sample_dt, rtol=0, atol=1e-12)
    assert t[-1] <= times[-1] + 1e-9 < t[-1] + p.sample_dt
    lx = np.interp(t, times, np.r_[0.0, plan.x])
    ly = np.interp(t, times, np.r_[0.0, plan.y])
    np.testing.assert_allclose(ex, px + c * lx - s * ly, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ey, py + s * lx + c * ly, rtol=0, atol=1e-9)
    np.testing.assert_allclose(eyaw, yaw + np.interp(t, times, np.r_[0.0, plan.yaw]),
                               rtol=0, atol=1e-12)

    # bounding box of the unmargined footprint's corners
    lxs = np.array([g.d_front, g.d_front, -g.d_rear, -g.d_rear])
    lys = np.array([g.width / 2, -g.width / 2, -g.width / 2, g.width / 2])
    cx = ex[:, None] + np.cos(eyaw)[:, None] * lxs - np.sin(eyaw)[:, None] * lys
    cy = ey[:, None] + np.sin(eyaw)[:, None] * lxs + np.cos(eyaw)[:, None] * lys
    np.testing.assert_allclose(box, (cx.min(), cx.max(), cy.min(), cy.max()), rtol=0,
                               atol=1e-9)

    # TTC: eligible tracks only, the sideways velocity dropped where it is implausible
    nx, ny = -s, c
    v_lat = nx * vx + ny * vy
    var = nx * nx * cov[:, 2, 2] + 2 * nx * ny * cov[:, 2, 3] + ny * ny * cov[:, 3, 3]
    drop = np.where(v_lat ** 2 < gate * var, v_lat, 0.0) if gate > 0 else np.zeros(n)
    pvx, pvy = vx - nx * drop, vy - ny * drop
    ego = (ex + g.centre_offset * np.cos(eyaw), ey + g.centre_offset * np.sin(eyaw), eyaw,
           g.length / 2 + p.track_margin, g.width / 2 + p.track_margin)
    assert ttc.shape == (n,)
    for j in range(n):
        if not eligible[j]:
            assert ttc[j] == math.inf
            continue
        trk = (x[j] + off_x[j] + pvx[j] * t, y[j] + off_y[j] + pvy[j] * t,
               np.full(t.shape, heading[j]), hl[j], hw[j])
        hit = boxes_overlap(ego, trk)
        expected = t[np.argmax(hit)] if hit.any() else math.inf
        assert ttc[j] == expected
    # the first track of the smallest finite TTC (np.argmin's tie rule)
    if np.isfinite(ttc).any():
        assert first == int(np.argmin(ttc)) and best == ttc.min()
    else:
        assert (first, best) == (-1, math.inf)


def test_sweep_kernel_predicts_a_walker_into_the_path_only_with_its_plausible_velocity():
    # by hand: ego at 5 m/s along +x; a confirmed track 3 m left of the axis at x = 12 with a
    # sideways velocity of -1.5 m/s. With a small variance it is predicted into the path;
    # with a variance so large that 1.5^2 < 2.71 var, only its (zero) along-heading
    # velocity is predicted and it stays beside the lane.
    straight = PathFollower(Route.straight((0.0, 0.0), 0.0, 200.0), 5.0)

    class Ego:
        x, y, yaw, v = 0.0, 0.0, 0.0, 5.0

    plan = straight.plan(Ego())
    p = AebParams()
    g = p.geometry
    t, tk = sample_times(len(plan), plan.dt, p.sample_dt)
    a = np.array
    out = []
    for var in (0.05, 2.0):
        cov = np.zeros((1, 4, 4))
        cov[0, 2, 2] = cov[0, 3, 3] = var
        _, ttc, _, _ = sweep_kernel(
            t, tk, plan.states, 0.0, 0.0, 0.0, 1.0, 0.0, g.centre_offset,
            g.length / 2 + p.track_margin, g.width / 2 + p.track_margin, g.d_front, g.d_rear,
            g.width / 2, a([12.0]), a([3.0]), a([0.0]), a([0.0]), a([0.0]), a([-1.5]),
            a([-math.pi / 2]), a([0.3]), a([0.3]), a([True]), cov, p.lateral_gate)
        out.append(ttc[0])
    # it reaches y = 1.25 + 0.3 (margin + its half size) at t = (3 - 1.55) / 1.5 = 0.97 s,
    # when the ego's front (4.1 + 5 t = 8.9) is short of x = 11.7: the front gets there at
    # t = 1.52 s
    assert abs(out[0] - 1.52) <= p.sample_dt
    assert out[1] == math.inf


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 40), st.integers(0, 10))
def test_static_exclusion_matches_a_distance_matrix(seed, m, n):
    rng = np.random.default_rng(seed)
    sx, sy = rng.uniform(-5, 20, m), rng.uniform(-6, 6, m)
    ex, ey, yaw = *rng.uniform(-3, 3, 2), rng.uniform(-math.pi, math.pi)
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, _, _, vx, vy, _, _, _, confirmed, age, _ = random_tracks(rng, n)
    x = x * 0.5  # bring tracks among the points
    wx, wy = ex + c * sx - s * sy, ey + s * sx + c * sy
    eligible = confirmed & (age >= 3)
    moving = eligible & (np.hypot(vx, vy) >= 0.5)
    d2 = (wx[:, None] - x[None, :]) ** 2 + (wy[:, None] - y[None, :]) ** 2
    near = (d2 <= 1.5 ** 2)[:, moving].any(axis=1)
    np.testing.assert_array_equal(_near_kernel(wx, wy, x, y, vx, vy, eligible, 0.5, 1.5 ** 2),
                                  near)
    fx, fy, far = _static_world_kernel(sx, sy, ex, ey, c, s, x, y, vx, vy, eligible, 0.5,
                                       1.5 ** 2)
    np.testing.assert_array_equal(far, ~near)
    np.testing.assert_array_equal(fx, wx[~near])
    np.testing.assert_array_equal(fy, wy[~near])


def _grid_after(seed: int, fused: bool, cycles: int = 12) -> OccupancyGrid:
    """A grid fed random static points along a drive, with the blind zone, by the fused
    kernel or by its three parts."""
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid(GridParams())
    p = grid.params
    for k in range(cycles):
        ego = (0.8 * k, 0.1 * k, 0.05 * k)
        x = ego[0] + rng.uniform(-4, 12, 60)
        y = ego[1] + rng.choice([-2.0, 0.0, 2.0], 60) + rng.normal(0, 0.3, 60)
        fp = (*ego, -1.0, 3.8, -0.95, 0.95)
        if fused:
            grid.update(x, y, ego[:2], None, fp)
            continue
        grid._recentre(*ego[:2])
        grid.cycle += 1
        r = p.blind_range
        zone = (ego[0], ego[1], math.cos(ego[2]), math.sin(ego[2]), fp[3] - r, fp[4] + r,
                fp[5] - r, fp[6] + r)
        out = _outside(x, y, *zone)
        x, y = x[out], y[out]
        _freeze_kernel(grid._l, grid._last, grid._occ, p.cell, grid._i0, grid._j0,
                       grid.cycle, p.miss, p.floor, p.release, *zone)
        _update_kernel(grid._l, grid._last, grid._occ, x, y, p.cell, grid._i0, grid._j0,
                       grid.cycle, p.hit, p.miss, p.floor, p.clamp, p.occupied, p.release)
    return grid


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_fused_blind_zone_update_is_its_three_parts(seed):
    a, b = _grid_after(seed, True), _grid_after(seed, False)
    np.testing.assert_array_equal(a._l, b._l)
    np.testing.assert_array_equal(a._last, b._last)
    np.testing.assert_array_equal(a._occ, b._occ)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(-5, 10), st.floats(0.1, 15), st.floats(-4, 4),
       st.floats(0.1, 6))
def test_occupied_cells_match_a_whole_window_mask(seed, x0, w, y0, h):
    grid = _grid_after(seed, True)
    p = grid.params
    x1, y1 = x0 + w, y0 + h
    cx, cy, ij = grid.occupied_cells(x0, x1, y0, y1)
    # numpy reference over the whole window: occupied, still >= release now, and in the
    # rows floor(x0 / cell)..ceil(x1 / cell) and columns likewise
    now = np.maximum(grid._l - p.miss * (grid.cycle - grid._last), p.floor)
    occ = grid._occ & (now >= p.release)
    i = np.arange(grid.n)[:, None] + grid._i0
    j = np.arange(grid.n)[None, :] + grid._j0
    box = (i >= math.floor(x0 / p.cell)) & (i <= math.ceil(x1 / p.cell)) & \
        (j >= math.floor(y0 / p.cell)) & (j <= math.ceil(y1 / p.cell))
    ii, jj = np.nonzero(occ & box)
    expected = np.c_[ii + grid._i0, jj + grid._j0]
    np.testing.assert_array_equal(ij, expected.reshape(-1, 2))
    np.testing.assert_allclose(cx, (expected[:, 0] + 0.5) * p.cell, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cy, (expected[:, 1] + 0.5) * p.cell, rtol=0, atol=1e-12)
