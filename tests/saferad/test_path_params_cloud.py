"""Construction and validation of Path, SaferadParams and PointCloud."""

from __future__ import annotations

import numpy as np
import pytest

from saferad import FILTER_CRITERIA, Path, PointCloud, SaferadParams


def test_params_hold_the_spec_defaults():
    p = SaferadParams()
    assert (p.ego_width, p.d_front, p.d_rear) == (1.9, 3.8, 1.0)
    assert p.tube_half_width == pytest.approx(1.05)
    assert (p.insecurity_zone, p.t_react, p.a_brake) == (2.0, 1.0, 5.0)
    assert p.v_max == pytest.approx(8.3333, abs=1e-4)
    assert p.crit_thresh == 0.1
    assert (p.box_x, p.box_y) == ((-20.0, 20.0), (-10.0, 10.0))
    assert (p.static_vr_min, p.doppler_vr_max) == (0.5, 20.0)
    assert p.region_radii == (0.2, 0.4, 0.6, 0.8, 1.0) and p.region_lifetime == 5
    assert p.region_lifts == frozenset({"rcs"})
    assert (p.eps, p.min_pts) == (1.0, 4)


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"rcs_thresh": float("nan")}, ValueError, "rcs_thresh must be finite, got nan"),
    ({"eps": 0.0}, ValueError, "eps must be positive"),
    ({"eps": "1"}, TypeError, "eps must be a real number"),
    ({"crit_thresh": 1.5}, ValueError, r"crit_thresh must be in \(0, 1\]"),
    ({"min_pts": 0}, ValueError, "min_pts must be >= 1"),
    ({"min_pts": 2.5}, TypeError, "min_pts must be an integer"),
    ({"box_x": (5, -5)}, ValueError, "low < high"),
    ({"box_y": 3}, ValueError, "pair"),
    ({"region_radii": ()}, ValueError, "non-empty"),
    ({"region_radii": (0.2, -1)}, ValueError, r"region_radii\[1\] must be positive"),
    ({"region_lifts": {"rcs", "colour"}}, ValueError, "unknown criteria"),
    ({"t_react": float("inf")}, ValueError, "t_react must be finite"),
])
def test_params_reject_bad_values(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        SaferadParams(**kwargs)


def test_params_replace_validates_and_rejects_unknown_fields():
    assert SaferadParams().replace(rcs_thresh=-15).rcs_thresh == -15.0
    with pytest.raises(TypeError, match="unknown SaferadParams field"):
        SaferadParams().replace(rcs=-15)
    assert set(SaferadParams(region_lifts=set(FILTER_CRITERIA)).region_lifts) == set(
        FILTER_CRITERIA)


def test_path_shape_and_values_are_checked():
    with pytest.raises(ValueError, match=r"shape \(N, 6\)"):
        Path(np.zeros((15, 5)))
    with pytest.raises(ValueError, match="2-D"):
        Path(np.zeros(6))
    bad = np.zeros((15, 6))
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="Path states has 1 non-finite"):
        Path(bad)
    with pytest.raises(ValueError, match="v0 must be finite"):
        Path.constant_motion(float("nan"), 0.0)
    p = Path.constant_motion(5.0, 0.0)
    assert len(p) == 15 and p.dt == 0.2
    assert p.x[-1] == pytest.approx(15.0)  # 5 m/s * 3.0 s
    with pytest.raises(ValueError):
        p.states[0, 0] = 1.0  # read-only


def test_pointcloud_validates_fields():
    ok = dict(x=[1.0, 2.0], y=[0.0, 0.0], vr=[0.0, 0.0], vr_comp=[0.0, 0.0], rcs=[0.0, 0.0])
    assert len(PointCloud(**ok)) == 2
    with pytest.raises(ValueError, match="'rcs' has 2 non-finite"):
        PointCloud(**{**ok, "rcs": [np.nan, np.inf]})
    with pytest.raises(ValueError, match="'y' has length 3, expected 2"):
        PointCloud(**{**ok, "y": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="'track_id' has shape"):
        PointCloud(**ok, track_id=[1, 2, 3])
    with pytest.raises(TypeError, match="'x' must be an array of real numbers"):
        PointCloud(**{**ok, "x": ["a", "b"]})
    with pytest.raises(ValueError, match="missing required"):
        PointCloud.from_dict({"x": [1.0]})
    with pytest.raises(ValueError, match="unknown PointCloud field 'rsc'"):
        PointCloud.from_dict({**ok, "rsc": [1, 2]})


def test_pointcloud_from_structured_with_radarscenes_names():
    dt = np.dtype([("x", "f4"), ("y", "f4"), ("vr", "f4"), ("vr_compensated", "f4"),
                   ("rcs", "f4"), ("label_id", "u1"), ("range_sc", "f4")])
    arr = np.zeros(3, dtype=dt)
    arr["vr_compensated"] = [1, 2, 3]
    arr["label_id"] = [7, 11, 0]
    c = PointCloud.from_structured(arr)
    assert list(c.vr_comp) == [1.0, 2.0, 3.0] and c.vr_comp.dtype == np.float64
    assert list(c.label) == [7, 11, 0]
    assert len(PointCloud.empty()) == 0


def test_pointcloud_select_and_concatenate():
    a = PointCloud([1.0, 2.0], [0.0, 1.0], [0, 0], [0, 0], [5, 6], track_id=[1, 2])
    b = PointCloud([3.0], [2.0], [0], [0], [7], track_id=[3])
    c = PointCloud.concatenate([a, b])
    assert list(c.x) == [1, 2, 3] and list(c.track_id) == [1, 2, 3]
    s = c.select(np.array([False, True, True]))
    assert list(s.rcs) == [6, 7] and list(s.track_id) == [2, 3]
    with pytest.raises(AttributeError, match="immutable"):
        c.x = np.zeros(3)


def test_pointcloud_pickles_and_copies():
    import copy
    import pickle

    c = PointCloud([1.0, 2.0], [0.0, 1.0], [0, 0], [0, 0], [5, 6], label=[7, 11])
    for d in (pickle.loads(pickle.dumps(c)), copy.deepcopy(c)):
        assert list(d.x) == [1.0, 2.0] and list(d.label) == [7, 11]


def test_pointcloud_float_vectors_checked_in_one_pass_as_by_the_field_checks():
    # float64 vectors take the compiled finiteness pass: kept as given, and a non-finite
    # value anywhere is the per-field check's error
    a = {k: np.arange(4.0) + i for i, k in enumerate(("x", "y", "vr", "vr_comp", "rcs"))}
    cloud = PointCloud(**a, uuid=np.arange(4))
    assert all(getattr(cloud, k) is v for k, v in a.items())
    for k in a:
        for bad in (np.nan, np.inf, -np.inf):
            b = {**a, k: a[k].copy()}
            b[k][2] = bad
            with pytest.raises(ValueError, match=f"'{k}' has 1 non-finite"):
                PointCloud(**b)
    with pytest.raises(ValueError, match="'vr' has length 3, expected 4"):
        PointCloud(**{**a, "vr": np.zeros(3)})
