"""Threshold lowering at the radar inside the stack's regions (SPEC 14.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_fixtures import bare_world, standing

from sim import RadarParams, TargetClass, detection_probability
from sim.cfar_lift import ThresholdLift
from sim.radar.clutter import lifted_false_alarms
from sim.radar.receiver import D_COLS, D_POW, D_R

YAW = -0.436185662  # boresight of sensor 2, mounted at (3.86, -0.70)
XY = (3.86 + 15 * math.cos(YAW), -0.70 + 15 * math.sin(YAW))
DOT = TargetClass("dot", 7, 0.2, 0.2, 0.5, -8.0, 0.0, (-8.0, -8.0), 1, spacing=1.0,
                  z_range=(0.5, 0.5))
RP = RadarParams(ground_rate=0.0, n_range_cells=1, n_doppler_cells=1, interference_db=20.0,
                 scatter_spread_db=0.0, ghost_prob=0.0, pn_range=0.0)  # thermal floor only


def hit_rate(lift_db: float, disc_r: float = 1.0, scans: int = 300) -> tuple[float, int]:
    w = bare_world([standing(DOT, *XY, facing=(math.cos(YAW), math.sin(YAW)))], radar=RP,
                   seed=9)
    w.set_threshold_lift(np.array([[XY[0], XY[1], disc_r]]), lift_db)
    hits = []
    while len(hits) < scans:
        hits += [int((s.actor == 0).sum()) for s in w.step(0.0, 0.0).scans if s.sensor == 2]
    return float(np.mean(hits)), len(hits)


def test_a_lifted_disc_detects_at_the_lowered_thresholds_closed_form_rate():
    # the one-scatterer dot of test_radar, 20 dB interference; Swerling I with the threshold
    # T = -ln Pfa lowered by 3 dB is the closed form at Pfa' = exp(-T 10^-0.3)
    snr_db = RP.snr_ref_db - 8.0 + 10 * math.log10(0.5) + 40 * math.log10(100 / 15) - 20.0
    pfa_low = math.exp(math.log(1e-4) * 10 ** -0.3)
    for lift, pfa in ((0.0, 1e-4), (3.0, pfa_low)):
        rate, n = hit_rate(lift)
        expected = float(detection_probability(snr_db, pfa, 1))
        assert rate == pytest.approx(expected, abs=3 * math.sqrt(0.25 / n)), lift
    assert float(detection_probability(snr_db, pfa_low, 1)) > \
        float(detection_probability(snr_db, 1e-4, 1)) + 0.1  # beyond 3 sigma: told apart
    rate, n = hit_rate(3.0, disc_r=0.0)  # a disc that misses the target changes nothing
    assert rate == pytest.approx(float(detection_probability(snr_db, 1e-4, 1)),
                                 abs=3 * math.sqrt(0.25 / n))


def test_extra_false_alarms_follow_the_lowered_threshold():
    P = RadarParams()._packed
    thr, n_cells = -math.log(RadarParams().pfa), RadarParams().n_cells
    low = thr * 10 ** -0.3
    rate = n_cells * (math.exp(-low) - math.exp(-thr))
    rng = np.random.default_rng(0)
    D = np.zeros((200_000, D_COLS))
    nd, scans = 0, 300
    big = np.array([[0.0, 0.0, 500.0]])  # covers the whole field
    for s in range(scans):
        nd = lifted_false_alarms(D, nd, float(s), 0.0, 0.0, 0.0, big, 10 ** -0.3, P, rng)
    assert nd / scans == pytest.approx(rate, abs=4 * math.sqrt(rate / scans))
    pw = D[:nd, D_POW]
    assert pw.min() >= low and pw.max() <= thr
    d = thr - low  # the truncated exponential's mean excess over T'
    assert (pw - low).mean() == pytest.approx(1 - d * math.exp(-d) / (1 - math.exp(-d)),
                                              abs=0.02)
    # a small disc at 20 m keeps the share of the uniform (range, azimuth) field it covers
    nd2 = 0
    small = np.array([[20.0, 0.0, 1.0]])
    for s in range(scans):
        nd2 = lifted_false_alarms(D, nd2, float(s), 0.0, 0.0, 0.0, small, 10 ** -0.3, P, rng)
    rp = RadarParams()
    share = math.pi / ((rp.max_range - rp.min_range) * 2 * math.radians(rp.fov_deg) * 20.0)
    assert nd2 / scans == pytest.approx(rate * share, rel=0.3)
    assert np.all(np.abs(D[:nd2, D_R] - 20.0) <= 1.0)
    # no discs or no lift: nothing drawn
    state = rng.bit_generator.state
    assert lifted_false_alarms(D, 0, 0.0, 0.0, 0.0, 0.0, np.zeros((0, 3)), 0.5, P, rng) == 0
    assert lifted_false_alarms(D, 0, 0.0, 0.0, 0.0, 0.0, big, 1.0, P, rng) == 0
    assert rng.bit_generator.state == state


def test_no_lift_or_no_disc_is_the_default_stream_bit_for_bit():
    def scans(setup):
        w = bare_world([standing(DOT, 12.0, 0.5)], seed=3)
        setup(w)
        out = []
        for _ in range(6):
            out += w.step(0.3, 0.0).scans
        return [(s.x_cc.tobytes(), s.rcs.tobytes(), s.vr.tobytes()) for s in out]

    default = scans(lambda w: None)
    assert scans(lambda w: w.set_threshold_lift(np.array([[12.0, 0.5, 2.0]]), 0.0)) == default
    assert scans(lambda w: w.set_threshold_lift(np.zeros((0, 3)), 3.0)) == default
    assert scans(lambda w: w.set_threshold_lift(np.array([[12.0, 0.5, 2.0]]), 3.0)) != default


def test_bad_lift():
    with pytest.raises(ValueError, match="lift_db"):
        ThresholdLift(np.zeros((0, 3)), -1.0)
    with pytest.raises(ValueError, match="r >= 0"):
        ThresholdLift(np.array([[0.0, 0.0, -1.0]]), 1.0)
