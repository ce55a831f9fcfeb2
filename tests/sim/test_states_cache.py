"""ActorStatesCache: every state it hands out equals a fresh ActorSet.states evaluation at
the same time bit for bit, whichever request filled it (issue 15)."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
from sim_fixtures import bare_world

from saferad import Path
from sim.actors import CYCLIST, PEDESTRIAN, VRU, ActorSet
from sim.truth import ActorStatesCache


def _actors() -> ActorSet:
    a = VRU.walking(PEDESTRIAN, [(0, 0), (5, 5), (9, 0)], 1.3, t_start=1.0, stops=[(3.0, 1.0)])
    b = VRU.walking(CYCLIST, [(20, 1), (-20, 1)], 4.0, accel=1.5)
    return ActorSet([a, b])


def _equal(got, want) -> None:
    for f in fields(want):
        np.testing.assert_array_equal(getattr(got, f.name), getattr(want, f.name),
                                      err_msg=f.name, strict=True)


def test_plan_times_at_and_slices_equal_fresh_states():
    actors = _actors()
    cache = ActorStatesCache(actors)
    for t0 in (0.0, 0.0735, 1.1025, 3.3075, 7.0):
        st = cache.plan_times(t0, 0.2, 16)
        _equal(st, actors.states(t0 + 0.2 * np.arange(16)))
        _equal(cache.at(t0), actors.states(t0))  # scalar time: arrays (A,)
        _equal(cache.plan_times(t0, 0.2, 41), actors.states(t0 + 0.2 * np.arange(41)))
        _equal(cache.plan_times(t0, 0.2, 16), actors.states(t0 + 0.2 * np.arange(16)))
        _equal(cache.plan_times(t0, 0.1, 5), actors.states(t0 + 0.1 * np.arange(5)))


def test_step_times_are_shared_with_the_next_cycle_and_the_scans():
    actors = _actors()
    cache = ActorStatesCache(actors)
    rng = np.random.default_rng(4)
    t0, dt = 0.0, 0.0735
    for _ in range(30):
        t1 = t0 + dt
        sub = t0 + dt * np.arange(1, 11) / 10
        scans = np.sort(rng.uniform(t0, t1, 4))
        grid = np.sort(np.concatenate([sub, scans]), kind="stable")
        _equal(cache.with_next(grid, t1), actors.states(grid))
        _equal(cache.at_times(scans), actors.states(scans))
        _equal(cache.at_times(scans + 1e-6), actors.states(scans + 1e-6))  # not held: fresh
        _equal(cache.at(t1), actors.states(t1))
        _equal(cache.plan_times(t1, 0.2, 16), actors.states(t1 + 0.2 * np.arange(16)))
        t0 = t1


def test_step_times_need_not_be_sorted():
    actors = _actors()
    cache = ActorStatesCache(actors)
    sub = 0.0735 * np.arange(1, 11) / 10
    scans = np.array([0.05, 0.01, 0.07])
    cache.with_next(np.concatenate([sub, scans]), 0.0735)
    _equal(cache.at_times(scans), actors.states(scans))
    _equal(cache.at_times(sub[::-1]), actors.states(sub[::-1]))


def test_no_actors():
    cache = ActorStatesCache(ActorSet([]))
    assert cache.at(1.0).x.shape == (0,)
    assert cache.plan_times(1.0, 0.2, 16).x.shape == (16, 0)


def test_a_world_cycle_evaluates_the_vrus_once(monkeypatch):
    """Ground truth, plan conflicts (15 and 40 states) and the step's contacts and scans of
    one cycle share one ActorSet.states evaluation (after the first cycle)."""
    vru = VRU.walking(PEDESTRIAN, [(8, -4), (8, 4)], 1.2)
    world = bare_world([vru], ego=(0.0, 0.0, 0.0, 2.0), dt=0.0735)
    calls = []
    real = ActorSet.states
    monkeypatch.setattr(ActorSet, "states", lambda self, t: calls.append(1) or real(self, t))

    def plan(n):
        k = np.arange(1, n + 1)
        return Path(np.column_stack([0.4 * k, 0 * k, 2.0 + 0 * k, 0 * k, 0 * k, 0 * k]))

    for cycle in range(12):
        before = len(calls)
        truth = world.ground_truth()
        world.conflicts(plan(15))
        world.conflicts(plan(40))
        world.step(0.0, 0.0)
        if cycle >= 1:
            assert len(calls) - before == 1, cycle
        np.testing.assert_array_equal(truth.x, real(ActorSet([vru]), truth.t).x)
