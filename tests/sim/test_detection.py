"""The closed-form Pd against published values, its limits, and the receiver's Monte Carlo."""

from __future__ import annotations

import numpy as np
import pytest

from sim.detection import monte_carlo_pd
from sim.radar import detection_probability


@pytest.mark.parametrize(("swerling", "snr_db", "pfa"), [
    # required SNR for Pd = 0.9 from the radar-model notes' table (section 2)
    (0, 11.8, 1e-4), (1, 19.4, 1e-4), (3, 15.6, 1e-4),
    (0, 13.2, 1e-6), (1, 21.1, 1e-6), (3, 17.3, 1e-6),
])
def test_closed_form_reproduces_the_published_table(swerling, snr_db, pfa):
    assert detection_probability(snr_db, pfa, swerling) == pytest.approx(0.9, abs=0.01)


def test_closed_form_limits():
    # no signal: Pd -> Pfa; huge signal: Pd -> 1; Pd increases with SNR
    for sw in (0, 1, 3):
        assert detection_probability(-60.0, 1e-3, sw) == pytest.approx(1e-3, rel=1e-3)
        assert detection_probability(60.0, 1e-3, sw) == pytest.approx(1.0, abs=1e-5)
        pd = detection_probability(np.linspace(-5, 30, 50), 1e-4, sw)
        assert np.all(np.diff(pd) >= 0) and pd[-1] > 0.99 > 0.01 > pd[0]
    # Swerling I is Pfa ** (1 / (1 + SNR)): 10 dB -> 1e-4 ** (1/11)
    assert detection_probability(10.0, 1e-4, 1) == pytest.approx(1e-4 ** (1 / 11))


@pytest.mark.parametrize("swerling", [0, 1, 3])
def test_monte_carlo_receiver_matches_closed_form(swerling):
    rng = np.random.default_rng(11)
    grid = np.arange(0.0, 27.0, 3.0)
    for snr_db in grid:
        mc = monte_carlo_pd(float(snr_db), 1e-4, swerling, 20000, rng)
        assert mc == pytest.approx(float(detection_probability(snr_db, 1e-4, swerling)),
                                   abs=0.02), snr_db


def test_detection_probability_rejects_bad_arguments():
    with pytest.raises(ValueError, match=r"pfa must be in \(0, 1\), got 2.0"):
        detection_probability(10.0, 2.0, 1)
    with pytest.raises(ValueError, match="swerling must be 0, 1 or 3"):
        detection_probability(10.0, 1e-4, 2)


