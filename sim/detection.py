"""Detection statistics of a square-law receiver: closed-form Pd and its Monte Carlo.

:func:`detection_probability` is the closed form for Swerling 0, I and III targets
(radar-model notes section 2); :func:`draw_received_power` is the per-cycle receiver the
radar actually runs (fluctuating target plus complex Gaussian noise), so the two can be
checked against each other. Also available as ``sim.radar.detection_probability``.
"""

from __future__ import annotations

import math

import numpy as np


def _check_detection_args(pfa: float, swerling: int) -> float:
    if swerling not in (0, 1, 3):
        raise ValueError(f"swerling must be 0, 1 or 3, got {swerling!r}")
    pfa = float(pfa)
    if not 0.0 < pfa < 1.0:
        raise ValueError(f"pfa must be in (0, 1), got {pfa}")
    return -math.log(pfa)


def detection_probability(snr_db, pfa: float, swerling: int) -> np.ndarray:
    """Closed-form single-pulse Pd of a square-law detector (radar-model notes section 2).

    ``snr_db``: mean SNR in dB (array-like); ``pfa`` in (0, 1); ``swerling`` 0 (steady:
    Marcum Q, the non-central chi-square survival function), 1 (``Pfa^(1/(1+SNR))``) or 3
    (``[1 + T (S/2)/(1+S/2)^2] exp(-T/(1+S/2))``), with ``T = -ln Pfa``.
    """
    t = _check_detection_args(pfa, swerling)
    snr = 10.0 ** (np.asarray(snr_db, dtype=float) / 10.0)
    if swerling == 0:
        from scipy import stats  # lazy: scipy.stats costs ~0.5 s of import time

        return stats.ncx2.sf(2.0 * t, 2, 2.0 * snr)
    if swerling == 1:
        return np.exp(-t / (1.0 + snr))
    h = snr / 2.0
    return (1.0 + t * h / (1.0 + h) ** 2) * np.exp(-t / (1.0 + h))


def draw_received_power(snr_lin: np.ndarray, swerling: np.ndarray,
                        rng: np.random.Generator) -> np.ndarray:
    """One cycle of the receiver: ``|sqrt(SNR * F) + n|^2`` in units of the noise power.

    ``F`` is the per-cycle fluctuation (1 for Swerling 0, Exp(1) for I, Gamma(2, 1/2) for
    III), ``n`` unit-power complex Gaussian noise. A detection is ``power > -ln(Pfa)``.
    """
    n = snr_lin.shape[0]
    e = rng.exponential(1.0, size=(2, n))
    fluct = np.where(swerling == 1, e[0], np.where(swerling == 3, 0.5 * (e[0] + e[1]), 1.0))
    g = rng.standard_normal((2, n)) * math.sqrt(0.5)
    amp = np.sqrt(snr_lin * fluct)
    return (amp + g[0]) ** 2 + g[1] ** 2


def monte_carlo_pd(snr_db: float, pfa: float, swerling: int, n: int,
                   rng: np.random.Generator) -> float:
    """Detection rate of :func:`draw_received_power` over ``n`` cycles (for calibration)."""
    t = _check_detection_args(pfa, swerling)
    snr = np.full(n, 10.0 ** (snr_db / 10.0))
    return float(np.mean(draw_received_power(snr, np.full(n, swerling), rng) > t))
