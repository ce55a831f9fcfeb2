"""The radar kernels' generator box draws the generator's own stream."""

import numba as nb
import numpy as np
import pytest

from sim.radar.rngbox import rng_box


@nb.njit
def _draws(box, n):
    out = np.empty(n)
    for i in range(n):
        out[i] = box.rng.standard_normal() + box.rng.poisson(3.0)
    return out


def test_box_draws_interleave_with_python_as_the_generator_itself():
    boxed, plain = np.random.default_rng(7), np.random.default_rng(7)
    got = np.concatenate([_draws(rng_box(boxed), 5), boxed.random(3), _draws(rng_box(boxed), 4)])
    want = np.array([plain.standard_normal() + plain.poisson(3.0) for _ in range(5)]
                    + list(plain.random(3))
                    + [plain.standard_normal() + plain.poisson(3.0) for _ in range(4)])
    np.testing.assert_array_equal(got, want)
    assert boxed.bit_generator.state == plain.bit_generator.state


def test_box_is_kept_for_the_last_generator_and_replaced_for_a_new_one():
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    box_a = rng_box(a)
    assert rng_box(a) is box_a
    assert rng_box(b) is not box_a
    np.testing.assert_array_equal(_draws(rng_box(b), 3), _draws(rng_box(a), 3))


def test_box_wants_a_generator():
    with pytest.raises(TypeError, match="numpy Generator"):
        rng_box(np.random.RandomState(0))
