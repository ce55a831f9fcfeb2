"""Threshold lowering at the radar inside the stack's regions (SPEC 14.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_fixtures import bare_world, standing

from sim import RadarParams, TargetClass, detection_probability
from sim.cfar_lift import ThresholdLift

DOT = TargetClass("dot", 7, 0.2, 0.2, 1.75, -8.0, 0.0, (-8.0, -8.0), 1, 1.0)
YAW = -0.436185662  # boresight of sensor 2, mounted at (3.86, -0.70)
DOT_XY = (3.86 + 60 * math.cos(YAW), -0.70 + 60 * math.sin(YAW))


def hit_rate(lift_db: float, disc_r: float = 1.0, scans: int = 300) -> tuple[float, int]:
    rp = RadarParams(ground_rate=0.0, n_range_cells=1, n_doppler_cells=1, interference_db=10.0)
    w = bare_world([standing(DOT, *DOT_XY)], radar=rp, seed=9)
    w.set_threshold_lift(np.array([[DOT_XY[0], DOT_XY[1], disc_r]]), lift_db)
    hits = []
    while len(hits) < scans:
        hits += [int((s.actor == 0).sum()) for s in w.step(0.0, 0.0).scans if s.sensor == 2]
    return float(np.mean(hits)), len(hits)


def test_a_lifted_disc_detects_at_the_lowered_thresholds_closed_form_rate():
    # SNR 20.27 - 10 dB interference (see test_radar); Swerling I: Pd = Pfa^(1/(1+snr)),
    # with the threshold T = -ln Pfa lowered by 3 dB: Pfa' = exp(-T 10^-0.3)
    snr_db = 19.4 - 8.0 - 40 * math.log10(0.6) - 10.0
    t_low = -math.log(1e-4) * 10 ** -0.3
    for lift, pfa in ((0.0, 1e-4), (3.0, math.exp(-t_low))):
        rate, n = hit_rate(lift)
        expected = float(detection_probability(snr_db, pfa, 1))
        assert rate == pytest.approx(expected, abs=3 * math.sqrt(0.25 / n)), lift
    assert float(detection_probability(snr_db, math.exp(-t_low), 1)) > \
        float(detection_probability(snr_db, 1e-4, 1)) + 0.2  # the test can tell them apart
    # a disc that misses the target changes nothing there
    rate, n = hit_rate(3.0, disc_r=0.0)
    assert rate == pytest.approx(float(detection_probability(snr_db, 1e-4, 1)),
                                 abs=3 * math.sqrt(0.25 / n))


def test_extra_false_alarms_follow_the_lowered_threshold():
    lift = ThresholdLift(np.array([[0.0, 0.0, 500.0]]), 3.0)  # covers the whole field
    rng = np.random.default_rng(0)
    n_scans, n_cells, thresh = 400, 256 * 128, -math.log(1e-4)
    z = np.zeros(n_scans)
    s, r, az, vr, power = lift.false_alarms(rng, n_scans, n_cells, thresh, (0.2, 100.0),
                                            math.radians(60), 20.0, z, z, z)
    low = thresh * 10 ** -0.3
    rate = n_cells * (math.exp(-low) - math.exp(-thresh))  # about 322 per scan
    assert s.shape[0] / n_scans == pytest.approx(rate, abs=4 * math.sqrt(rate / n_scans))
    assert power.min() >= low and power.max() <= thresh
    # the truncated exponential: mean excess over T' below T
    d = thresh - low
    mean = 1 - d * math.exp(-d) / (1 - math.exp(-d))
    assert (power - low).mean() == pytest.approx(mean, abs=0.01)
    # a small disc keeps the share of the (range, azimuth) field it covers
    small = ThresholdLift(np.array([[20.0, 0.0, 1.0]]), 3.0)
    k = small.false_alarms(np.random.default_rng(1), n_scans, n_cells, thresh, (0.2, 100.0),
                           math.radians(60), 20.0, z, z, z)[0].shape[0]
    share = math.pi / (99.8 * 2 * math.radians(60) * 20.0)  # area / (dr * dAz * range)
    assert k / n_scans == pytest.approx(rate * share, rel=0.25)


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
