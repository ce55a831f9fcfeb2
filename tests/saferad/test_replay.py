"""Open-loop replay over RadarScenes-format sequences (saferad.openloop.replay), counts
derived by hand."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rs_fixtures import PEDESTRIAN, Pt, Scan, records, write

import saferad.openloop.replay as replay
from saferad.openloop.replay import ReplayConfig, config_grid, evaluate_sequence, run_replay
from saferad.radarscenes import write_sequence


def scene(vx: float = 0.0, with_ped: bool = True) -> list[Pt]:
    """The issue's scene, ego standing at the world origin (every frame the same).

    - a pedestrian track straight ahead: 4 points within 0.43 m of each other around (10, 0),
      |vr_comp| = 1.2 m/s, two at -3 dBsm and two at -12 dBsm;
    - one clutter point at (15, 8): static label, no track, vr_comp 2.0, rcs +5 dBsm;
    - a static wall: 5 points at x = 12, y = -6 .. -4 (0.5 m apart), vr_comp 0, rcs +10.
    """
    ped = [Pt(10.0, 0.0, -1.2, -1.2, -3.0, PEDESTRIAN, b"p"),
           Pt(10.3, 0.0, -1.2, -1.2, -12.0, PEDESTRIAN, b"p"),
           Pt(10.0, 0.3, -1.2, -1.2, -3.0, PEDESTRIAN, b"p"),
           Pt(10.3, 0.3, -1.2, -1.2, -12.0, PEDESTRIAN, b"p")] if with_ped else []
    clutter = [Pt(15.0, 8.0, 2.0, 2.0, 5.0)]
    wall = [Pt(12.0, -6.0 + 0.5 * k, 0.0, 0.0, 10.0) for k in range(5)]
    return ped + clutter + wall


@pytest.fixture
def data_dir(tmp_path):
    root = tmp_path / "data"
    # sequence_1: 3 frames of the scene, standing, one extra row with NaN rcs in frame 0
    scans = [Scan(70000 * k, 1, scene()) for k in range(3)]
    radar, odo, table = records(scans)
    nan_row = radar[:1].copy()
    nan_row["rcs"] = np.nan
    radar = np.concatenate((radar[:10], nan_row, radar[10:]))
    table = [(t, s, a + (a >= 10), b + (b >= 10), o) for t, s, a, b, o in table]
    write_sequence(root / "sequence_1", radar, odo, table)
    # sequence_2: 2 frames at 10 m/s > 30 km/h: run through the pipeline, not counted
    write(root / "sequence_2", [Scan(70000 * k, 1, scene(), vx=10.0) for k in range(2)])
    # sequence_3: 2 frames, clutter and wall only: counted, no B
    write(root / "sequence_3", [Scan(70000 * k, 1, scene(with_ped=False)) for k in range(2)])
    return root


def by_config(doc, metric, treatment, rcs, crit):
    hits = [c for c in doc["configs"] if (c["metric"], c["treatment"], c["rcs_thresh"],
                                          c["crit_thresh"]) == (metric, treatment, rcs, crit)]
    assert len(hits) == 1
    return {k: hits[0][k] for k in ("R", "F", "A", "B", "AB", "C", "BC", "B_notF", "BF_notC")}


def test_hand_derived_counts(data_dir, tmp_path):
    run_replay(data_dir, tmp_path / "out", frames_mode="per-scan", progress=False)
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["frames"] == "per-scan"
    assert doc["frames_total"] == 7 and doc["frames_excluded_speed"] == 2
    assert doc["frames_with_B"] == 3 and doc["sequences_used"] == 1
    assert doc["rows_dropped_nan"] == 1 and len(doc["configs"]) == 32
    # the issue pins these keys; counts are integers
    assert {"frames", "sequences_used", "frames_total", "frames_with_B",
            "frames_excluded_speed", "rows_dropped_nan", "configs"} <= set(doc)
    for c in doc["configs"]:
        assert set(c) == {"metric", "treatment", "rcs_thresh", "crit_thresh", "R", "F", "A",
                          "B", "AB", "C", "BC", "B_notF", "BF_notC", "recall", "precision",
                          "f1", "filter_rate"}
        assert all(type(c[k]) is int for k in ("R", "F", "A", "B", "AB", "C", "BC", "B_notF",
                                                "BF_notC"))
    # Reachability (v0 = 0): the nearest pedestrian point (10, 0) is straight ahead, s = 10 m,
    # t = 0.85 + (10 - 3.6125) / 8.5 = 1.60 s <= 3 s -> p_reach; B = its 4 track points
    # (all < 2 m away) in each of sequence_1's 3 frames: B = 12.
    # Drive tube: the plan is straight, the pedestrian lies on it (d_tube <= 0.3 < w = 1.05),
    # its nearest planned state runs at 8.5 m/s (crit_vel 1) and d_dist <= 6.5 < d_react 8.5
    # (crit_ttc 1): crit = 1 for the 4 points. Clutter (d_tube 8) and wall (d_tube >= 4) are
    # beyond w + z = 3.05: crit 0. sequence_3 plans constant motion at v0 = 0: crit 0.
    # -> A = AB = 12 at both thresholds.
    # Filter: the wall fails the static test (vr_comp 0), the clutter always passes (+5 dBsm);
    # pedestrian points pass by RCS: 0 dBsm none, -5/-10 dBsm two, -15 dBsm all four.
    # R = 3 * 10 + 2 * 6 = 42. DBSCAN (eps 1, 4 points): only the four pedestrian points
    # together form a cluster.
    # Without treatment, per sequence_1 frame: rcs -10: F = 3, C = 0, B_notF = 2, BF_notC = 2;
    # plus sequence_3's clutter (F = 1 per frame).
    assert by_config(doc, "drive_tube", "none", -10.0, 0.1) == dict(
        R=42, F=3 * 3 + 2, A=12, B=12, AB=12, C=0, BC=0, B_notF=6, BF_notC=6)
    assert by_config(doc, "drive_tube", "none", 0.0, 0.35) == dict(
        R=42, F=3 * 1 + 2, A=12, B=12, AB=12, C=0, BC=0, B_notF=12, BF_notC=0)
    assert by_config(doc, "drive_tube", "none", -15.0, 0.1) == dict(
        R=42, F=3 * 5 + 2, A=12, B=12, AB=12, C=12, BC=12, B_notF=0, BF_notC=0)
    # Posteriori: frame 0 has no regions (as without treatment); from frame 1 on every
    # pedestrian point lies on a region centre of the frame before (standing ego, standing
    # points), RCS is lifted: F = 5, C = BC = 4 per frame.
    assert by_config(doc, "drive_tube", "posteriori", -10.0, 0.1) == dict(
        R=42, F=3 + 5 + 5 + 2, A=12, B=12, AB=12, C=8, BC=8, B_notF=2, BF_notC=2)
    assert by_config(doc, "drive_tube", "posteriori", 0.0, 0.1) == dict(
        R=42, F=1 + 5 + 5 + 2, A=12, B=12, AB=12, C=8, BC=8, B_notF=4, BF_notC=0)
    # Velocity metric: crit = (|vr_comp| - 0.4) / 1.1: pedestrian 0.73, clutter 1, wall 0:
    # A = 5 per sequence_1 frame + 1 per sequence_3 frame = 17, AB = 12; F and C as above.
    assert by_config(doc, "velocity", "none", -10.0, 0.35) == dict(
        R=42, F=11, A=17, B=12, AB=12, C=0, BC=0, B_notF=6, BF_notC=6)
    assert by_config(doc, "velocity", "posteriori", -10.0, 0.1) == dict(
        R=42, F=15, A=17, B=12, AB=12, C=8, BC=8, B_notF=2, BF_notC=2)
    cfg = [c for c in doc["configs"] if c["metric"] == "velocity" and c["rcs_thresh"] == -10.0
           and c["treatment"] == "posteriori" and c["crit_thresh"] == 0.1][0]
    assert cfg["recall"] == 1.0 and cfg["precision"] == pytest.approx(12 / 17)
    assert cfg["f1"] == pytest.approx(2 * (12 / 17) / (1 + 12 / 17))
    assert cfg["filter_rate"] == pytest.approx(15 / 42)
    # curves: drive tube crit is 1 on the 12 B points and 0 elsewhere
    assert doc["curves"]["drive_tube"]["B"] == [12] * 100
    assert doc["curves"]["drive_tube"]["all"] == [12] * 100
    assert [s["points_B"] for s in doc["sequences"]] == [12, 0, 0]
    # VRU-labelled points in evaluated frames: the 4 pedestrian points x 3 frames of 42
    assert (doc["points_vru"], doc["points_evaluated"]) == (12, 42)


def test_merged_equals_per_scan_for_one_radar(data_dir, tmp_path):
    # a single radar repeats every scan, so merged frames are the scans themselves
    cfgs = config_grid(rcs=(-10.0,), crit=(0.1,))
    a = run_replay(data_dir, tmp_path / "a", frames_mode="merged", configs=cfgs, progress=False)
    b = run_replay(data_dir, tmp_path / "b", frames_mode="per-scan", configs=cfgs,
                   progress=False)
    assert {k: v.as_dict()["F"] for k, v in a.totals().items()} == \
        {k: v.as_dict()["F"] for k, v in b.totals().items()}
    assert json.loads((tmp_path / "a" / "results.json").read_text())["frames"] == "merged"


def random_sequence(folder, seed: int, n_scans: int = 24):
    """Four radars in turn, a moving ego, pedestrians walking across, clutter."""
    rng = np.random.default_rng(seed)
    scans = []
    x_ego, yaw = 0.0, 0.0
    for k in range(n_scans):
        v = 2.0 + 2.0 * np.sin(0.3 * k)
        x_ego += v * 0.07
        yaw += 0.01
        pts = []
        for trk in (b"a", b"b"):
            cx, cy = rng.uniform(6, 14), rng.uniform(-3, 3)
            for _ in range(rng.integers(2, 6)):
                pts.append(Pt(cx + rng.normal(0, 0.3), cy + rng.normal(0, 0.3), -1.0, -1.0,
                              float(rng.uniform(-20, 0)), PEDESTRIAN, trk))
        for _ in range(30):
            pts.append(Pt(float(rng.uniform(-5, 25)), float(rng.uniform(-10, 10)),
                          float(rng.normal(0, 2)), float(rng.normal(0, 1)),
                          float(rng.uniform(-25, 10))))
        scans.append(Scan(70000 * k, [1, 2, 4, 3][k % 4], pts,
                          pose=(x_ego, 0.1 * k, yaw), vx=v, yaw_rate=0.14))
    return write(folder, scans)


@pytest.mark.parametrize("mode, metrics", [("merged", ("drive_tube", "velocity")),
                                           ("per-scan", ("drive_tube", "velocity")),
                                           ("merged", ("velocity",))])
def test_shared_passes_equal_one_pipeline_per_config(tmp_path, mode, metrics):
    folder = random_sequence(tmp_path / "sequence_1", seed=3)
    cfgs = config_grid(metrics=metrics)
    shared = evaluate_sequence(folder, cfgs, mode, share=True)
    naive = evaluate_sequence(folder, cfgs, mode, share=False)
    assert shared.points_B > 0
    for c in cfgs:
        assert shared.counts[c.key] == naive.counts[c.key], c.key
    assert shared.curves == naive.curves


def test_resume_uses_the_cache_and_workers_do_not_change_results(data_dir, tmp_path,
                                                                  monkeypatch):
    cfgs = config_grid(rcs=(-10.0,), crit=(0.1,), treatments=("posteriori",))
    real = replay.evaluate_sequence
    calls = []

    def failing(folder, *args, **kw):
        calls.append(folder)
        if str(folder).endswith("sequence_3"):
            raise RuntimeError("interrupted")
        return real(folder, *args, **kw)

    monkeypatch.setattr(replay, "evaluate_sequence", failing)
    with pytest.raises(RuntimeError, match="interrupted"):
        run_replay(data_dir, tmp_path / "out", configs=cfgs, progress=False)
    assert sorted(p.name for p in (tmp_path / "out" / "cache").glob("*.json")) == \
        ["sequence_1.json", "sequence_2.json"]
    calls.clear()
    monkeypatch.setattr(replay, "evaluate_sequence", lambda folder, *a, **k: (
        calls.append(folder), real(folder, *a, **k))[1])
    serial = run_replay(data_dir, tmp_path / "out", configs=cfgs, progress=False).to_json()
    assert [str(c).rsplit("/", 1)[-1] for c in calls] == ["sequence_3"]  # only the missing one
    # a changed grid invalidates the cache; two spawned workers give the same document
    monkeypatch.setattr(replay, "evaluate_sequence", real)
    parallel = run_replay(data_dir, tmp_path / "par", configs=cfgs, workers=2,
                          progress=False).to_json()
    for doc in (serial, parallel):
        for s in doc["sequences"]:
            s.pop("seconds", None)
    assert parallel == serial


def test_config_grid_and_validation():
    grid = config_grid()
    assert len(grid) == 2 * 2 * 4 * 2
    assert grid[0] == ReplayConfig("drive_tube", "none", 0.0, 0.1)  # canonical order
    with pytest.raises(ValueError, match="metric"):
        ReplayConfig("ttc", "none", 0.0, 0.1)
    with pytest.raises(ValueError, match="crit_thresh"):
        ReplayConfig("velocity", "none", 0.0, 0.0)
    with pytest.raises(ValueError, match="duplicate"):
        config_grid(rcs=(0.0, 0.0))


def test_unknown_or_repeated_sequence_is_an_error(data_dir, tmp_path):
    with pytest.raises(ValueError, match="sequence_9"):
        run_replay(data_dir, tmp_path / "out", sequences=["9"], progress=False)
    with pytest.raises(ValueError, match="given twice"):
        run_replay(data_dir, tmp_path / "out", sequences=["1", "sequence_1"], progress=False)


def test_cli_replay_writes_results_and_report(data_dir, tmp_path, capsys):
    from scenarios.cli import main

    out = tmp_path / "cli"
    rc = main(["replay", str(data_dir), "--out", str(out), "--rcs=-10,0", "--crit", "0.1",
               "--frames", "per-scan", "--workers", "1", "--no-progress"])
    assert rc == 0
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["configs"]) == 2 * 2 * 2 * 1 and doc["frames"] == "per-scan"
    report = (out / "report.md").read_text()
    # filter rate without treatment at -10 dBsm: F = 11 of R = 42 -> 26.19 %
    assert "| -10 dBsm | 11 | 26.19 % |" in report
    # with vs without at -10: B n C 0 (0.00 %) -> 8 (66.67 %), B n not F 6 -> 2 (-66.7 %)
    assert "| 0 (0.00 %) | 8 (66.67 %) | 2 (-66.7 %) |" in report
    assert "| usable sequences / total | 109 / 158 (69.0 %) | 1 / 3 (33.33 %) |" in report
    # 3 of 7 frames carry a critical plan; 12 of 42 evaluated points are pedestrians
    assert "| 12.6 % of all timestamps | 42.86 % of all frames |" in report
    assert "| share of points on VRU classes | 1.20 % | 28.57 % |" in report
    # B not clustered at -10 dBsm: 12 of 12 without, 4 of 12 with treatment
    assert "| 93.0 → 23.4 % (−74.8 %) | 100.00 % → 33.33 % |" in report
    for png in ("criticality_thresholds.png", "b_per_sequence.png", "treatment.png"):
        assert (out / png).stat().st_size > 1000
    capsys.readouterr()
    assert main(["replay", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_cli_sequence_selection_and_bad_options(data_dir, tmp_path, capsys):
    from scenarios.cli import main

    out = tmp_path / "sel"
    assert main(["replay", str(data_dir), "--out", str(out), "--sequences", "1,sequence_3",
                 "--metric", "velocity", "--treatment", "none", "--crit", "0.35",
                 "--rcs=-10", "--workers=1", "--no-progress"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert [s["name"] for s in doc["sequences"]] == ["sequence_1", "sequence_3"]
    assert by_config(doc, "velocity", "none", -10.0, 0.35)["A"] == 17
    capsys.readouterr()
    assert main(["replay", str(data_dir), "--out", str(out), "--metric", "ttc"]) == 2
    assert "metric must be one of" in capsys.readouterr().err


def test_malformed_sequence_error_crosses_the_process_pool(data_dir, tmp_path):
    from saferad.radarscenes import RadarScenesFormatError

    (data_dir / "sequence_2" / "scenes.json").write_text("{}")
    with pytest.raises(RadarScenesFormatError, match="sequence_2: scenes.json: first_timestamp"):
        run_replay(data_dir, tmp_path / "out", configs=config_grid(rcs=(0.0,), crit=(0.1,)),
                   workers=2, progress=False)


def test_any_executor_works_dask_distributed(data_dir, tmp_path):
    distributed = pytest.importorskip("distributed")
    cfgs = config_grid(rcs=(-10.0,), crit=(0.1,), metrics=("drive_tube",))
    serial = run_replay(data_dir, tmp_path / "s", configs=cfgs, progress=False).to_json()
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2,
                            dashboard_address=None) as client:
        doc = run_replay(data_dir, tmp_path / "d", configs=cfgs, progress=False,
                         executor=client.get_executor(pure=False)).to_json()
    assert doc["configs"] == serial["configs"] and doc["sequences"] == serial["sequences"]


def test_cli_replay_on_a_dask_scheduler(data_dir, tmp_path):
    distributed = pytest.importorskip("distributed")
    from scenarios.cli import main

    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        assert main(["replay", str(data_dir), "--out", str(tmp_path / "o"), "--rcs=-10",
                     "--crit", "0.1", "--executor", "dask", "--scheduler",
                     cluster.scheduler_address,
                     "--no-progress"]) == 0
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    assert by_config(doc, "drive_tube", "posteriori", -10.0, 0.1)["BC"] == 8


def test_ratios_without_B_are_null_in_results_json(data_dir, tmp_path):
    run_replay(data_dir, tmp_path / "o", sequences=["3"], progress=False,
               configs=config_grid(rcs=(0.0,), crit=(0.1,), metrics=("velocity",)))
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    # sequence_3: no B -> recall |AB|/|B| undefined; the clutter is critical (velocity 1):
    # A = 2 (one per frame), precision 0 / 2 = 0; F1 undefined (p + r not > 0)
    for c in doc["configs"]:
        assert c["B"] == 0 and c["recall"] is None and c["A"] == 2 and c["precision"] == 0.0
        assert c["f1"] is None
    assert doc["sequences_used"] == 0


def test_grid_order_does_not_matter(data_dir, tmp_path):
    a = config_grid(rcs=(-10.0, 0.0), crit=(0.35, 0.1), treatments=("posteriori", "none"))
    b = config_grid(rcs=(0.0, -10.0), crit=(0.1, 0.35), treatments=("none", "posteriori"))
    assert a == b
    assert [c.rcs_thresh for c in a[:4]] == [0.0, 0.0, -10.0, -10.0]  # the paper's order
    assert a[0].treatment == "none" and a[0].metric == "drive_tube"
    run_replay(data_dir, tmp_path / "out", configs=a, progress=False)
    cache = tmp_path / "out" / "cache" / "sequence_1.json"
    before = cache.stat().st_mtime_ns
    run_replay(data_dir, tmp_path / "out", configs=tuple(reversed(b)), progress=False)
    assert cache.stat().st_mtime_ns == before  # the cache still holds for another order


def test_missing_file_is_a_format_error(data_dir, tmp_path):
    import shutil

    from saferad.radarscenes import RadarScenesFormatError

    copy = tmp_path / "copy"
    shutil.copytree(data_dir, copy)
    (copy / "sequence_2" / "radar_data.h5").unlink()
    with pytest.raises(RadarScenesFormatError, match="sequence_2: radar_data.h5"):
        run_replay(copy, tmp_path / "out", configs=config_grid(rcs=(-10.0,), crit=(0.1,)),
                   progress=False)


def test_a_file_rewritten_in_place_with_its_mtime_kept_is_not_served_from_cache(data_dir,
                                                                                tmp_path):
    import os

    import h5py

    cfgs = config_grid(rcs=(-10.0,), crit=(0.1,), treatments=("none",))
    first = run_replay(data_dir, tmp_path / "out", configs=cfgs, sequences=["3"],
                       progress=False).to_json()
    h5 = data_dir / "sequence_3" / "radar_data.h5"
    st = h5.stat()
    with h5py.File(h5, "r+") as f:  # every point far below the RCS threshold, in place
        radar = f["radar_data"][...]
        radar["rcs"] = -40.0
        f["radar_data"][...] = radar
    os.utime(h5, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert (h5.stat().st_size, h5.stat().st_mtime_ns) == (st.st_size, st.st_mtime_ns)
    again = run_replay(data_dir, tmp_path / "out", configs=cfgs, sequences=["3"],
                       progress=False).to_json()
    before = by_config(first, "drive_tube", "none", -10.0, 0.1)
    after = by_config(again, "drive_tube", "none", -10.0, 0.1)
    assert before["F"] > 0 and after["F"] == 0  # recomputed from the new content
