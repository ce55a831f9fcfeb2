"""Helpers that build small worlds by hand for the sim tests."""

from __future__ import annotations

from sim import VRU, EgoSpec, LotLayout, RadarParams, Scenario, SpeedProfile, World

#: A profile whose start is far beyond any test: the actor stands at its first waypoint.
STANDING = SpeedProfile((1e6,), (0.0,))


def standing(kind, x: float, y: float, facing: tuple[float, float] = (0.0, 1.0),
             track_id: str = "") -> VRU:
    """A VRU standing at (x, y), its heading along ``facing``."""
    return VRU(kind, ((x, y), (x + facing[0], y + facing[1])), STANDING, track_id)


def bare_world(vrus=(), *, ego=(0.0, 0.0, 0.0, 0.0), radar: RadarParams | None = None,
               parked=(), statics=(), seed: int = 0, ego_spec: EgoSpec | None = None,
               **kw) -> World:
    """No walls, no parked cars unless ``parked`` spot indices or ``statics`` are given."""
    layout = LotLayout(walls=False, furniture=False)
    sc = Scenario(layout=layout, ego=ego_spec or EgoSpec(), ego_start=ego, vrus=tuple(vrus),
                  parked_spots=tuple(parked),
                  parked_jitter=(0.0, 0.0), statics=tuple(statics), radar=radar)
    return World(sc, seed=seed, **kw)
