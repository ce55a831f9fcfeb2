"""Disc membership for the threshold lowering of SPEC 14.5 (see :mod:`sim.cfar_lift`)."""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True)
def in_discs(x, y, discs):
    """Whether world ``(x, y)`` lies in one of the discs ``(M, 3)`` ``(x, y, r)`` (inclusive)."""
    for m in range(discs.shape[0]):
        dx = x - discs[m, 0]
        dy = y - discs[m, 1]
        if dx * dx + dy * dy <= discs[m, 2] * discs[m, 2]:
            return True
    return False
