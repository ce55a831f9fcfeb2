"""The episode hands the scenario's ego geometry to the perception and the planner: a wider
ego widens SAFERad's drive tube and the planner's obstacle tube (issue 9's latent bug)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from saferad.radarscenes import Label
from saferad.vehicle import VehicleGeometry
from scenarios import run_episode
from scenarios.catalogue import LANE_Y, X_IMPACT, build_scenario
from sim import PEDESTRIAN, VRU, EgoSpec, SpeedProfile

WIDE = VehicleGeometry(width=2.6)


def _setups():
    """A pedestrian standing beside the lane: its near edge 1.5 m from the lane centre
    (centre 1.75 m, half length 0.25 m across the lane). The default ego's obstacle tube
    reaches 1.9 / 2 + 0.3 = 1.25 m, the wide ego's 2.6 / 2 + 0.3 = 1.6 m; neither body
    (0.95 / 1.3 m) touches it."""
    base = build_scenario("stationary_ped", {"occupancy": 0.0}, 0)
    y = LANE_Y + 1.75
    ped = VRU(PEDESTRIAN, ((X_IMPACT, y), (X_IMPACT, y + 0.5)), SpeedProfile((0.0,), (0.0,)))
    narrow = replace(base, world=replace(base.world, vrus=(ped,)))
    wide = replace(narrow, world=replace(narrow.world, ego=EgoSpec(geometry=WIDE)))
    return narrow, wide


def test_the_planner_obstacle_tube_follows_the_scenario_ego():
    narrow, wide = _setups()
    a = run_episode(narrow, "oracle", "brake", 0)
    b = run_episode(wide, "oracle", "brake", 0)
    assert not a.contact and not b.contact
    assert a.brake_events == 0  # 1.5 m > 1.25 m: outside the default tube
    assert b.brake_events >= 1  # 1.5 m < 1.6 m: inside the wide ego's tube


def test_the_saferad_drive_tube_follows_the_scenario_ego():
    narrow, wide = _setups()
    a = run_episode(narrow, "saferad@-10", "brake", 0, trace=True)
    b = run_episode(wide, "saferad@-10", "brake", 0, trace=True)
    # cycles with the same ego pose and plan (before any braking) see the same cloud; the
    # tube half width w = W/2 + 0.1 m is 1.05 m for the default ego, 1.4 m for the wide one
    compared = 0
    for ra, rb in zip(a.trace, b.trace, strict=False):
        if ra.ego_pose != rb.ego_pose or ra.braking or rb.braking:
            break
        assert np.array_equal(ra.cloud.x, rb.cloud.x)
        ped = np.asarray(ra.cloud.label) == Label.PEDESTRIAN
        if not ped.any():
            continue
        ta, tb = ra.result.criticality, rb.result.criticality
        assert ta is not None and tb is not None
        assert np.all(rb.result.crit[ped] >= ra.result.crit[ped])
        compared += int(np.any(rb.result.crit[ped] > ra.result.crit[ped]))
    assert compared > 0
