"""CycleResult.static_points (the static world model's input) and ClusterSummaries.n_moving:
the static criterion of SPEC 6 applied alike to every cascade."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from saferad import Path, Pipeline, PointCloud, SaferadParams
from saferad.filters import criteria_masks

MOVING = Path.constant_motion(20 / 3.6, 0.0)
#: per point: (x, vr_comp, vr, rcs)
ROWS = [
    (5.0, 0.0, 0.0, 0.0),     # in box, static, passes doppler and RCS
    (5.0, 0.499, 0.0, 0.0),   # just below static_vr_min 0.5
    (5.0, 0.5, 0.0, 0.0),     # passes static: moving
    (25.0, 0.0, 0.0, 0.0),    # out of the box
    (5.0, 0.0, 25.0, 0.0),    # fails doppler
    (5.0, 0.0, 0.0, -20.0),   # below the RCS threshold -10 (no region)
    (5.0, -0.7, 0.0, 0.0),    # approaching: |vr_comp| counts
]


def _cloud(rows):
    x, vr_comp, vr, rcs = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
    return PointCloud(x, np.zeros(len(x)), vr, vr_comp, rcs)


def test_static_points_of_a_cascade_are_what_its_static_criterion_alone_removed():
    pipe = Pipeline(SaferadParams(rcs_thresh=-10.0), treatment="none")
    assert pipe.v_static == 0.5  # its own static criterion
    r = pipe.step(_cloud(ROWS), (0.0, 0.0, 0.0), MOVING)
    np.testing.assert_array_equal(r.static_points, [True, True, False, False, False, False,
                                                    False])
    assert not (r.static_points & r.kept).any()


def test_a_cascade_without_static_criterion_hands_its_doppler_static_points_on():
    # the `none` stack: only the box, SPEC 6's v_static for the static world model; the
    # static points are kept (clustered) too
    only_box = SaferadParams(static_vr_min=0.0, doppler_vr_max=1e300, rcs_thresh=-1e300)
    pipe = Pipeline(only_box, treatment="none", v_static=0.5)
    r = pipe.step(_cloud(ROWS), (0.0, 0.0, 0.0), MOVING)
    np.testing.assert_array_equal(r.static_points, [True, True, False, False, True, True,
                                                    False])
    np.testing.assert_array_equal(r.kept, [True, True, True, False, True, True, True])


def test_v_static_is_validated():
    with pytest.raises(ValueError, match="v_static"):
        Pipeline(v_static=-0.1)
    with pytest.raises(TypeError, match="v_static"):
        Pipeline(v_static="0.5")


def test_region_lifts_decide_what_reaches_the_static_path():
    # a weak static point inside a region: RCS lifted (default) -> removed as static, a
    # static point; static lifted too -> kept for DBSCAN, and still a static point (its
    # cluster has no moving point, so only the grid can stop for it); outside a region
    # and below the threshold -> neither
    first = PointCloud([8.0], [0.0], [-5.5], [1.0], [0.0])  # critical, moving: births a region
    weak = PointCloud([8.0, 8.0], [0.0, 9.0], [0.0, 0.0], [0.0, 0.0], [-20.0, -20.0])
    for lifts, kept in (({"rcs"}, False), ({"rcs", "static"}, True)):
        pipe = Pipeline(SaferadParams(region_lifts=frozenset(lifts)), treatment="posteriori")
        pipe.step(first, (0.0, 0.0, 0.0), MOVING)
        r = pipe.step(weak, (0.0, 0.0, 0.0), MOVING)
        assert r.in_region.tolist() == [True, False]
        assert r.static_points.tolist() == [True, False]
        assert r.kept.tolist() == [kept, False]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), lifts=st.sampled_from([{"rcs"}, {"rcs", "static"}]),
       v=st.sampled_from([0.0, 0.3, 0.5]))
def test_static_points_and_moving_counts_match_a_numpy_reference(seed, lifts, v):
    rng = np.random.default_rng(seed)
    n = 60
    cloud = PointCloud(rng.uniform(-5, 25, n), rng.uniform(-3, 3, n), rng.normal(0, 3, n),
                       rng.choice([0.0, 0.2, 0.49, 0.5, 0.8, -0.6, 2.0], n),
                       rng.uniform(-25, 5, n))
    params = SaferadParams(region_lifts=frozenset(lifts), static_vr_min=v)
    pipe = Pipeline(params, treatment="posteriori")
    for _ in range(3):  # regions from earlier cycles
        r = pipe.step(cloud, (0.0, 0.0, 0.0), MOVING)
    # reference: the criteria as SPEC 6 writes them (saferad.filters.criteria_masks)
    m = criteria_masks(cloud, params)
    reg = r.in_region
    others = m["box"] & m["doppler"] & (m["rcs"] | (reg & ("rcs" in lifts)))
    exempt = reg & ("static" in lifts)
    want = others & (np.abs(cloud.vr_comp) < v)
    np.testing.assert_array_equal(r.static_points, want)
    # removed as static, or kept by a region lift of the static criterion
    np.testing.assert_array_equal(r.static_points & ~exempt, others & ~r.kept)
    np.testing.assert_array_equal(r.static_points & exempt, want & exempt & r.kept)
    # every cluster counts its points with |vr_comp| >= v as moving
    lab = r.labels
    for k in range(len(r.clusters)):
        members = lab == k
        assert r.clusters.size[k] == members.sum()
        assert r.clusters.n_moving[k] == (np.abs(cloud.vr_comp[members]) >= v).sum()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 80), eps=st.sampled_from([0.5, 1.0]))
def test_moving_parts_are_the_connected_moving_points_of_each_cluster(seed, n, eps):
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    from saferad.clustering import moving_parts_kernel

    rng = np.random.default_rng(seed)
    x, y = rng.uniform(0, 8, n), rng.uniform(-3, 3, n)
    labels = rng.integers(-1, 4, n)
    vr_comp = rng.choice([0.0, 0.3, 0.5, -0.9, 2.0], n)
    parts = moving_parts_kernel(labels, x, y, vr_comp, 0.5, eps)
    # reference: graph of moving clustered points, edges within eps in the same cluster
    idx = np.flatnonzero((labels >= 0) & (np.abs(vr_comp) >= 0.5))
    d2 = (x[idx, None] - x[None, idx]) ** 2 + (y[idx, None] - y[None, idx]) ** 2
    adj = (d2 <= eps * eps) & (labels[idx, None] == labels[None, idx])
    k, comp = connected_components(csr_matrix(adj), directed=False) if idx.size else (0, [])
    assert parts.shape == (k, 8)
    want = []
    for c in range(k):
        members = idx[np.asarray(comp) == c]
        want.append((members.min(), labels[members[0]], members.size, x[members].mean(),
                     y[members].mean(), x[members].min(), x[members].max(),
                     y[members].min(), y[members].max()))
    want.sort()  # in the order of each part's first point
    for row, w in zip(parts, want, strict=True):
        assert row[0] == w[1] and row[1] == w[2]
        np.testing.assert_allclose(row[2:], w[3:], rtol=0, atol=1e-12)


def test_moving_parts_split_a_merged_cluster_and_keep_a_moving_one_whole():
    from saferad import ClusterSummaries

    # cluster 0: a static car (4 points) bridging two moving points 3 m apart; cluster 1:
    # all moving, one part equal to the cluster
    x = np.array([0.0, 1.0, 2.0, 3.0, 0.0, 3.0, 10.0, 10.5])
    y = np.zeros(8)
    vr = np.array([0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 2.0, 2.0])
    lab = np.array([0, 0, 0, 0, 0, 0, 1, 1])
    from saferad.clustering import moving_parts_kernel, summaries_kernel

    c = ClusterSummaries(*summaries_kernel(lab, x, y, np.zeros(8), vr, 0.5),
                         moving_parts_kernel(lab, x, y, vr, 0.5, 1.0))
    np.testing.assert_array_equal(c.n_moving, [2, 2])
    parts = c.moving_parts()
    np.testing.assert_array_equal(parts.centroid_x, [0.0, 3.0, 10.25])
    np.testing.assert_array_equal(parts.size, [6, 6, 2])  # the cluster's size and share
    np.testing.assert_array_equal(parts.n_moving, [2, 2, 2])
    np.testing.assert_array_equal(parts.x_max - parts.x_min, [0.0, 0.0, 0.5])
    # every point moving: the clusters are their own parts
    allm = ClusterSummaries(*summaries_kernel(lab[6:] - 1, x[6:], y[6:], np.zeros(2),
                                              vr[6:], 0.5))
    assert allm.moving_parts() is allm
