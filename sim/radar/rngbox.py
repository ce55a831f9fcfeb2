"""A numpy Generator handed to the compiled kernels cheaply.

numba unboxes a ``np.random.Generator`` argument anew at every call: a type lookup and three
``ctypes.cast`` of the bit generator's function pointers, ≈ 25 µs on the reference machine,
more than a short scan's physics. :class:`RngBox` holds the unboxed generator once (a
numba structref, unboxed by a pointer read); the kernels draw through ``box.rng``, which is
the same generator: same bit-generator state in memory, so draws from Python and from the
kernels interleave exactly as with the Generator passed itself.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba.core import types
from numba.experimental import structref


@structref.register
class RngBoxType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class RngBox(structref.StructRefProxy):
    """Holds one Generator (and keeps it alive) for the kernels: ``box.rng`` inside them."""


structref.define_proxy(RngBox, RngBoxType, ["rng"])


@nb.njit(cache=True)
def _make(rng):
    return RngBox(rng)


_last: tuple[np.random.Generator, RngBox] | None = None


def rng_box(rng: np.random.Generator) -> RngBox:
    """The box of ``rng``, made once for the generator used last (a world's radar stream
    is drawn from scan after scan; a new generator replaces the box kept)."""
    global _last
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy Generator, not {type(rng).__name__}")
    last = _last
    if last is None or last[0] is not rng:
        last = _last = (rng, _make(rng))
    return last[1]
