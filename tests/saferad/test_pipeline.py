"""The per-cycle pipeline: filter bounds, region life, ego-motion compensation, SPEC 9 order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saferad import Path, Pipeline, PointCloud, SaferadParams
from saferad.frames import world_to_vehicle

MOVING = Path.constant_motion(20 / 3.6, 0.0)
STANDING = Path.constant_motion(0.0, 0.0)  # no point is critical under a standing plan
ORIGIN = (0.0, 0.0, 0.0)


def cloud(x, y, vr=None, vr_comp=None, rcs=None):
    n = len(x)
    return PointCloud(x, y, vr if vr is not None else [-2.0] * n,
                      vr_comp if vr_comp is not None else [1.0] * n,
                      rcs if rcs is not None else [0.0] * n)


def test_filter_bounds_are_inclusive():
    pipe = Pipeline(SaferadParams(rcs_thresh=-10.0), treatment="none")
    x = [20.0, 20.001, -20.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    y = [0.0, 0.0, 10.0, 10.001, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    vr_comp = [1, 1, 1, 1, 0.5, -0.5, 0.499, 1, 1, 1, 1]
    vr = [0, 0, 0, 0, 0, 0, 0, 20.0, -20.001, 0, 0]
    rcs = [0, 0, 0, 0, 0, 0, 0, 0, 0, -10.0, -10.001]
    r = pipe.step(cloud(x, y, vr, vr_comp, rcs), ORIGIN, STANDING)
    assert list(r.kept) == [True, False, True, False, True, True, False, True, False, True, False]


def test_region_born_at_t_lives_five_cycles_with_growing_radius():
    params = SaferadParams()
    pipe = Pipeline(params)
    r0 = pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)
    assert r0.critical[0] and r0.n_active_regions == 0  # created at t=0, not used at t=0
    for age, radius in enumerate(params.region_radii, start=1):
        # weak points (rcs -30) just inside the radius and just beyond it
        probe = cloud([8.0 + radius - 1e-9, 8.0 + radius + 1e-6, 8.0], [0.0, 0.0, -radius - 1e-6],
                      rcs=[-30.0] * 3)
        r = pipe.step(probe, ORIGIN, STANDING)
        assert r.cycle == age and r.n_active_regions == 1
        assert list(r.in_region) == [True, False, False]
        assert list(r.kept) == [True, False, False]  # RCS lifted inside the region only
        assert r.region_radius == pytest.approx([radius])
    r6 = pipe.step(cloud([8.0], [0.0], rcs=[-30.0]), ORIGIN, STANDING)
    assert r6.n_active_regions == 0 and not r6.in_region[0] and not r6.kept[0]


def test_region_radius_is_inclusive():
    # radii exactly representable in binary, so the probe sits exactly on the circle
    pipe = Pipeline(SaferadParams(region_radii=(0.5, 0.75)))
    pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)
    assert pipe.step(cloud([8.5], [0.0], rcs=[-30.0]), ORIGIN, STANDING).in_region[0]
    assert pipe.step(cloud([8.0], [-0.75], rcs=[-30.0]), ORIGIN, STANDING).in_region[0]
    assert pipe.step(cloud([8.0], [0.0], rcs=[-30.0]), ORIGIN, STANDING).n_active_regions == 0


def test_static_world_point_stays_covered_while_ego_moves_and_turns():
    pipe = Pipeline()
    pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)  # region at world (8, 0)
    pose = (2.0, 1.0, 0.3)
    # world (8, 0) seen from pose (2, 1, 0.3): rotate (6, -1) by -0.3 rad
    c, s = math.cos(0.3), math.sin(0.3)
    vx, vy = c * 6 + s * -1, -s * 6 + c * -1
    assert (vx, vy) == pytest.approx((5.4365, -2.7285), abs=1e-4)
    r = pipe.step(cloud([vx + 0.1, 8.0], [vy, 0.0], rcs=[-30.0, -30.0]), pose, STANDING)
    assert list(r.in_region) == [True, False]  # the uncompensated VF position is not covered
    assert list(r.kept) == [True, False]
    assert (r.region_x[0], r.region_y[0]) == pytest.approx((vx, vy))


def test_only_the_rcs_criterion_is_lifted_by_default():
    pipe = Pipeline()
    pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)
    # in the region: weak and moving (kept), weak and static (dropped), implausible doppler
    r = pipe.step(cloud([8.0, 8.05, 7.95], [0.0, 0.05, 0.0], vr=[-2.0, -2.0, 25.0],
                        vr_comp=[1.0, 0.1, 1.0], rcs=[-30.0, -30.0, -30.0]), ORIGIN, STANDING)
    assert list(r.in_region) == [True, True, True]
    assert list(r.kept) == [True, False, False]


def test_lifting_the_static_criterion_too_is_a_parameter():
    pipe = Pipeline(SaferadParams(region_lifts={"rcs", "static"}))
    pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)
    r = pipe.step(cloud([8.05], [0.05], vr_comp=[0.1], rcs=[-30.0]), ORIGIN, STANDING)
    assert r.kept[0]


def test_no_treatment_has_no_regions():
    pipe = Pipeline(treatment="none")
    pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)
    r = pipe.step(cloud([8.0], [0.0], rcs=[-30.0]), ORIGIN, STANDING)
    assert r.n_active_regions == 0 and not r.kept[0]


def test_reset_forgets_regions():
    pipe = Pipeline()
    pipe.step(cloud([8.0], [0.0], rcs=[5.0]), ORIGIN, MOVING)
    pipe.reset()
    r = pipe.step(cloud([8.0], [0.0], rcs=[-30.0]), ORIGIN, STANDING)
    assert r.cycle == 0 and r.n_active_regions == 0 and not r.kept[0]


def test_regions_rescue_a_weak_pedestrian_into_a_cluster():
    # 4 returns of a pedestrian 8 m ahead; only one is above -10 dBsm
    xs, ys = [8.0, 8.3, 8.1, 8.4], [0.2, 0.1, -0.2, 0.3]
    weak = cloud(xs, ys, rcs=[-5.0, -14.0, -16.0, -12.0])
    conventional, saferad = Pipeline(treatment="none"), Pipeline()
    for pipe in (conventional, saferad):
        first = pipe.step(weak, ORIGIN, MOVING)
        assert list(first.kept) == [True, False, False, False]
        assert first.critical.all() and len(first.clusters) == 0
    # next cycle, same world positions (ego standing still here)
    assert len(conventional.step(weak, ORIGIN, MOVING).clusters) == 0
    r = saferad.step(weak, ORIGIN, MOVING)
    assert r.kept.all() and list(r.labels) == [0, 0, 0, 0]
    assert r.clusters.size[0] == 4
    assert r.clusters.centroid_x[0] == pytest.approx(np.mean(xs))
    assert r.clusters.max_crit[0] == pytest.approx(r.crit.max())


def test_velocity_metric_uses_compensated_doppler_and_needs_no_path():
    pipe = Pipeline(metric="velocity")
    r = pipe.step(cloud([30.0, 5.0], [9.0, 0.0], vr_comp=[1.5, 0.0]), ORIGIN, None)
    assert r.crit == pytest.approx([1.0, 0.0]) and list(r.critical) == [True, False]
    assert r.criticality is None


def test_empty_cloud_passes_through():
    pipe = Pipeline()
    r = pipe.step(PointCloud.empty(), ORIGIN, MOVING)
    assert r.crit.shape == (0,) and len(r.clusters) == 0


def test_bad_arguments():
    with pytest.raises(ValueError, match="treatment must be one of"):
        Pipeline(treatment="priori")
    with pytest.raises(ValueError, match="metric must be one of"):
        Pipeline(metric="ttc")
    with pytest.raises(TypeError, match="SaferadParams"):
        Pipeline(params={"rcs_thresh": -10})
    pipe = Pipeline()
    c = cloud([1.0], [0.0])
    with pytest.raises(TypeError, match="PointCloud"):
        pipe.step({"x": [1.0]}, ORIGIN, MOVING)
    with pytest.raises(ValueError, match="ego_pose must be"):
        pipe.step(c, (0.0, 0.0), MOVING)
    with pytest.raises(ValueError, match="ego_pose yaw must be finite"):
        pipe.step(c, (0.0, 0.0, float("nan")), MOVING)
    with pytest.raises(ValueError, match="needs a planned path"):
        pipe.step(c, ORIGIN, None)
    with pytest.raises(TypeError, match="saferad.Path"):
        pipe.step(c, ORIGIN, np.zeros((15, 6)))


def test_world_to_vehicle_inverts_vehicle_to_world():
    from saferad.frames import vehicle_to_world
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=10), rng.normal(size=10)
    pose = (3.0, -2.0, 2.5)
    bx, by = world_to_vehicle(*vehicle_to_world(x, y, pose), pose)
    assert bx == pytest.approx(x) and by == pytest.approx(y)


def _reference_cycle(cloud, pose, path, params, centres, t):
    """SPEC 9 written plainly: numpy criticality, numpy regions, masks, sklearn DBSCAN."""
    from sklearn.cluster import DBSCAN

    from saferad.criticality import point_criticality
    from saferad.filters import criteria_masks
    from saferad.frames import vehicle_to_world

    crit = point_criticality(cloud.x, cloud.y, path, params, backend="numpy").total
    critical = crit >= params.crit_thresh
    wx, wy = vehicle_to_world(cloud.x, cloud.y, pose)
    in_region = np.zeros(len(cloud), dtype=bool)
    for cx, cy, born in centres:
        age = t - born
        if 1 <= age <= params.region_lifetime:
            r = params.region_radii[age - 1]
            in_region |= (wx - cx) ** 2 + (wy - cy) ** 2 <= r * r
    masks = criteria_masks(cloud, params)
    kept = np.ones(len(cloud), dtype=bool)
    for name, m in masks.items():
        kept &= m | (in_region if name in params.region_lifts else False)
    labels = np.full(len(cloud), -1)
    if kept.any():
        labels[kept] = DBSCAN(eps=params.eps, min_samples=params.min_pts, algorithm="kd_tree").fit(
            cloud.xy[kept]).labels_
    centres += [(a, b, t) for a, b in zip(wx[critical], wy[critical], strict=True)]
    return crit, critical, in_region, kept, labels


@pytest.mark.parametrize("treatment_lifts", [("rcs",), ("rcs", "static", "box")])
def test_pipeline_equals_a_plain_reference_over_a_moving_turning_sequence(treatment_lifts):
    from saferad.synthetic import random_frame

    params = SaferadParams(region_lifts=set(treatment_lifts), rcs_thresh=-5.0)
    rng = np.random.default_rng(7)
    pipe, centres = Pipeline(params), []
    for t in range(25):
        pose = (0.3 * t, 0.05 * t, 0.02 * t)
        path = Path.constant_motion(4.0 + 0.1 * t, 0.1 - 0.01 * t)
        cloud_t = random_frame(150, rng)
        r = pipe.step(cloud_t, pose, path)
        crit, critical, in_region, kept, labels = _reference_cycle(
            cloud_t, pose, path, params, centres, t)
        np.testing.assert_allclose(r.crit, crit, atol=1e-12)
        np.testing.assert_array_equal(r.critical, critical)
        np.testing.assert_array_equal(r.in_region, in_region)
        np.testing.assert_array_equal(r.kept, kept)
        np.testing.assert_array_equal(r.labels, labels)
    assert r.n_active_regions > 0  # regions were exercised


def test_packed_cycle_returns_exactly_the_kernels_arrays():
    """Pipeline.step's packed kernel returns what cycle_kernel and static_kernel compute,
    field by field and bit for bit, over cycles with regions, priors and a store (14.1,
    14.3) in play: the packing is a copy, nothing else."""
    from saferad.frames import as_pose
    from saferad.pipeline import cycle_kernel, static_kernel
    from saferad.synthetic import random_frame

    params = SaferadParams(accumulate=3, a_priori=2, min_pts_critical=2)
    prior = np.array([[8.0, 1.0, 1.5], [14.0, 2.0, 2.0]])
    rng = np.random.default_rng(4)
    for metric in ("drive_tube", "velocity"):
        pipe = Pipeline(params, metric=metric)
        store = tuple(np.empty(0, dtype=d) for d in (float, float, float, float, np.int64,
                                                     np.bool_, np.bool_))
        pose = (0.0, 0.0, 0.1)
        for t in range(8):
            c = random_frame(150, rng)
            path = Path.constant_motion(4.0, 0.1)
            cx, cy, birth = (a.copy() for a in pipe._regions.state)
            px, py, yaw = as_pose(pose)
            want = cycle_kernel(c.x, c.y, c.vr, c.vr_comp, c.rcs, path.states, path.reversing,
                                metric == "drive_tube", True, px, py, yaw, cx, cy, birth,
                                pipe._regions.radii, prior, t, pipe._crit_cfg,
                                pipe._filter_cfg, pipe._base_cfg, params.eps, params.min_pts,
                                pipe._ext, store, pipe.v_static)
            (crit_parts, critical, in_region, kept, labels, summaries, region_x, region_y,
             region_r, new_state, store, ex_x, ex_y, ex_labels, n_acc) = want
            r = pipe.step(c, pose, path, prior_regions=prior)
            same = np.testing.assert_array_equal
            same(r.crit, crit_parts[0])
            if metric == "drive_tube":
                for got, exp in zip(vars(r.criticality).values(), crit_parts, strict=True):
                    same(got, exp)
            else:
                assert r.criticality is None
            for got, exp in ((r.critical, critical), (r.in_region, in_region),
                             (r.kept, kept), (r.labels, labels), (r.region_x, region_x),
                             (r.region_y, region_y), (r.region_radius, region_r),
                             (r.extra_x, ex_x), (r.extra_y, ex_y),
                             (r.extra_labels, ex_labels)):
                same(got, exp)
                assert got.dtype == exp.dtype
            for got, exp in zip(vars(r.clusters).values(), summaries, strict=True):
                same(got, exp)
                assert got.dtype == exp.dtype
            same(r.static_points, static_kernel(c.x, c.y, c.vr, c.vr_comp, c.rcs, in_region,
                                                pipe._filter_cfg, pipe.v_static))
            assert r.n_active_regions == region_r.shape[0] and r.n_accumulated == n_acc
            for got, exp in zip(pipe._regions.state, new_state, strict=True):
                same(got, exp)
            sf, si, sb = pipe._store
            for got, exp in zip((*sf, si, *sb), store, strict=True):
                same(got, exp)
            assert store[4].shape[0] > 0
            pose = (pose[0] + 0.3, pose[1] + 0.01 * t, pose[2] + 0.007)
