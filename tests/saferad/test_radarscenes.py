"""Reader and framing of RadarScenes-format sequences (saferad.radarscenes)."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.lib import recfunctions as rfn
from rs_fixtures import PEDESTRIAN, Pt, Scan, records, write

from saferad.radarscenes import (
    PIPELINE_FIELDS,
    RadarScenesFormatError,
    build_frames,
    frame_of_scans,
    iter_sequences,
    list_sequences,
    read_sequence,
    write_sequence,
)


def four_scans() -> list[Scan]:
    """Sensors 1, 2, 1, 2 at 70 ms spacing; the ego pose moves 1 m along +x per scan."""
    return [
        Scan(1000, 1, [Pt(10.0, 0.0, rcs=1.0), Pt(5.0, 2.0, rcs=-3.0)], pose=(0.0, 0.0, 0.0)),
        Scan(71000, 2, [Pt(8.0, -1.0, label=PEDESTRIAN, track=b"ped")], pose=(1.0, 0.0, 0.0)),
        Scan(141000, 1, [Pt(6.0, 0.0), Pt(7.0, 0.5), Pt(9.0, 1.0)], pose=(2.0, 0.0, 0.0)),
        Scan(211000, 2, [], pose=(3.0, 0.0, 0.0), vx=2.5, yaw_rate=0.1),
    ]


def test_read_sequence_scan_table_and_columns(tmp_path):
    write(tmp_path / "sequence_3", four_scans())
    seq = read_sequence(tmp_path / "sequence_3")
    assert seq.name == "sequence_3"
    assert seq.scans.timestamp.tolist() == [1000, 71000, 141000, 211000]
    assert seq.scans.sensor_id.tolist() == [1, 2, 1, 2]
    assert seq.scans.start.tolist() == [0, 2, 3, 6]
    assert seq.scans.end.tolist() == [2, 3, 6, 6]
    assert seq.n_rows == 6 and seq.rows_dropped_nan == 0 and seq.valid.all()
    # car (8, -1) at pose (1, 0, 0) is world (9, -1)
    assert seq.radar["x_seq"][2] == 9.0 and seq.radar["y_seq"][2] == -1.0
    # track codes: only row 2 has a track id
    assert (seq.track_code == -1).sum() == 5 and seq.track_code[2] >= 0


def test_list_sequences_numeric_order_and_data_subfolder(tmp_path):
    for n in (10, 2, 1):
        write(tmp_path / "data" / f"sequence_{n}", four_scans())
    (tmp_path / "data" / "sensors.json").write_text("{}")
    assert list_sequences(tmp_path / "data") == ["sequence_1", "sequence_2", "sequence_10"]
    assert list_sequences(tmp_path) == ["sequence_1", "sequence_2", "sequence_10"]
    assert [s.name for s in iter_sequences(tmp_path, ["sequence_10"])] == ["sequence_10"]


def test_nan_rows_dropped_and_counted(tmp_path):
    scans = four_scans()
    radar, odo, table = records(scans)
    radar["vr_compensated"][0] = np.nan  # scan 1
    radar["x_seq"][4] = np.nan           # scan 3
    write_sequence(tmp_path / "sequence_1", radar, odo, table)
    seq = read_sequence(tmp_path / "sequence_1")
    assert seq.rows_dropped_nan == 2
    frames = build_frames(seq, "per-scan")
    assert frames.row.tolist() == [1, 2, 3, 5]
    assert frames.offsets.tolist() == [0, 1, 2, 4, 4]


@pytest.mark.parametrize("sensors, expected", [
    ([1, 2, 4, 3, 1, 2], [0, 0, 0, 0, 1, 1]),
    ([1, 2, 2, 1], [0, 0, 1, 1]),
    ([3, 3, 3], [0, 1, 2]),
    ([], []),
])
def test_merged_frames_start_when_a_sensor_recurs(sensors, expected):
    assert frame_of_scans(np.array(sensors, dtype=np.int64), "merged").tolist() == expected
    assert frame_of_scans(np.array(sensors, dtype=np.int64), "per-scan").tolist() == \
        list(range(len(sensors)))


@settings(deadline=None)  # shared, loaded CI machines: no per-example deadline
@given(st.lists(st.integers(1, 4), max_size=40))
def test_merged_frames_are_maximal_runs_without_repeats(sensors):
    fid = frame_of_scans(np.array(sensors, dtype=np.int64), "merged")
    if not sensors:
        return
    assert fid[0] == 0 and np.all(np.diff(fid) >= 0) and np.all(np.diff(fid) <= 1)
    for f in range(fid[-1] + 1):
        members = [s for s, g in zip(sensors, fid, strict=True) if g == f]
        assert len(members) == len(set(members))  # at most one scan per radar
        if f + 1 <= fid[-1]:  # the next frame's first sensor is already in this one
            nxt = sensors[int(np.flatnonzero(fid == f + 1)[0])]
            assert nxt in members


def test_merged_frame_points_in_the_last_scans_car_frame(tmp_path):
    write(tmp_path / "sequence_1", four_scans())
    frames = build_frames(read_sequence(tmp_path / "sequence_1"), "merged")
    # sensors 1,2 | 1,2 -> two frames; references: scan 2 (pose x=1) and scan 4 (pose x=3)
    assert frames.offsets.tolist() == [0, 3, 6]
    assert frames.n_scans.tolist() == [2, 2]
    assert frames.timestamp.tolist() == [71000, 211000]
    # scan 1's (10, 0) seen from 1 m further on: (9, 0); (5, 2) -> (4, 2); scan 2's own (8, -1)
    np.testing.assert_allclose(frames.x[:3], [9.0, 4.0, 8.0])
    np.testing.assert_allclose(frames.y[:3], [0.0, 2.0, -1.0])
    # frame 2 holds scan 3's points, 1 m behind the reference pose x = 3
    np.testing.assert_allclose(frames.x[3:], [5.0, 6.0, 8.0])
    assert frames.pose_x.tolist() == [1.0, 3.0]
    assert frames.vx.tolist() == [0.0, 2.5] and frames.yaw_rate.tolist() == [0.0, 0.1]
    assert frames.label[2] == PEDESTRIAN and frames.track[2] >= 0


def test_frame_transform_with_yaw(tmp_path):
    # world (10, 0) seen from a car at the origin heading +y (yaw pi/2) lies at car (0, -10)
    scans = [Scan(0, 1, [Pt(10.0, 0.0)]), Scan(70000, 2, [], pose=(0.0, 0.0, math.pi / 2))]
    write(tmp_path / "sequence_1", scans)
    frames = build_frames(read_sequence(tmp_path / "sequence_1"), "merged")
    np.testing.assert_allclose([frames.x[0], frames.y[0]], [0.0, -10.0], atol=1e-6)


def test_official_reader_agrees_on_scans_rows_and_odometry(tmp_path):
    sequence_mod = pytest.importorskip(
        "radar_scenes.sequence",
        reason="official reader not installed: pip install --no-deps radar-scenes")
    write(tmp_path / "sequence_1", four_scans())
    official = sequence_mod.Sequence.from_json(str(tmp_path / "sequence_1" / "scenes.json"))
    seq = read_sequence(tmp_path / "sequence_1")
    frames = build_frames(seq, "per-scan")
    scenes = list(official.scenes())
    assert [sc.timestamp for sc in scenes] == seq.scans.timestamp.tolist()
    assert [sc.sensor_id for sc in scenes] == seq.scans.sensor_id.tolist()
    for i, (sc, ours) in enumerate(zip(scenes, seq.iter_scans(), strict=True)):
        assert (ours.timestamp, ours.sensor_id) == (sc.timestamp, sc.sensor_id)
        np.testing.assert_array_equal(ours.radar["vr"], sc.radar_data["vr"])
        assert ours.odometry["yaw_seq"] == sc.odometry_data["yaw_seq"]
        lo, hi = frames.offsets[i], frames.offsets[i + 1]
        assert sc.radar_data["uuid"].tolist() == seq.radar["uuid"][frames.row[lo:hi]].tolist()
        np.testing.assert_array_equal(sc.radar_data["rcs"], frames.rcs[lo:hi])
        np.testing.assert_array_equal(sc.radar_data["vr_compensated"], frames.vr_comp[lo:hi])
        # the official car-frame coordinates equal ours (float32 storage)
        np.testing.assert_allclose(sc.radar_data["x_cc"], frames.x[lo:hi], atol=1e-5)
        np.testing.assert_allclose(sc.radar_data["y_cc"], frames.y[lo:hi], atol=1e-5)
        assert sc.odometry_data["x_seq"] == frames.pose_x[i]
        assert sc.odometry_data["vx"] == frames.vx[i]


# ------------------------------------------------------------------------------ bad input
def _write_raw(folder, radar, odo, table, meta_edit=None):
    write_sequence(folder, radar, odo, table)
    if meta_edit is not None:
        meta = json.loads((folder / "scenes.json").read_text())
        meta_edit(meta)
        (folder / "scenes.json").write_text(json.dumps(meta))
    return folder


def _error(folder) -> str:
    with pytest.raises(RadarScenesFormatError) as info:
        read_sequence(folder)
    return str(info.value)


def test_missing_files_are_named(tmp_path):
    folder = write(tmp_path / "sequence_7", four_scans())
    (folder / "radar_data.h5").unlink()
    msg = _error(folder)
    assert "sequence_7" in msg and "radar_data.h5" in msg and "missing" in msg
    folder = write(tmp_path / "sequence_8", four_scans())
    (folder / "scenes.json").unlink()
    assert "sequence_8: scenes.json" in _error(folder)


def test_missing_column_and_dataset_are_named(tmp_path):
    radar, odo, table = records(four_scans())
    folder = _write_raw(tmp_path / "sequence_2", rfn.drop_fields(radar, "vr_compensated"),
                        odo, table)
    msg = _error(folder)
    assert msg.startswith("sequence_2: radar_data.h5/radar_data: vr_compensated:")
    assert "missing" in msg
    folder = _write_raw(tmp_path / "sequence_3", radar, rfn.drop_fields(odo, "yaw_rate"), table)
    assert _error(folder).startswith("sequence_3: radar_data.h5/odometry: yaw_rate:")
    with h5py.File(folder / "radar_data.h5", "w") as fh:
        fh.create_dataset("radar_data", data=radar)
    assert _error(folder).startswith("sequence_3: radar_data.h5: odometry: dataset missing")


def test_wrong_dtype_is_named(tmp_path):
    radar, odo, table = records(four_scans())
    bad = radar.astype([(n, "<i4") if n == "rcs" else (n, radar.dtype[n])
                        for n in radar.dtype.names])
    msg = _error(_write_raw(tmp_path / "sequence_1", bad, odo, table))
    assert msg.startswith("sequence_1: radar_data.h5/radar_data: rcs: dtype int32")


def test_scans_out_of_order(tmp_path):
    radar, odo, table = records(four_scans())

    def swap_chain(meta):  # 1000 -> 141000 -> 71000: time goes back
        sc = meta["scenes"]
        sc["1000"]["next_timestamp"] = 141000
        sc["141000"]["next_timestamp"] = 71000
        sc["71000"]["next_timestamp"] = 211000
    msg = _error(_write_raw(tmp_path / "sequence_1", radar, odo, table, swap_chain))
    assert "sequence_1: scenes.json: scenes[141000].next_timestamp" in msg
    assert "out of order" in msg

    def overlap(meta):  # scan 71000 claims rows of scan 1000
        meta["scenes"]["71000"]["radar_indices"] = [1, 3]
    msg = _error(_write_raw(tmp_path / "sequence_2", radar, odo, table, overlap))
    assert "scenes[71000].radar_indices" in msg and "out of order" in msg


@pytest.mark.parametrize("edit, where", [
    (lambda m: m.__setitem__("first_timestamp", 5), "first_timestamp"),
    (lambda m: m.pop("last_timestamp"), "last_timestamp"),
    (lambda m: m["scenes"]["71000"].pop("odometry_index"), "scenes[71000].odometry_index"),
    (lambda m: m["scenes"]["71000"].__setitem__("odometry_index", 9),
     "scenes[71000].odometry_index"),
    (lambda m: m["scenes"]["71000"].__setitem__("radar_indices", [2, 99]),
     "scenes[71000].radar_indices"),
    (lambda m: m["scenes"]["71000"].__setitem__("sensor_id", 3), "sensor_id"),
    (lambda m: m["scenes"]["141000"].__setitem__("next_timestamp", None), "scenes"),
    (lambda m: m["scenes"]["1000"].__setitem__("next_timestamp", 7.1e4),
     "scenes[1000].next_timestamp"),
    (lambda m: m["scenes"].__setitem__("71000", 5), "scenes[71000]: must be an object"),
])
def test_malformed_scenes_json_names_the_field(tmp_path, edit, where):
    radar, odo, table = records(four_scans())
    msg = _error(_write_raw(tmp_path / "sequence_4", radar, odo, table, edit))
    assert msg.startswith("sequence_4: ") and where in msg


def test_non_finite_odometry_row_in_use(tmp_path):
    radar, odo, table = records(four_scans())
    odo["yaw_seq"][1] = np.nan
    msg = _error(_write_raw(tmp_path / "sequence_1", radar, odo, table))
    assert msg.startswith("sequence_1: radar_data.h5/odometry: yaw_seq: row 1")


def test_bad_frames_mode():
    with pytest.raises(ValueError, match="frames must be one of"):
        frame_of_scans(np.array([1]), "bins")


def test_format_error_survives_pickling():
    import pickle

    err = RadarScenesFormatError("sequence_1", "scenes.json", "x", "bad")
    err = pickle.loads(pickle.dumps(err))
    assert str(err) == "sequence_1: scenes.json: x: bad" and err.field == "x"


def test_reads_the_simulators_export_like_the_official_reader(tmp_path):
    # the project's own exporter (sim) writes what real users will hold beside RadarScenes
    sim = pytest.importorskip("sim", reason="the simulator package is not importable")
    recording = pytest.importorskip("sim.recording")
    official = pytest.importorskip("radar_scenes.sequence",
                                   reason="official reader not installed: pip install --no-deps "
                                          "radar-scenes")
    rng = np.random.default_rng(5)
    world = sim.World(sim.lively_lot(rng, horizon=2.0), seed=rng)
    data = recording.export_radarscenes([recording.record_episode(world, 2.0)], tmp_path)
    name = list_sequences(data)[0]
    seq = read_sequence(data / name)
    frames = build_frames(seq, "per-scan")
    theirs = list(official.Sequence.from_json(str(data / name / "scenes.json")).scenes())
    assert [sc.timestamp for sc in theirs] == seq.scans.timestamp.tolist()
    rows = np.concatenate([sc.radar_data["uuid"] for sc in theirs])
    raw = np.concatenate([sc.radar_data for sc in theirs])
    keep = np.logical_and.reduce([np.isfinite(raw[f]) for f in PIPELINE_FIELDS])
    assert rows[keep].tolist() == seq.radar["uuid"][frames.row].tolist()
    assert seq.rows_dropped_nan == int((~keep).sum())


@settings(deadline=None)  # shared, loaded CI machines: no per-example deadline
@given(st.lists(st.tuples(st.sampled_from(["swap_next", "idx", "odo", "first", "last", "type",
                                           "drop_next", "key"]),
                          st.integers(0, 3), st.integers(-2, 8)), max_size=3))
def test_fast_scan_table_accepts_exactly_what_the_checked_walk_accepts(edits):
    from saferad.radarscenes.reader import _scan_table_checked, _scan_table_fast

    radar, odo, table = records(four_scans())
    meta = {"first_timestamp": table[0][0], "last_timestamp": table[-1][0], "scenes": {}}
    for k, (t, sid, a, b, o) in enumerate(table):
        meta["scenes"][str(t)] = {"sensor_id": sid, "radar_indices": [a, b],
                                  "odometry_index": o,
                                  "next_timestamp": table[k + 1][0] if k + 1 < 4 else None}
    keys = list(meta["scenes"])
    for what, k, v in edits:
        sc = meta["scenes"][keys[k]]
        if what == "swap_next":
            sc["next_timestamp"] = int(keys[v % 4])
        elif what == "idx":
            sc["radar_indices"] = [v, sc["radar_indices"][1]]
        elif what == "odo":
            sc["odometry_index"] = v
        elif what == "first":
            meta["first_timestamp"] = int(keys[v % 4])
        elif what == "last":
            meta["last_timestamp"] = int(keys[v % 4])
        elif what == "type":
            sc["sensor_id"] = float(v)
        elif what == "drop_next":
            sc["next_timestamp"] = None
        elif what == "key":
            meta["scenes"][f"0{keys[k]}"] = meta["scenes"].pop(keys[k])
            keys[k] = f"0{keys[k]}"
    try:
        fast = _scan_table_fast(meta, radar.shape[0], odo.shape[0])
    except (KeyError, TypeError, ValueError, IndexError, AttributeError):
        fast = None  # as _scan_table does: the checked walk then names the problem
    try:
        checked = _scan_table_checked("s", meta, radar.shape[0], odo.shape[0])
    except RadarScenesFormatError:
        assert fast is None
        return
    assert fast is not None
    for f in ("timestamp", "sensor_id", "start", "end", "odometry_index"):
        assert getattr(fast, f).tolist() == getattr(checked, f).tolist()


def test_rows_outside_every_scan_are_ignored(tmp_path):
    radar, odo, table = records(four_scans())
    gap = radar[:1].copy()
    gap["rcs"] = np.nan
    radar = np.concatenate((radar[:2], gap, radar[2:]))  # a stray row between scans 1 and 2
    table = [(t, s, a + (a >= 2), b + (b > 2), o) for t, s, a, b, o in table]
    write_sequence(tmp_path / "sequence_1", radar, odo, table)
    seq = read_sequence(tmp_path / "sequence_1")
    frames = build_frames(seq, "per-scan")
    assert seq.rows_dropped_nan == 0 and 2 not in frames.row.tolist()
    assert frames.n_points == 6


def test_a_repeated_scan_timestamp_is_counted_on_reading_and_refused_on_writing(tmp_path):
    from saferad.openloop.replay import config_grid, evaluate_sequence
    from saferad.radarscenes import read_sequence, write_sequence

    pts = [Pt(10.0, 0.0, -1.0, -1.0, 0.0), Pt(12.0, 1.0, 0.0, 0.0, 5.0)]
    radar, odo, _ = records([Scan(0, 1, pts), Scan(0, 2, pts), Scan(70000, 1, pts)])
    with pytest.raises(ValueError, match="1 scans repeat an earlier scan's timestamp"):
        write_sequence(tmp_path / "w", radar, odo, [(0, 1, 0, 2, 0), (0, 2, 2, 4, 1),
                                                    (70000, 1, 4, 6, 2)])
    assert not (tmp_path / "w").exists()
    # foreign data: two scans keyed "0" in scenes.json (JSON keeps the last one)
    folder = tmp_path / "sequence_1"
    write_sequence(folder, radar, odo[[1, 2]], [(0, 2, 2, 4, 0), (70000, 1, 4, 6, 1)])
    meta = json.loads((folder / "scenes.json").read_text())
    hidden = dict(meta["scenes"]["0"], sensor_id=1, radar_indices=[0, 2], next_timestamp=0)
    text = (folder / "scenes.json").read_text()
    text = text.replace('"scenes": {', '"scenes": {"0": ' + json.dumps(hidden) + ", ", 1)
    (folder / "scenes.json").write_text(text)
    seq = read_sequence(folder)
    assert len(seq) == 2 and seq.duplicate_scans == 1
    assert seq.scans.sensor_id.tolist() == [2, 1]  # the later entry of key "0" was kept
    res = evaluate_sequence(folder, config_grid(rcs=(-10.0,), crit=(0.1,)), "per-scan")
    assert res.duplicate_scans == 1 and res.to_json()["duplicate_scans"] == 1
    clean = tmp_path / "sequence_2"
    write_sequence(clean, radar, odo[[1, 2]], [(0, 2, 2, 4, 0), (70000, 1, 4, 6, 1)])
    assert read_sequence(clean).duplicate_scans == 0
