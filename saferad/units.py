"""Unit conversions used across the project (one definition each)."""

#: km/h per m/s: ``v_mps * KMH_PER_MPS`` is km/h, ``v_kmh / KMH_PER_MPS`` is m/s.
KMH_PER_MPS = 3.6
