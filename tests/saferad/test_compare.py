"""Data-set comparison (saferad.openloop.compare) on two hand-made data sets."""

from __future__ import annotations

import json
import math

import pytest
from rs_fixtures import PEDESTRIAN, Pt, Scan, write

from saferad.openloop.compare import comparison_rows, dataset_stats, sequence_stats


def make(root, n_ped: int, static_vr: float, static_rcs: float):
    """Two scans (radars 1, 2); each: one pedestrian of ``n_ped`` points 12 m ahead at
    -10 dBsm and two static points (vr_comp ``static_vr``, rcs ``static_rcs``)."""
    def pts():
        ped = [Pt(12.0, 0.1 * k, -1.0, -1.0, -10.0, PEDESTRIAN, b"p") for k in range(n_ped)]
        return ped + [Pt(30.0, 5.0, static_vr, static_vr, static_rcs),
                      Pt(3.0, -2.0, static_vr, static_vr, static_rcs)]
    write(root / "sequence_1", [Scan(0, 1, pts()), Scan(70000, 2, pts())])
    return root


@pytest.fixture
def two_sets(tmp_path):
    # A: 4 detections per scan, 2 per pedestrian, static points look like movers (clutter)
    # B: 6 per scan, 4 per pedestrian, static points at rest, 10 dB stronger
    a = make(tmp_path / "a", n_ped=2, static_vr=1.025, static_rcs=0.0)
    b = make(tmp_path / "b", n_ped=4, static_vr=0.025, static_rcs=10.0)
    return a, b


def rows_by_key(a, b):
    return {r["key"]: r for r in comparison_rows(a, b)}


def test_hand_derived_statistics_and_distances(two_sets):
    a, b = (dataset_stats(d, name) for d, name in zip(two_sets, "AB", strict=True))
    assert (a.scans, a.detections, b.detections) == (2, 8, 12)
    rows = rows_by_key(a, b)
    # every scan of A has 4 detections, of B 6: W1 = 2
    r = rows["det_per_scan"]
    assert (r["mean_a"], r["mean_b"], r["distance"]) == (4.0, 6.0, 2.0)
    # pedestrians: 2 vs 4 points per object per scan at 12 m (range bin 10-20 m, index 2)
    r = rows["pts_per_object/pedestrian/2"]
    assert (r["mean_a"], r["mean_b"], r["distance"], r["n_a"]) == (2.0, 4.0, 2.0, 2)
    assert r["statistic"] == "detections per object per scan, pedestrian, 10-20 m"
    # RCS: pedestrians equal (-10 dBsm), static 0 vs +10 dBsm: W1 = 10 dB
    assert rows["rcs/pedestrian"]["distance"] == 0.0
    assert rows["rcs/static"]["distance"] == pytest.approx(10.0)
    # static points at 3.6 m (bin 0-5 m) and 30.4 m (bin 20-40 m, index 3)
    assert rows["rcs/static/0"]["n_a"] == 2 and rows["rcs/static/3"]["n_a"] == 2
    # compensated doppler of static points: 1.025 vs 0.025 m/s: W1 = 1.0
    assert rows["vr_comp/static"]["distance"] == pytest.approx(1.0)
    # clutter: A's 4 static points of 8 all have |vr_comp| >= 0.5, B's none
    r = rows["clutter share (static, abs(vr_comp) >= 0.5 m/s)"]
    assert (r["mean_a"], r["mean_b"], r["distance"]) == (0.5, 0.0, 0.5)
    assert rows["static share"]["mean_b"] == pytest.approx(4 / 12)


def test_a_data_set_is_at_distance_zero_from_itself(two_sets):
    a = dataset_stats(two_sets[0])
    for r in comparison_rows(a, a):
        assert r["distance"] == 0.0 or math.isnan(r["distance"]), r["key"]


def test_stats_merge_over_sequences(tmp_path):
    make(tmp_path / "x", 2, 1.025, 0.0)
    make(tmp_path / "y", 4, 0.025, 10.0)
    (tmp_path / "y" / "sequence_1").rename(tmp_path / "x" / "sequence_2")
    both = dataset_stats(tmp_path / "x")
    one = sequence_stats(tmp_path / "x" / "sequence_1")
    two = sequence_stats(tmp_path / "x" / "sequence_2")
    assert both.detections == one.detections + two.detections == 20
    assert (both.hists["det_per_scan"] == (one + two).hists["det_per_scan"]).all()


def test_cli_compare(two_sets, tmp_path):
    from scenarios.cli import main

    out = tmp_path / "cmp"
    assert main(["compare", str(two_sets[0]), str(two_sets[1]), "--out", str(out),
                 "--names", "real,sim", "--no-progress"]) == 0
    md = (out / "compare.md").read_text()
    assert "| detections per scan | 4 | 6 | 2 | 2 | 2 | detections |" in md
    doc = json.loads((out / "compare.json").read_text())
    assert doc["a"]["name"] == "real" and doc["b"]["detections"] == 12
    assert (out / "scans_and_doppler.png").stat().st_size > 1000
    assert (out / "classes_vs_range.png").stat().st_size > 1000
