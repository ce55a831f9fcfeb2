"""Grid DBSCAN against scikit-learn's DBSCAN as the independent oracle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.cluster import DBSCAN

from saferad import dbscan
from saferad.clustering import counting_sort, finite_span, summarize_clusters


def sk_labels(x, y, eps, min_pts):
    if len(x) == 0:
        return np.empty(0, dtype=int), np.zeros(0, dtype=bool)
    model = DBSCAN(eps=eps, min_samples=min_pts, algorithm="kd_tree").fit(np.column_stack((x, y)))
    core = np.zeros(len(x), dtype=bool)
    core[model.core_sample_indices_] = True
    return model.labels_, core


def assert_same_clustering(x, y, eps, min_pts):
    """Equal up to renumbering; a border point may join any cluster of a core neighbour."""
    ours = dbscan(x, y, eps, min_pts)
    ref, core = sk_labels(x, y, eps, min_pts)
    assert ours.shape == ref.shape
    np.testing.assert_array_equal(ours == -1, ref == -1)
    # core points: the two partitions are the same (a bijection between labels)
    pairs = {(a, b) for a, b in zip(ours[core], ref[core], strict=True)}
    assert len({a for a, _ in pairs}) == len(pairs) == len({b for _, b in pairs})
    mapping = dict(pairs)
    for i in np.flatnonzero(~core & (ref >= 0)):
        d2 = (x - x[i]) ** 2 + (y - y[i]) ** 2
        neighbour_clusters = set(ours[core & (d2 <= eps * eps)])
        assert ours[i] in neighbour_clusters
        if mapping.get(ours[i]) != ref[i]:  # a tie: sklearn chose another core neighbour
            assert ref[i] in {mapping[c] for c in neighbour_clusters}
    return ours, ref


def radar_like_cloud(rng, n):
    n_obj = int(0.3 * n)
    centres = rng.uniform(-15, 15, size=(max(1, n_obj // 8), 2))
    obj = centres[rng.integers(0, len(centres), n_obj)] + rng.normal(0, 0.4, (n_obj, 2))
    rest = rng.uniform(-20, 20, size=(n - n_obj, 2))
    pts = np.vstack((obj, rest))
    return pts[:, 0].copy(), pts[:, 1].copy()


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4, 5, 30, 92, 370, 1000])
def test_labels_equal_sklearn_exactly_on_radar_like_clouds(n):
    rng = np.random.default_rng(n)
    for _ in range(5):
        x, y = radar_like_cloud(rng, n)
        ours, ref = assert_same_clustering(x, y, 1.0, 4)
        np.testing.assert_array_equal(ours, ref)  # even numbering and tie-break agree


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.floats(-6, 6), st.floats(-6, 6)), max_size=80),
       st.floats(0.2, 2.5), st.integers(1, 6))
def test_any_cloud_any_parameters_match_sklearn(pts, eps, min_pts):
    x, y = (np.array(pts).T if pts else (np.empty(0), np.empty(0)))
    assert_same_clustering(np.asarray(x, float), np.asarray(y, float), eps, min_pts)


def test_lattice_at_exactly_eps_is_one_cluster_inclusive():
    gx, gy = np.meshgrid(np.arange(5.0), np.arange(4.0))
    x, y = gx.ravel(), gy.ravel()
    labels = dbscan(x, y, eps=1.0, min_pts=3)  # corners have 3 neighbours incl. themselves
    assert set(labels) == {0}
    np.testing.assert_array_equal(labels, sk_labels(x, y, 1.0, 3)[0])
    assert set(dbscan(x, y, eps=0.999, min_pts=2)) == {-1}


def test_single_point_and_min_pts_one():
    assert list(dbscan(np.array([3.0]), np.array([4.0]), 1.0, 4)) == [-1]
    assert list(dbscan(np.array([3.0]), np.array([4.0]), 1.0, 1)) == [0]


def test_km_wide_sparse_frame():
    x = np.array([-5000.0, -4999.5, -4999.0, -4999.2, 0.0, 5000.0])
    y = np.array([0.0, 0.0, 0.0, 0.4, 0.0, 3.0])
    np.testing.assert_array_equal(dbscan(x, y, 1.0, 4), [0, 0, 0, 0, -1, -1])


def test_bad_input():
    with pytest.raises(ValueError, match="x has 1 non-finite"):
        dbscan(np.array([np.nan]), np.array([0.0]))
    with pytest.raises(ValueError, match="eps must be positive"):
        dbscan(np.zeros(2), np.zeros(2), eps=-1.0)
    with pytest.raises(ValueError, match="same shape"):
        dbscan(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="y has 2 non-finite"):
        dbscan(np.zeros(3), np.array([np.inf, 0.0, -np.inf]))
    with pytest.raises(ValueError, match="span more than"):
        dbscan(np.array([0.0, 2e8]), np.zeros(2), eps=1.0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True, width=64),
                          st.floats(-1e6, 1e6)), max_size=30))
def test_finite_span_matches_numpy(pts):
    x = np.array([p[0] for p in pts], dtype=float)
    y = np.array([p[1] for p in pts], dtype=float)
    bad_x, bad_y, span = finite_span(x, y)
    assert bad_x == np.count_nonzero(~np.isfinite(x))
    assert bad_y == np.count_nonzero(~np.isfinite(y))
    if len(pts) == 0:
        assert span == 0.0
    elif bad_x == 0:
        assert span == max(np.ptp(x), np.ptp(y))


def test_cluster_summaries_by_hand():
    labels = np.array([0, 0, -1, 1, 1, 1])
    x = np.array([1.0, 3.0, 9.0, 0.0, 1.0, 2.0])
    y = np.array([0.0, 2.0, 9.0, -1.0, -1.0, -4.0])
    crit = np.array([0.1, 0.7, 1.0, 0.0, 0.2, 0.3])
    vr = np.array([1.0, 2.0, 5.0, -1.0, -2.0, -3.0])
    s = summarize_clusters(labels, x, y, crit, vr)
    assert len(s) == 2
    assert list(s.size) == [2, 3]
    assert s.centroid_x == pytest.approx([2.0, 1.0]) and s.centroid_y == pytest.approx([1, -2])
    assert list(s.x_min) == [1, 0] and list(s.x_max) == [3, 2]
    assert list(s.y_min) == [0, -4] and list(s.y_max) == [2, -1]
    assert s.max_crit == pytest.approx([0.7, 0.3])
    assert s.mean_vr_comp == pytest.approx([1.5, -2.0])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(0, 200), st.integers(1, 50))
def test_counting_sort_is_a_stable_argsort_with_the_key_bounds(seed, n, n_keys):
    # the shared counting sort (DBSCAN's cell table, the radar's range bins) against numpy:
    # the order of a stable argsort, and per key the bounds of its run in that order
    keys = np.random.default_rng(seed).integers(0, n_keys, n)
    order, start = counting_sort(keys, n_keys)
    np.testing.assert_array_equal(order, np.argsort(keys, kind="stable"))
    np.testing.assert_array_equal(start, np.concatenate(([0], np.cumsum(
        np.bincount(keys, minlength=n_keys)))))
    for k in range(n_keys):
        assert np.all(keys[order[start[k]:start[k + 1]]] == k)
