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


def test_radar_block_scans_merge_as_concatenated_copies():
    # the radar's scans are slices of one block and merge by gathering from it; the result
    # is the plain rule's (copies without the block, concatenated) field for field
    from sim import Scenario, World
    from sim.scan import FIELD_NAMES

    w = World(Scenario(ego_start=(-15.0, -1.5, 0.0, 3.0), n_parked=20), seed=3)
    for _ in range(12):
        scans = w.step(0.2, 0.05).scans
        assert all(s._span is not None for s in scans)
        plain = [s.select(np.arange(len(s))) for s in scans]
        assert all(s._span is None for s in plain)
        got, ref = merge_cycle(scans), merge_cycle(plain)
        for name in FIELD_NAMES:
            a, b = getattr(got, name), getattr(ref, name)
            assert a.dtype == b.dtype and np.array_equal(a, b), name
        assert (got.sensor, got.timestamp_us, got.time_s, got.ego_pose) == \
            (ref.sensor, ref.timestamp_us, ref.time_s, ref.ego_pose)
    assert len(got) > 0


def test_a_field_rebound_on_a_block_scan_is_what_merges():
    # a radar scan is a slice of its block until a field is rebound: then merge_cycle takes
    # the new field (here 1 dB more RCS), not the block's rows
    from sim import Scenario, World

    w = World(Scenario(ego_start=(-15.0, -1.5, 0.0, 3.0), n_parked=20), seed=3)
    scans = []
    while sum(len(s) for s in scans) == 0:
        scans = w.step(0.2, 0.05).scans
    original = merge_cycle(scans).rcs.copy()
    for s in scans:
        s.rcs = s.rcs + 1.0
    np.testing.assert_array_equal(merge_cycle(scans).rcs, original + 1.0)
    assert all(s._span is None for s in scans)
    # the other scalars and fields are untouched by the guard
    s = scans[0]
    s.ego_speed = 2.0
    assert s.ego_speed == 2.0 and s.rcs.shape == (len(s),)


def test_block_scan_fields_are_made_when_first_read_and_survive_pickling():
    # a radar scan's fields are its block's rows, made on first read; len needs none, a
    # rebound field makes the others first, and a pickled scan carries every field
    import pickle

    from sim import Scenario, World
    from sim.scan import FIELD_NAMES

    w = World(Scenario(ego_start=(-15.0, -1.5, 0.0, 3.0), n_parked=20), seed=3)
    scans = []
    while sum(len(s) for s in scans) == 0:
        scans = w.step(0.2, 0.05).scans
    s = max(scans, key=len)
    block, lo, hi = s._span
    assert s._lazy and len(s) == hi - lo
    assert np.array_equal(s.rcs, block.floats[2, lo:hi]) and not s._lazy
    t = pickle.loads(pickle.dumps(s))
    for name in FIELD_NAMES:
        assert np.array_equal(getattr(t, name), getattr(s, name)), name
    other = next(x for x in scans if x is not s) if len(scans) > 1 else None
    if other is not None:
        uuid = other._span[0].uuid[other._span[1]:other._span[2]].copy()
        other.rcs = other.rcs + 1.0
        assert other._span is None and np.array_equal(other.uuid, uuid)
