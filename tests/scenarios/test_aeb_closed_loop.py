"""The tracking AEB in closed loop: perfect tracks avoid every listed scenario, the static
grid stops for a standing pedestrian, benign drives brake for nothing, results repeat."""

from __future__ import annotations

import json
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor

import pytest

from scenarios.episode import run_episode
from scenarios.stacks import canonical_planner, make_planner, parse_planner

ORACLE_CASES = [
    ("cpna", {"ego_speed": 10, "overlap": 0.25}), ("cpna", {"ego_speed": 20, "overlap": 0.5}),
    ("cpna", {"ego_speed": 30, "overlap": 0.75}), ("cpfa", {"ego_speed": 20}),
    ("cbna", {"ego_speed": 20}), ("cpnco", {"ego_speed": 20}), ("cbnao", {"ego_speed": 20}),
    ("cpla", {}), ("cbla", {}), ("cpra_s", {}), ("cpra_m", {}), ("stationary_ped", {}),
    ("group_crossing", {}), ("cpta", {}),
]


@pytest.mark.parametrize(("name", "params"), ORACLE_CASES,
                         ids=[f"{n}-{'-'.join(map(str, p.values()))}" for n, p in ORACLE_CASES])
def test_perfect_tracks_avoid_contact_and_brake_only_for_vrus_in_conflict(name, params):
    r = run_episode(name, "oracle", "track", seed=0, params=params)
    assert not r.contact and r.min_gap_m > 0
    assert r.brake_events >= 1 and r.false_brakes == 0  # cbla: following is not false
    assert all(e["cause"] == "vru" for e in r.brake_log)


@pytest.mark.parametrize("kmh", [10, 20])
def test_conventional_stack_stops_for_a_standing_pedestrian_via_the_grid(kmh):
    # the cascade removes every point of a standing pedestrian as static; only the grid
    # sees it, and only the returns above the stack's -10 dBsm reach the grid
    r = run_episode("stationary_ped", "rcs@-10", "track", seed=0, params={"ego_speed": kmh})
    assert not r.contact and r.min_gap_m > 0.3
    first = r.brake_log[0]
    assert first["source"] == "grid" and first["cause"] == "vru" and not first["false"]
    if kmh == 10:  # and without the grid the same drive ends in contact
        off = run_episode("stationary_ped", "rcs@-10", "track[static=off]", seed=0,
                          params={"ego_speed": kmh})
        assert off.contact and off.brake_events == 0




@pytest.mark.parametrize("stack", ["rcs@-10", "saferad@-10"])
@pytest.mark.parametrize("kmh", [10, 20])
def test_the_grid_holds_the_stop_in_front_of_a_standing_pedestrian_on_more_seeds(stack, kmh):
    # close in, the pedestrian's returns fade (elevation) and stop arriving; the grid must
    # keep the cell (blind zone, hysteresis) so the stopped ego does not release into it
    for seed in range(1, 6):
        r = run_episode("stationary_ped", stack, "track", seed=seed, params={"ego_speed": kmh})
        assert not r.contact and r.false_brakes == 0, (seed, r.brake_log)


@pytest.mark.parametrize("stack", ["rcs@-10", "saferad@-10", "saferad-velocity@-10",
                                   "oracle", "blind", "none"])
def test_benign_drive_has_no_false_brake(stack):
    r = run_episode("benign", stack, "track", seed=0)
    assert not r.contact and r.false_brakes == 0 and r.brake_events == 0
    assert sum(r.false_brakes_by_cause.values()) == 0
    assert r.time_to_goal_s == r.time_to_goal_s  # reached (not NaN)


@pytest.mark.parametrize("stack", ["rcs@-10", "saferad@-10", "saferad-velocity@-10", "oracle",
                                   "none"])
def test_benign_drive_has_no_false_brake_on_ten_seeds(stack):
    # seed 6: the oncoming cyclist's first centroids step sideways; its track's lateral
    # velocity is not yet significant and must not be predicted into the ego's lane
    for seed in range(10):
        r = run_episode("benign", stack, "track", seed=seed)
        assert not r.contact and r.brake_events == 0, (seed, r.brake_log)


@pytest.mark.parametrize("kmh", [10, 20])
def test_the_unfiltered_stack_stops_for_a_standing_pedestrian_by_its_grid(kmh):
    # `none` has no static criterion: the grid takes its Doppler-static points (SPEC 6's
    # v_static), and the pedestrian's Doppler-static track is left to it
    r = run_episode("stationary_ped", "none", "track", seed=0, params={"ego_speed": kmh})
    assert not r.contact and r.false_brakes == 0
    assert [e["source"] for e in r.brake_log] == ["grid"]


def _summary(args):
    r = run_episode(*args[:3], seed=args[3], params=args[4])
    d = r.summary()
    d.pop("wall_time_s")
    return json.dumps(d, sort_keys=True, default=str)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_following_a_cyclist_brakes_in_time_on_protocol_trials(seed):
    """CBLA (ego 25 km/h behind a 15 km/h cyclist): SAFERad's clusters of the cyclist are
    tracked and the ego stops behind it. Guards against a tracker that trusts the cluster
    mean Doppler (biased high by the wheels' micro-Doppler), which hit it 10 of 10 times."""
    r = run_episode("cbla", stack="saferad@-10", planner="track", seed=seed,
                    variation="protocol")
    assert not r.summary()["contact"]


def test_same_seed_same_result_across_processes():
    args = ("cpnco", "saferad@-10", "track", 4, {"ego_speed": 20})
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as ex:
        other = ex.submit(_summary, args).result()
    assert other == _summary(args)


def test_planner_names():
    spec = parse_planner("track@3/5[static=off]")
    assert (spec.kind, spec.args) == ("track", (3, 5, False, 0.2))
    assert canonical_planner("track[min_moving=0.2]") == "track"
    assert canonical_planner("track[min_moving=0.10,static=off]") == \
        "track[static=off,min_moving=0.1]"
    assert make_planner("track[min_moving=0.1]", None).params.aeb.min_moving == 0.1
    assert canonical_planner("track[static=on]") == "track"
    assert canonical_planner("track@2/3") == "track"
    assert canonical_planner("track@3/5[static=off]") == "track@3/5[static=off]"
    assert canonical_planner("brake@2/3") == "brake@2/3"
    for bad in ("track[static=maybe]", "brake[static=off]", "tracks", "track@2", "track@4/3",
                "track[min_moving=2]", "track[min_moving=x]", "track[moving=0.1]"):
        with pytest.raises(ValueError, match="planner"):
            parse_planner(bad)
    assert make_planner("track@3/5", None).tracker.params.confirm_m == 3
    assert make_planner("track[static=off]", None).params.static is False
