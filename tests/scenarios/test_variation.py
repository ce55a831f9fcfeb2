"""Trial variation: common random numbers across stacks, different trials across seeds,
draws inside the protocol's tolerances."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.catalogue import build_scenario
from scenarios.episode import run_episode
from sim import ActorSet

T = np.arange(0.0, 8.0, 0.05)


def trajectory(setup):
    st = ActorSet(setup.world.vrus).states(T)
    return np.stack([st.x, st.y], axis=-1)


@pytest.mark.parametrize("variation", ["protocol", "naturalistic"])
def test_two_seeds_give_different_vru_trajectories(variation):
    a = trajectory(build_scenario("cpna", seed=1, variation=variation))
    b = trajectory(build_scenario("cpna", seed=2, variation=variation))
    assert np.abs(a - b).max() > 1e-3
    again = trajectory(build_scenario("cpna", seed=1, variation=variation))
    np.testing.assert_array_equal(a, again)


def test_the_nominal_trial_is_the_same_for_every_seed():
    a, b = (trajectory(build_scenario("cpnco", seed=s)) for s in (1, 2))
    np.testing.assert_array_equal(a, b)


def test_same_seed_same_world_and_trial_for_every_stack_and_planner():
    setups = [build_scenario("cpna", {"ego_speed": 10}, seed=5, variation="naturalistic")
              for _ in range(2)]
    assert setups[0].world == setups[1].world and setups[0].trial == setups[1].trial
    runs = [run_episode("cpna", stack, planner, seed=5, params={"ego_speed": 10},
                        variation="naturalistic", trace=True)
            for stack, planner in [("blind", "brake"), ("oracle", "brake@2/3")]]
    n = min(len(r.trace) for r in runs)
    assert n > 20
    for a, b in zip(runs[0].trace[:n], runs[1].trace[:n], strict=True):
        assert a.t == b.t
        np.testing.assert_array_equal(a.vru_footprints, b.vru_footprints)
        np.testing.assert_array_equal(a.static_footprints, b.static_footprints)


def test_protocol_trials_stay_inside_the_test_tolerances():
    nominal = build_scenario("cpna", {"ego_speed": 20})
    x_line0 = nominal.world.vrus[0].waypoints[0][0]
    target0 = ActorSet(nominal.world.vrus).states(np.array([nominal.t_impact]))
    ego, vru_speed, lateral, along = [], [], [], []
    for seed in range(60):
        s = build_scenario("cpna", {"ego_speed": 20}, seed=seed, variation="protocol")
        ego.append(s.world.ego_start[3] * 3.6 - 20)
        v = s.world.vrus[0]
        vru_speed.append(max(v.profile.speeds) * 3.6 - 5)
        lateral.append(v.waypoints[0][0] - x_line0)
        st = ActorSet(s.world.vrus).states(np.array([s.t_impact]))
        along.append(st.y[0, 0] - target0.y[0, 0])
    ego, vru_speed, lateral, along = map(np.asarray, (ego, vru_speed, lateral, along))
    assert ego.min() >= 0 and ego.max() <= 1.0 and np.ptp(ego) > 0.5  # + 1.0 km/h
    assert np.abs(vru_speed).max() <= 0.2 and np.ptp(vru_speed) > 0.2  # +- 0.2 km/h
    assert np.abs(lateral).max() <= 0.05 and np.ptp(lateral) > 0.05  # +- 0.05 m
    assert np.abs(along).max() <= 0.1 + 1e-9 and np.ptp(along) > 0.1  # +- 0.1 m


def test_a_protocol_trial_never_exceeds_the_egos_top_speed():
    for seed in range(10):
        s = build_scenario("cpna", {"ego_speed": 30}, seed=seed, variation="protocol")
        assert s.world.ego_start[3] == pytest.approx(30 / 3.6)
        r = run_episode(s, "blind", seed=seed) if seed == 0 else None
        assert r is None or r.contact


def test_naturalistic_trials_hesitate_sometimes_and_walk_at_an_angle():
    stops, angles = 0, []
    for seed in range(40):
        s = build_scenario("cpna", seed=seed, variation="naturalistic")
        p = s.world.vrus[0].profile
        inner_zero = any(v == 0 for v in p.speeds[1:-1])
        stops += inner_zero
        assert inner_zero == (s.trial["vru0_hesitation_s"] > 0)
        (x0, y0), (x1, y1) = s.world.vrus[0].waypoints
        angles.append(np.degrees(np.arctan2(x0 - x1, y1 - y0)))
    assert 2 <= stops <= 20  # about 20 % of the seeds
    assert np.std(angles) > 3 and np.abs(angles).max() <= 20 + 1e-9


@pytest.mark.parametrize("body, match", [
    ('variation = "wild"\n[[scenario]]\nname = "cpna"\n', "unknown variation 'wild'"),
    ('[[scenario]]\nname = "cpra_s"\nvariant = "teen"\n', "is not one of adult, child"),
    ('[[scenario]]\nname = "cpra_s"\nego_speed = 12\n', "outside [4.0, 8.0]"),
])
def test_bad_campaign_files_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, body,
                                                                   match):
    from scenarios.cli import main

    f = tmp_path / "c.toml"
    f.write_text('seeds = 2\nstacks = ["blind"]\n' + body)
    out = tmp_path / "r.sqlite"
    assert main(["campaign", "run", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1
    assert not out.exists()
