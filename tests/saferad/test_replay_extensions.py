"""SPEC 14.1-14.3 as extra replay configurations, and the shared grid kernel."""

from __future__ import annotations

import json

import pytest
from test_replay import random_sequence

from saferad import Pipeline, PointCloud, SaferadParams, SetCounts
from saferad.openloop.reachability import reachability
from saferad.openloop.replay import (
    ReplayConfig,
    config_grid,
    evaluate_sequence,
    parse_extensions,
    with_extensions,
)
from saferad.radarscenes import build_frames, read_sequence


def test_parse_extensions():
    assert parse_extensions("min_pts_critical=2, accumulate=3") == (
        ("accumulate", 3), ("min_pts_critical", 2))
    for bad, match in (("accumulate", "FIELD=INTEGER"), ("eps=2", "FIELD=INTEGER"),
                       ("accumulate=2.5", "needs an integer"), ("", "at least one"),
                       ("accumulate=0", "accumulate must be >= 1"),
                       ("accumulate=2,accumulate=3", "each once")):
        with pytest.raises(ValueError, match=match):
            parse_extensions(bad)


def test_extension_configs_follow_the_grid_with_their_own_keys():
    grid = config_grid((-10.0,), (0.1,), ("drive_tube",), ("posteriori",))
    cfgs = with_extensions(grid, [parse_extensions("accumulate=3"),
                                  parse_extensions("a_priori=3,accumulate=3")])
    assert [c.key for c in cfgs] == [
        "drive_tube/posteriori/rcs-10.0/crit0.1",
        "drive_tube/posteriori/rcs-10.0/crit0.1/a_priori=3,accumulate=3",
        "drive_tube/posteriori/rcs-10.0/crit0.1/accumulate=3"]
    assert cfgs[2].params(SaferadParams()).accumulate == 3
    with pytest.raises(ValueError, match="duplicate"):
        with_extensions(grid, [parse_extensions("accumulate=3")] * 2)
    with pytest.raises(ValueError, match="extensions must be distinct fields"):
        ReplayConfig("drive_tube", "none", -10.0, 0.1, (("eps", 2),))


def test_extension_counts_equal_their_own_pipeline_pass(tmp_path):
    folder = random_sequence(tmp_path / "sequence_1", seed=5, n_scans=40)
    grid = config_grid((-10.0,), (0.1,), ("drive_tube", "velocity"), ("none", "posteriori"))
    sets = [parse_extensions("accumulate=1"), parse_extensions("accumulate=3,a_priori=3"),
            parse_extensions("min_pts_critical=2")]
    res = evaluate_sequence(folder, with_extensions(grid, sets), "merged")
    # by hand: frames, ground truth, one Pipeline with the extension's parameters
    frames = build_frames(read_sequence(folder), "merged")
    rc = reachability(frames)
    ev = rc.evaluated
    changed = 0
    for c in grid:
        assert res.counts[c.key + "/accumulate=1"] == res.counts[c.key]  # K = 1 is off
        for name in ("a_priori=3,accumulate=3", "min_pts_critical=2"):
            ext = dict(parse_extensions(name))
            pipe = Pipeline(SaferadParams(rcs_thresh=-10.0, crit_thresh=0.1, **ext),
                            c.treatment, c.metric)
            sc = SetCounts()
            for i in range(len(frames)):
                a, b = frames.offsets[i], frames.offsets[i + 1]
                cloud = PointCloud(frames.x[a:b], frames.y[a:b], frames.vr[a:b],
                                   frames.vr_comp[a:b], frames.rcs[a:b])
                pose = (frames.pose_x[i], frames.pose_y[i], frames.pose_yaw[i])
                r = pipe.step(cloud, pose, rc.path(i))
                if ev[i]:
                    sc.update(r, rc.B[a:b])
            got = res.counts[f"{c.key}/{name}"]
            assert (got.R, got.F, got.A, got.C, got.BC) == (sc.R, sc.F, sc.A, sc.C, sc.BC)
            changed += got.C != res.counts[c.key].C
    assert changed > 0  # the extensions do cluster differently


def test_cli_replay_with_extensions(tmp_path):
    from scenarios.cli import main

    folder = random_sequence(tmp_path / "data" / "sequence_1", seed=3)
    out = tmp_path / "out"
    assert main(["replay", str(folder.parent), "--out", str(out), "--rcs=-10", "--crit",
                 "0.1", "--workers", "1", "--no-progress", "--extensions", "accumulate=3",
                 "--extensions", "accumulate=3,min_pts_critical=2"]) == 0
    doc = json.loads((out / "results.json").read_text())
    ext = [c.get("extensions") for c in doc["configs"]]
    assert ext.count(None) == 4
    assert ext.count({"accumulate": 3}) == 4
    assert ext.count({"accumulate": 3, "min_pts_critical": 2}) == 4
    report = (out / "report.md").read_text()
    assert "## Extensions (SPEC 14)" in report and "accumulate=3, min_pts_critical=2" in report
    assert main(["replay", str(folder.parent), "--out", str(out), "--extensions",
                 "eps=3"]) == 2
