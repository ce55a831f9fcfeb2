"""Fixtures for the sim tests; headless rendering set up before pygame is imported."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("MPLBACKEND", "Agg")

from sim import RadarParams  # noqa: E402


@pytest.fixture
def quiet_radar() -> RadarParams:
    """Radar without ground returns or noise false alarms (targets only)."""
    return RadarParams(ground_rate=0.0, pfa=1e-4, n_range_cells=1, n_doppler_cells=1)
