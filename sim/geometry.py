"""Vectorised planar geometry on oriented rectangles (boxes) and rigid transforms.

A box is given by its centre ``(cx, cy)`` (m), heading ``h`` (rad, CCW from +x) and half
extents ``a`` (along the heading) and ``b`` (across), all broadcastable arrays. Nothing here
builds a Python object per box: every function works on whole arrays at once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from saferad.frames import wrap_angle  # noqa: F401  (the one definition; sim.radar imports it here)

Box = tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike, ArrayLike]


def box_corners(cx: ArrayLike, cy: ArrayLike, h: ArrayLike, a: ArrayLike, b: ArrayLike
                ) -> np.ndarray:
    """Corners of boxes, shape ``(..., 4, 2)``, counter-clockwise from rear-right, m."""
    cx, cy, h, a, b = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (cx, cy, h, a, b)))
    c, s = np.cos(h), np.sin(h)
    lx = np.stack([-a, a, a, -a], axis=-1)
    ly = np.stack([-b, -b, b, b], axis=-1)
    out = np.empty(cx.shape + (4, 2))
    out[..., 0] = cx[..., None] + c[..., None] * lx - s[..., None] * ly
    out[..., 1] = cy[..., None] + s[..., None] * lx + c[..., None] * ly
    return out


def boxes_overlap(box1: Box, box2: Box) -> np.ndarray:
    """Whether boxes overlap (touching counts), by the separating-axis theorem.

    ``box1`` and ``box2`` are ``(cx, cy, h, a, b)`` tuples of broadcastable arrays; the result
    has their broadcast shape.
    """
    cx1, cy1, h1, a1, b1 = (np.asarray(v, dtype=float) for v in box1)
    cx2, cy2, h2, a2, b2 = (np.asarray(v, dtype=float) for v in box2)
    dx, dy = cx2 - cx1, cy2 - cy1
    c1, s1, c2, s2 = np.cos(h1), np.sin(h1), np.cos(h2), np.sin(h2)
    # |cos| of the angles between the four axes; exact for rectangles.
    cc = np.abs(c1 * c2 + s1 * s2)  # u1.u2 = n1.n2
    cs = np.abs(-c1 * s2 + s1 * c2)  # u1.n2 = n1.u2 (up to sign)
    sep = np.zeros(np.broadcast(dx, a1, a2).shape, dtype=bool)
    # axis u1
    sep |= np.abs(dx * c1 + dy * s1) > a1 + a2 * cc + b2 * cs
    # axis n1
    sep |= np.abs(-dx * s1 + dy * c1) > b1 + a2 * cs + b2 * cc
    # axis u2
    sep |= np.abs(dx * c2 + dy * s2) > a2 + a1 * cc + b1 * cs
    # axis n2
    sep |= np.abs(-dx * s2 + dy * c2) > b2 + a1 * cs + b1 * cc
    return ~sep


def _point_segment_dist(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray,
                        bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    ex, ey = bx - ax, by - ay
    den = ex * ex + ey * ey
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


def box_distance(box1: Box, box2: Box) -> np.ndarray:
    """Euclidean distance between boxes (0 where they overlap), broadcast shape, m.

    For disjoint convex polygons the distance is attained between a vertex of one and an
    edge of the other, so the minimum over the 2 x 16 vertex-edge pairs is exact.
    """
    k1 = box_corners(*box1)
    k2 = box_corners(*box2)
    k1, k2 = np.broadcast_arrays(k1, k2)
    best = None
    for p, q in ((k1, k2), (k2, k1)):
        px, py = p[..., :, None, 0], p[..., :, None, 1]
        ax, ay = q[..., None, :, 0], q[..., None, :, 1]
        bx, by = np.roll(q, -1, axis=-2)[..., None, :, 0], np.roll(q, -1, axis=-2)[..., None, :, 1]
        d = _point_segment_dist(px, py, ax, ay, bx, by).min(axis=(-1, -2))
        best = d if best is None else np.minimum(best, d)
    return np.where(boxes_overlap(box1, box2), 0.0, best)


def segment_hits_box(sx: ArrayLike, sy: ArrayLike, px: ArrayLike, py: ArrayLike, box: Box,
                     t_max: float = 1.0 - 1e-9) -> np.ndarray:
    """Whether the segment from ``s`` to ``p`` passes through a box before parameter ``t_max``.

    Slab test in the box frame; all arguments broadcast. Used for line-of-sight occlusion.
    """
    cx, cy, h, a, b = box
    c, s = np.cos(h), np.sin(h)
    # sensor and target point in the box frame
    rx, ry = sx - cx, sy - cy
    ux, uy = c * rx + s * ry, -s * rx + c * ry
    qx, qy = px - cx, py - cy
    dx = c * qx + s * qy - ux
    dy = -s * qx + c * qy - uy
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_x, inv_y = 1.0 / dx, 1.0 / dy
        t1x, t2x = (-a - ux) * inv_x, (a - ux) * inv_x
        t1y, t2y = (-b - uy) * inv_y, (b - uy) * inv_y
    # a zero direction component: inside the slab for all t, or never
    inside_x = np.abs(ux) <= a
    inside_y = np.abs(uy) <= b
    lo_x = np.where(dx == 0, np.where(inside_x, -np.inf, np.inf), np.minimum(t1x, t2x))
    hi_x = np.where(dx == 0, np.where(inside_x, np.inf, -np.inf), np.maximum(t1x, t2x))
    lo_y = np.where(dy == 0, np.where(inside_y, -np.inf, np.inf), np.minimum(t1y, t2y))
    hi_y = np.where(dy == 0, np.where(inside_y, np.inf, -np.inf), np.maximum(t1y, t2y))
    t_in = np.maximum(lo_x, lo_y)
    t_out = np.minimum(hi_x, hi_y)
    return (t_in <= t_out) & (t_out >= 0.0) & (t_in < t_max)
