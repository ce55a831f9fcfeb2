"""sim.scan.merge_cycle, the one rule for a cycle's cloud, on hand-built scans; and the one
Label enum against the format notes (section 6)."""

from __future__ import annotations

import numpy as np

from saferad.radarscenes import LABEL_GROUPS, VRU_LABELS, Label
from sim.scan import FIELDS, RadarScan, merge_cycle


def scan(sensor: int, t_us: int, xs: list[float]) -> RadarScan:
    n = len(xs)
    f = {name: np.zeros(n, dtype=d) for name, d in FIELDS}
    f["x_seq"] = np.asarray(xs, dtype=float)
    f["timestamp"] = np.full(n, t_us)
    f["sensor_id"] = np.full(n, sensor)
    return RadarScan((0.0, 0.0, 0.0), sensor=sensor, timestamp_us=t_us, actor=np.full(n, -1),
                     **f)


def test_latest_scan_per_sensor_by_sensor_id():
    scans = [scan(2, 10, [1.0]), scan(1, 20, [2.0, 3.0]), scan(2, 30, [4.0]), scan(3, 40, [])]
    m = merge_cycle(scans)
    # sensor 1: its only scan; sensor 2: the later one (t = 30); sensor 3: empty
    assert m.x_seq.tolist() == [2.0, 3.0, 4.0]
    assert m.sensor_id.tolist() == [1, 1, 2]
    assert len(merge_cycle([])) == 0
    # re-projected into the frame of an ego at x = 1 m
    assert m.to_pointcloud(pose=(1.0, 0.0, 0.0)).x.tolist() == [1.0, 2.0, 3.0]


def test_labels_follow_the_format_notes():
    assert [int(v) for v in Label] == list(range(12))
    assert Label.PEDESTRIAN == 7 and Label.PEDESTRIAN_GROUP == 8 and Label.STATIC == 11
    assert tuple(VRU_LABELS) == (7, 8, 5)
    grouped = sorted(int(v) for ids in LABEL_GROUPS.values() for v in ids)
    assert grouped == list(range(12))  # every raw id in exactly one group
