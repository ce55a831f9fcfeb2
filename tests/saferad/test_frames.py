"""Frame helpers against their numpy definitions."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from saferad.frames import unwrap_angles, wrap_angle, wrap_angle_kernel


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(st.floats(-20.0, 20.0),
                          st.sampled_from([0.0, math.pi, -math.pi, 2 * math.pi, 3.0, -3.0])),
                min_size=0, max_size=20))
def test_unwrap_angles_is_numpys_unwrap_bit_for_bit(a):
    got = np.array(unwrap_angles(a))
    ref = np.unwrap(np.array(a, dtype=float))
    assert got.tobytes() == ref.tobytes()


def test_unwrap_angles_by_hand():
    # a jump of -1.9 pi is taken back by 2 pi; one of exactly +pi is not (|dd| < pi fails,
    # the wrapped jump is +pi: no correction)
    out = unwrap_angles([0.0, -1.9 * math.pi])
    assert out[0] == 0.0 and math.isclose(out[1], 0.1 * math.pi, abs_tol=1e-12)
    assert unwrap_angles([0.0, math.pi]) == [0.0, math.pi]
    assert unwrap_angles([]) == []


@settings(max_examples=200, deadline=None)
@given(st.floats(-40.0, 40.0))
def test_wrap_angle_kernel_is_the_float_modulo_bit_for_bit(a):
    # the compiled scalar (the radar's azimuths) and the array function are one definition
    for x in (a, math.pi, -math.pi, 3 * math.pi, math.nextafter(math.pi, 0.0), -0.0):
        ref = (x + math.pi) % (2.0 * math.pi) - math.pi
        got = wrap_angle_kernel(x)
        assert math.copysign(1.0, got) == math.copysign(1.0, ref) and got == ref
        assert np.float64(got).tobytes() == np.asarray(wrap_angle(x)).tobytes()
