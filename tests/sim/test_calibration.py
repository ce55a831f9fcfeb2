"""The reduced calibration against RadarScenes (``python -m sim.calibration --reduced``):
every row within its band (±25 % counts, ±2.5 dB RCS means, stated ranges otherwise)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.actors import CAR
from sim.calibration import (
    COUNT_TARGET,
    RCS_TARGET,
    RoadHeadings,
    Row,
    _bare,
    _placed,
    calibration_rows,
    main,
    markdown,
    object_rows,
    object_samples,
    radar_params,
    scene_world,
    seeds_rows,
)

_ROWS: list[Row] = []


def _rows() -> list[Row]:
    if not _ROWS:
        _ROWS.extend(calibration_rows(reduced=True))
    return _ROWS


def test_every_target_row_is_reported():
    names = [r.name for r in _rows()]
    n_obj = sum(len(v) for v in COUNT_TARGET.values()) + sum(len(v) for v in RCS_TARGET.values())
    assert len(names) == len(set(names)) == n_obj + 3 + 2  # + scene rows + Doppler rows
    # every row has samples, but the large vehicle's at 1 and 3 m and the two-wheeler's at
    # 1 m: with the reduced run's ten worlds per bin, a 12 m vehicle's detections seldom
    # average within 0.5 m of them, and a near two-wheeler or vehicle often passes through
    # the ego, whose scans are not measured
    sparse = {f"large vehicle detections/scan at {b} m" for b in (1, 3)}
    sparse.add("two-wheeler detections/scan at 1 m")
    assert all(r.n > 0 for r in _rows() if r.name not in sparse)


def test_row_bands_are_the_stated_ones():
    for r in _rows():
        if isinstance(r.target, tuple):
            assert (r.lo, r.hi) == r.target
        elif "RCS" in r.name:
            assert (r.lo, r.hi) == pytest.approx((r.target - 2.5, r.target + 2.5))
        else:
            assert (r.lo, r.hi) == pytest.approx((0.75 * r.target, 1.25 * r.target))


@pytest.mark.xfail(strict=True, reason="calibration incomplete: rows FAIL, listed by "
                   "`python -m sim.calibration` and in the README (issue 10)")
def test_reduced_calibration_passes_every_row():
    failed = [f"{r.name}: {r.simulated:.2f} not in [{r.lo:.2f}, {r.hi:.2f}]"
              for r in _rows() if not r.passed]
    assert not failed, "\n".join(failed)


def test_cli_prints_every_row(capsys):
    main(["--reduced"])
    out = capsys.readouterr().out
    assert out.count("PASS") + out.count("FAIL") == len(_rows()) + 1  # + the summary line


def test_seeds_print_each_seed_as_its_own_run(capsys):
    # --seeds K1 K2: each column is what --seed K prints (the scene and Doppler rows, which
    # do not depend on the object seed, measured once), per-seed totals, never-passing rows
    table = seeds_rows([0, 7], reduced=True)
    alone = calibration_rows(reduced=True, seed=7)
    assert [r.name for r in table[1]] == [r.name for r in alone]
    assert [r.simulated for r in table[1]] == pytest.approx([r.simulated for r in alone],
                                                            nan_ok=True)
    assert [r.simulated for r in table[0]] == pytest.approx([r.simulated for r in _rows()],
                                                            nan_ok=True)
    assert main(["--reduced", "--seeds", "0", "7"]) == 1  # rows fail (issue 10)
    out = capsys.readouterr().out
    n0, n7 = sum(r.passed for r in _rows()), sum(r.passed for r in alone)
    assert f"rows passed per seed: {n0} {n7} = {n0 + n7} of {2 * len(alone)}" in out
    never = [r.name for r, q in zip(_rows(), alone, strict=True) if not r.passed and not q.passed]
    assert f"failing on every seed ({len(never)}): " in out
    assert all(name in out.splitlines()[-1] for name in never)
    for argv, msg in ((["--seed", "1", "--seeds", "2"], "exclude each other"),
                      (["--seeds", "3", "3"], "distinct"), (["--seeds", "-1"], ">= 0")):
        with pytest.raises(SystemExit):
            main(["--reduced", *argv])
        assert msg in capsys.readouterr().err


def _hand_rows() -> list[Row]:
    """Every object row at its target (in band), in object_rows' order, but the car at 40 m
    (4.8 against 2.8: above 3.5) and the pedestrian's RCS at 1 m (-17.06 against -16, in
    band); then a scene row outside its band and the false-alarm share inside."""
    rows = []
    for name, counts in COUNT_TARGET.items():
        for i, b in enumerate((1, 3, 5, 10, 20, 40)):
            n = 4.8 if (name, b) == ("car", 40) else counts[i]
            rows.append(Row(f"{name} detections/scan at {b} m", n, counts[i],
                            0.75 * counts[i], 1.25 * counts[i], 10))
            if name in RCS_TARGET:
                t = RCS_TARGET[name][i]
                m = -17.06 if (name, b) == ("pedestrian", 1) else t
                rows.append(Row(f"{name} RCS mean at {b} m (dBsm)", m, t, t - 2.5, t + 2.5, 10))
    rows.append(Row("scene detections/scan, ego standing", 70.9, 95.0, 71.25, 118.75, 100))
    rows.append(Row("noise false-alarm share of a scan", 0.0309, (0.015, 0.035), 0.015, 0.035, 1))
    return rows


def test_markdown_tables_read_by_hand():
    lines = markdown(_hand_rows()).splitlines()
    assert lines[0] == "| class, quantity \\ r (m) | 1 | 3 | 5 | 10 | 20 | 40 |"
    assert lines[1] == "|---|---|---|---|---|---|---|"
    assert lines[2] == ("| pedestrian, detections per scan | 2.2 / 2.2 | 2.7 / 2.7 | 2.6 / 2.6 | "
                        "2.2 / 2.2 | 1.9 / 1.9 | 1.6 / 1.6 |")
    assert lines[3] == ("| pedestrian, RCS mean per detection (dBsm) | \u221217.1 / \u221216.0 | "
                        "\u221212.0 / \u221212.0 | \u221210.0 / \u221210.0 | "
                        "\u22124.5 / \u22124.5 | \u22123.5 / \u22123.5 | "
                        "\u22121.5 / \u22121.5 |")
    car = [x for x in lines if x.startswith("| car, detections")]
    assert car == ["| car, detections per scan | 12.7 / 12.7 | 10.5 / 10.5 | 9.7 / 9.7 | "
                   "6.5 / 6.5 | 4.3 / 4.3 | 4.8 \u2717 / 2.8 |"]
    rcs = [x for x in lines if x.startswith("| car, RCS")][0]
    assert rcs.endswith("| +7.0 / +7.0 | +12.0 / +12.0 |")
    # 5 classes' counts + 2 RCS rows, then the other rows with their bands
    assert len([x for x in lines[2:] if x.startswith("| ") and " / " in x]) == 7
    assert lines[-2:] == ["| scene detections/scan, ego standing | 70.9 \u2717 | 95.0 | "
                          "[71.2, 118.8] |",
                          "| noise false-alarm share of a scan | 0.0309 | 0.015-0.035 | "
                          "[0.015, 0.035] |"]


def test_markdown_needs_every_object_row():
    rows = [r for r in _hand_rows() if r.name != "car RCS mean at 20 m (dBsm)"]
    with pytest.raises(ValueError, match="^markdown: no row 'car RCS mean at 20 m \\(dBsm\\)'$"):
        markdown(rows)


def test_cli_markdown_prints_the_tables(capsys):
    assert main(["--reduced", "--markdown"]) == 1  # rows fail (issue 10)
    out = capsys.readouterr().out
    assert out.startswith("| class, quantity \\ r (m) | 1 | 3 | 5 | 10 | 20 | 40 |\n")
    assert out.count("| scene detections/scan") == 2
    assert out.splitlines()[-1] == f"{sum(r.passed for r in _rows())} of {len(_rows())} rows PASS"
    with pytest.raises(SystemExit):
        main(["--reduced", "--markdown", "--seeds", "0", "1"])
    assert "excludes --seeds" in capsys.readouterr().err


def test_object_rows_draw_from_seed_plus_class_index():
    # the first class's rows with seed 5 are the ones of its samples drawn from generator 5
    rows = object_rows(6, 1, seed=5)
    samples = object_samples("pedestrian", 6, 1, seed=5)
    first = [r for r in rows if r.name.startswith("pedestrian detections")][0]
    sel = [s for s in samples if abs(s[0] - 1.0) <= 0.5]
    assert first.n == len(sel)
    if sel:
        assert first.simulated == pytest.approx(sum(s[1] for s in sel) / len(sel))
    again = object_samples("pedestrian", 6, 1, seed=5)
    assert [(a[0], a[1]) for a in again] == [(b[0], b[1]) for b in samples]


@pytest.mark.parametrize("kw", [{"seed": -1}, {"seed": 1.5}, {"worlds": 0}, {"worlds": True}])
def test_calibration_rows_reject_bad_sampling_options(kw):
    with pytest.raises(ValueError, match="must be an int"):
        calibration_rows(reduced=True, **kw)


def test_radar_settings_parse_by_field_type():
    assert radar_params([]) is None
    rp = radar_params(["peak_merge=True", "peak_cells=3", "snr_ref_db=9", "micro_doppler=False"])
    assert (rp.peak_merge, rp.peak_cells, rp.snr_ref_db, rp.micro_doppler) == (True, 3, 9.0,
                                                                               False)
    assert isinstance(rp.peak_cells, int) and isinstance(rp.snr_ref_db, float)
    for bad in ("peak_merge=1", "peak_cells=2.5", "nope=1", "peak_merge", "mountings=()"):
        with pytest.raises(ValueError, match="--radar"):
            radar_params([bad])


def test_cli_rejects_bad_sampling_options(capsys):
    with pytest.raises(SystemExit):
        main(["--worlds", "0"])
    assert "worlds must be an int >= 1" in capsys.readouterr().err


def _path_heading(vru) -> float:
    (x0, y0), (x1, y1) = vru.waypoints
    return math.atan2(y1 - y0, x1 - x0)


def _off(h: float, base: float) -> float:
    """|h - base| in degrees, wrapped to [0, 180]."""
    return abs(math.degrees(math.remainder(h - base, 2 * math.pi)))


@pytest.mark.parametrize("q, deg", [
    (0.0, -10.0), (0.2, 0.0), (0.3, 5.0), (0.4, 170.0), (0.6, 180.0),  # parallel: q < 0.8
    (0.8, 80.0), (0.85, 90.0), (0.9, -100.0), (0.95, -90.0)])         # crossing
def test_road_heading_maps_a_uniform_by_hand(q, deg):
    # p = 0.8: [0, 0.4) along the ego, [0.4, 0.8) against it, [0.8, 0.9) +90, [0.9, 1) -90,
    # each part running linearly from -10 to +10 deg
    assert _off(RoadHeadings(0.8).heading(q), math.radians(deg)) == pytest.approx(0, abs=1e-9)


@pytest.mark.parametrize("p", [1.0, 0.8, 0.5, 0.0])
def test_road_headings_fall_in_their_bands_with_share_p(p):
    road = RoadHeadings(p)
    h = [road.heading(q) for q in np.random.default_rng(1).uniform(size=4000)]
    par = [min(_off(x, 0.0), _off(x, math.pi)) <= 10.0 + 1e-9 for x in h]
    cross = [min(_off(x, math.pi / 2), _off(x, -math.pi / 2)) <= 10.0 + 1e-9 for x in h]
    assert all(a != b for a, b in zip(par, cross, strict=True))  # each in exactly one band
    sd = math.sqrt(p * (1 - p) / len(h))
    assert abs(sum(par) / len(h) - p) <= 4 * sd + 1e-12
    # both directions of each band equally often
    along = sum(_off(x, 0.0) <= 10.0 + 1e-9 for x in h)
    assert abs(along - sum(par) / 2) <= 4 * math.sqrt(len(h) * 0.25) + 1e-9


@pytest.mark.parametrize("kw, err", [({"parallel": "0.8"}, TypeError),
                                     ({"parallel": True}, TypeError),
                                     ({"parallel": 1.5}, ValueError),
                                     ({"parallel": -0.1}, ValueError),
                                     ({"spread_deg": 45.0}, ValueError)])
def test_road_headings_are_validated(kw, err):
    with pytest.raises(err, match="RoadHeadings"):
        RoadHeadings(**kw)


def test_road_placement_keeps_the_random_draws_but_the_heading():
    # the same generator state: the same position and speed, one draw each, and the road
    # heading is the map of the random one's uniform; the world's actor drives that heading
    road = RoadHeadings(0.5)
    for seed in range(20):
        a = _placed(CAR, 5.0, 10.0, np.random.default_rng(seed))
        rng = np.random.default_rng(seed)
        b = _placed(CAR, 5.0, 10.0, rng, road)
        assert rng.uniform() == np.random.default_rng(seed).uniform(size=3)[2]
        mid = lambda v: np.mean(v.waypoints, axis=0)  # noqa: E731
        assert mid(a) == pytest.approx(mid(b), abs=1e-12)
        assert a.path_length == pytest.approx(b.path_length)
        q = (_path_heading(a) + math.pi) / (2 * math.pi)
        assert _off(_path_heading(b), road.heading(q)) == pytest.approx(0.0, abs=1e-7)
    st = _bare([b], seed=1).vru_states(0.0)
    assert _off(float(st.heading[0]), _path_heading(b)) == pytest.approx(0.0, abs=1e-6)


def test_road_headings_leave_the_other_classes_alone():
    road = RoadHeadings(1.0)
    a = object_samples("pedestrian", 6, 1, seed=2)
    b = object_samples("pedestrian", 6, 1, seed=2, road=road)
    assert [(x[0], x[1]) for x in a] == [(y[0], y[1]) for y in b]


def test_calibration_rows_reject_a_bad_road_option():
    with pytest.raises(TypeError, match="RoadHeadings"):
        calibration_rows(reduced=True, road=0.8)


@pytest.mark.parametrize("argv, msg", [(["--parallel", "0.5"], "--parallel needs --headings road"),
                                       (["--headings", "road", "--parallel", "2"],
                                        "parallel must be in [0, 1]")])
def test_cli_rejects_bad_heading_options(capsys, argv, msg):
    with pytest.raises(SystemExit):
        main(argv)
    assert msg in capsys.readouterr().err


def test_ego_speed_drives_the_moving_scene_only():
    # 10 steps of 0.1 s at constant speed: 5 m at 5 m/s, 2 m at the lot's own 2 m/s
    for v, dx in ((None, 2.0), (5.0, 5.0)):
        w = scene_world(0, "moving", ego_speed=v)
        x0 = w.ego.x
        for _ in range(10):
            w.step(0.0, 0.0)
        assert w.ego.x - x0 == pytest.approx(dx)
    assert scene_world(0, "standing", ego_speed=5.0).ego.v == 0.0


@pytest.mark.parametrize("v, err", [(0.0, ValueError), (-1.0, ValueError), (8.5, ValueError),
                                    ("7", TypeError), (True, TypeError)])
def test_ego_speed_is_validated(v, err):
    with pytest.raises(err, match="ego_speed"):
        scene_world(0, "moving", ego_speed=v)
    with pytest.raises(err, match="ego_speed"):
        calibration_rows(reduced=True, ego_speed=v)


def test_cli_rejects_a_bad_ego_speed(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--reduced", "--ego-speed", "9"])
    assert e.value.code == 2
    assert "ego_speed must be in (0, 8] m/s" in capsys.readouterr().err


@pytest.mark.parametrize("lots", [0, -2, 1.5, True])
def test_scene_lots_are_validated(lots):
    with pytest.raises(ValueError, match="lots must be an int >= 1"):
        calibration_rows(reduced=True, lots=lots)


def test_scene_rows_count_every_scan_of_the_lots_asked_for():
    # one lot of 15 steps (the reduced run's) against two: the scans double, give or take
    # the sensors' staggered cycles (4 sensors, 73.5 ms +- 3 %, 0.1 s steps)
    one = {r.name: r for r in calibration_rows(reduced=True, worlds=1)}
    two = {r.name: r for r in calibration_rows(reduced=True, worlds=1, lots=2)}
    for mode in ("standing", "moving"):
        name = f"scene detections/scan, ego {mode}"
        assert abs(two[name].n - 2 * one[name].n) <= 8


def test_scans_with_the_object_through_the_ego_are_not_measured(monkeypatch):
    # a car standing with its rear 0.55 m into the ego's bonnet (ego box x <= 3.8 m, the car
    # 3.25-7.75 m, its left flank in the front-left sensor's view: the radar sees it) is no
    # scene RadarScenes can contain: no scan of it is measured; the same car 10 m ahead of
    # the front-left sensor is
    import sim.calibration as cal

    def parked_at(x, y):
        return lambda kind, speed, dist, rng, road=None: cal.VRU(
            kind, ((x, y), (x + 1.0, y)), cal.SpeedProfile((0.0,), (0.0,)))

    monkeypatch.setattr(cal, "_placed", parked_at(5.5, -0.5))
    assert object_samples("car", 2, 2) == []
    monkeypatch.setattr(cal, "_placed", parked_at(13.9, 5.0))
    assert len(object_samples("car", 2, 2)) > 0
