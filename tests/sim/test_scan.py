from __future__ import annotations

import math

import numpy as np
import pytest

from sim.scan import FIELDS, RadarScan


def _scan(n=3, **over):
    f = {name: np.zeros(n, dtype=dt) for name, dt in FIELDS}
    f["actor"] = np.full(n, -1)
    f.update(over)
    return RadarScan((1.0, 2.0, math.pi / 2), 3.0, 0.1, sensor=2, timestamp_us=5,
                     time_s=0.5, **f)


def test_reprojection_into_another_pose_by_hand():
    # world point (1, 5) seen from an ego at (1, 2) facing +y: 3 m straight ahead
    s = _scan(1, x_seq=np.array([1.0]), y_seq=np.array([5.0]))
    x, y = s.in_frame_of((1.0, 2.0, math.pi / 2))
    assert x[0] == pytest.approx(3.0) and y[0] == pytest.approx(0.0, abs=1e-12)
    pc = s.to_pointcloud(pose=(0.0, 5.0, 0.0))  # from (0, 5) facing +x: 1 m ahead
    assert pc.x[0] == pytest.approx(1.0) and pc.y[0] == pytest.approx(0.0)


def test_pointcloud_carries_radarscenes_fields():
    s = _scan(2, x_cc=np.array([1.0, 2.0]), rcs=np.array([-5.0, 3.0]),
              label_id=np.array([7, 11]), track_id=np.array([b"abc", b""]))
    pc = s.to_pointcloud()
    np.testing.assert_array_equal(pc.x, [1.0, 2.0])
    np.testing.assert_array_equal(pc.label, [7, 11])
    assert pc.track_id.tolist() == [b"abc", b""]


def test_select_and_concatenate_keep_scalars():
    s = _scan(3, range_sc=np.array([1.0, 2.0, 3.0]))
    sub = s.select(s.range_sc > 1.5)
    assert len(sub) == 2 and sub.sensor == 2 and sub.timestamp_us == 5
    both = RadarScan.concatenate([s, sub])
    assert len(both) == 5 and both.sensor is None  # a merge of scans has no single sensor
    assert len(RadarScan.concatenate([])) == 0
    with pytest.raises(ValueError, match="mask has shape"):
        s.select(np.array([True]))


def test_bad_fields_are_clear():
    f = {name: np.zeros(2, dtype=dt) for name, dt in FIELDS}
    with pytest.raises(ValueError, match="missing field 'actor'"):
        RadarScan(**f)
    f["actor"] = np.zeros(3)
    with pytest.raises(ValueError, match="field 'actor' has shape"):
        RadarScan(**f)
