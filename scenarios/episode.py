"""One closed-loop episode: world -> radar -> perception -> planner -> world.

Each perception cycle lasts one world step of ``cycle_time`` s (the radar cycle, 73.5 ms):

1. **Merge.** The scans completed during the last step form the cycle's cloud; a sensor
   that completed two keeps its later one (at most one scan per radar, as the replay's
   merged frames). Points are re-projected from the world frame into the vehicle frame of
   the ego now, so static points line up; a moving target's points keep the position of
   their own scan, up to one cycle old.
2. **Plan.** The planner publishes its 15-state plan from the current ego state (one
   :class:`agents.Planner` call per cycle).
3. **Perceive.** The stack runs with that plan and the ego pose (world frame); only a stack
   that needs ground truth (the oracle) is handed the true VRU footprints.
4. **Ground truth.** Computed once per cycle; the VRUs in conflict with that plan
   (footprints overlapping the planned ego footprint, inflated by 0.3 m, at a common time)
   give set B per detection.
5. **Act.** The planner turns the clusters into a command; the world steps. The metrics
   are collected beside the loop by :class:`scenarios.metrics.EpisodeMetrics`. A stack
   with ``cfar_lift_db > 0`` (SPEC 14.5) first hands the radar its regions active in the
   next cycle and its prior discs: the next scans lower their threshold there.

The scenario's ego geometry (``setup.world.ego.geometry``) is handed to the perception
(SAFERad's drive tube), the planner (its obstacle tube), the follower (wheelbase) and the
metrics.

An episode ends at the first ego-VRU contact, when the ego reaches the end of its route
(within 0.5 m), or at the scenario's duration. Everything random is drawn from ``seed``:
the same seed gives the same result, bit for bit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from agents import FollowerParams, PathFollower
from agents.track_planner import TrackPlanner
from saferad import SaferadParams, SetCounts
from scenarios.attribution import (
    AttributedEvent,
    attribute,
    false_brakes_by_cause,
    vru_justified,
)
from scenarios.catalogue import EpisodeSetup, build_scenario
from scenarios.metrics import EpisodeMetrics
from scenarios.seeds import WORLD_STREAM
from scenarios.stacks import (
    Perception,
    canonical_planner,
    make_planner,
    oracle_tracks,
    parse_stack,
)
from sim import RadarParams, RadarScan, World, merge_cycle
from sim.priors import world_priors

#: s, the radar cycle of the simulator's sensors (one perception cycle per world step).
CYCLE_TIME = RadarParams().cycle_time
JUDGE_STATES = 40  # states of 0.2 s: the 8 s horizon over which brake events are judged


@dataclass
class CycleRecord:
    """What one cycle saw and did (kept when ``trace=True``): the cloud and the cycle
    result, the plan, the ego pose (world), the true VRU footprints (A, 4, 2; world), B per
    point and which VRUs were in conflict with the plan (A,)."""

    t: float
    ego_pose: tuple[float, float, float]
    ego_speed: float
    accel: float
    braking: bool
    cloud: Any
    result: Any
    clusters: Any
    plan: Any
    vru_footprints: np.ndarray
    static_footprints: np.ndarray
    truth: np.ndarray
    vru_in_conflict: np.ndarray
    gap_m: float = math.inf  # ego footprint to the nearest VRU footprint, m
    ttc_s: float = math.inf  # time to collision at constant velocities, s (inf: none)


@dataclass
class EpisodeResult:
    """The outcome of one episode; speeds m/s, times s, distances m, decelerations m/s^2.

    ``pet_s`` is the smallest post-encroachment time over the VRUs (NaN if none crossed the
    ego's path); ``false_brakes`` counts brake events not triggered by a VRU in conflict with
    the plan the ego would have driven without braking (the follower's nominal plan over its
    3 s, or over 8 s for a VRU followed in the lane; :mod:`scenarios.attribution`), by cause
    in ``false_brakes_by_cause``; ``brake_log`` holds every event's trigger and ground
    truth; ``warnings`` counts the planner's collision warnings (0 if it has none);
    ``distance_m`` is the length of the path driven;
    ``set_counts`` holds SPEC 10's counts over all cycles (None for
    ground-truth stacks); ``trial`` what the seed drew for a varied trial
    (:meth:`scenarios.catalogue.Vary.record`: the ego's speed added to the test speed and
    its path offset, each VRU's speed, path offset, synchronisation, start delay, path
    angle, hesitation and gait phase). The nominal trial draws nothing: its ``trial`` is
    empty and left out of :meth:`summary`, so nominal summaries are those stored before
    trials were recorded.
    """

    scenario: str
    params: dict[str, float]
    stack: str
    planner: str
    seed: int
    contact: bool
    impact_speed_mps: float
    contact_time_s: float
    min_gap_m: float
    min_ttc_s: float
    pet_s: float
    max_decel_mps2: float
    brake_events: int
    false_brakes: int
    time_to_goal_s: float
    distance_m: float
    duration_s: float
    cycles: int
    set_counts: dict[str, float] | None
    false_brakes_by_cause: dict[str, int] = field(default_factory=dict)
    brake_log: list[dict] = field(default_factory=list)
    warnings: int = 0
    wall_time_s: float = 0.0
    trial: dict[str, float] = field(default_factory=dict)
    trace: list[CycleRecord] | None = field(default=None, repr=False)

    def summary(self) -> dict[str, Any]:
        """The result without the trace, JSON-ready."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "trace"}
        d["params"] = dict(self.params)
        d["false_brakes_by_cause"] = dict(self.false_brakes_by_cause)
        d["brake_log"] = [dict(e) for e in self.brake_log]
        if self.set_counts is not None:
            d["set_counts"] = dict(self.set_counts)
        if self.trial:
            d["trial"] = dict(self.trial)
        else:
            del d["trial"]
        return d


def run_episode(scenario: str | EpisodeSetup, stack: str = "saferad", planner: str = "brake",
                seed: int = 0, *, params: dict[str, float] | None = None,
                saferad_params: SaferadParams | None = None, trace: bool = False,
                cycle_time: float = CYCLE_TIME, variation: str = "none") -> EpisodeResult:
    """Run one closed-loop episode.

    Parameters
    ----------
    scenario : str or EpisodeSetup
        A catalogue name (with ``params`` overriding its defaults) or a built setup.
    stack : str
        Perception stack, e.g. ``"saferad@-10"`` (see :mod:`scenarios.stacks`).
    planner : str
        ``"brake"``, ``"brake@k/n"``, ``"track"``, ``"track@m/n"``, ``"track[static=off]"``
        (see :data:`scenarios.stacks.PLANNERS`); the result records its canonical name.
    seed : int
        Draws parked cars, radar phases, noise and RCS fluctuation, and the trial.
    variation : str
        ``"none"`` (the nominal trial), ``"protocol"`` or ``"naturalistic"``: what the seed
        draws for the ego's speed and the VRUs' kinematics, the same for every stack and
        planner (:mod:`scenarios.catalogue.variation`). Only with a catalogue name.
    saferad_params : SaferadParams, optional
        The perception's parameters; their vehicle is replaced by the scenario's ego.
    trace : bool
        Keep every cycle's cloud, result and plan (for plots and animations).
    """
    wall0 = time.perf_counter()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed must be a non-negative integer, got {seed!r}")
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    if isinstance(scenario, EpisodeSetup):
        if variation != "none":
            raise ValueError("variation applies to a catalogue name; a built EpisodeSetup "
                             "already holds its trial (build_scenario(..., variation=...))")
        setup = scenario
    else:
        setup = build_scenario(scenario, params, seed, variation)
    spec = parse_stack(stack)
    planner_name = canonical_planner(planner)
    geometry = setup.world.ego.geometry
    follower = PathFollower(setup.route, setup.target_speed,
                            FollowerParams(wheelbase=geometry.wheelbase))
    agent = make_planner(planner_name, follower, geometry=geometry)
    # judges brake events: the unbraked plan over a long horizon, so braking early for a
    # slower VRU ahead counts as justified once the ego would have reached it
    judge = PathFollower(setup.route, setup.target_speed,
                         replace(follower.params, n_states=JUDGE_STATES))
    perception = Perception(spec, saferad_params, vehicle=geometry)
    # stacks without a pipeline (oracle, blind) never read the radar: skip it (the radar has
    # its own random stream, so the world runs identically without it)
    world = World(setup.world, seed=np.random.default_rng([seed, WORLD_STREAM]), dt=cycle_time,
                  radar=perception.pipeline is not None)
    if spec.prior == "lot":  # SPEC 14.4: the map's prior discs, from the realised lot
        perception.set_prior_regions(world_priors(world))
    counts = SetCounts() if perception.pipeline is not None else None
    lift_db = perception.cfar_lift_db
    metrics = EpisodeMetrics(geometry)

    time_to_goal = math.nan
    attributed: list[AttributedEvent] = []  # per brake event: its trigger and ground truth
    records: list[CycleRecord] | None = [] if trace else None
    scans: list[RadarScan] = []
    cycles = 0
    while True:
        ego = world.ego
        truth = world.ground_truth()
        # 1. this cycle's cloud: the latest scan of each sensor, in the ego's frame now
        merged = merge_cycle(scans)
        cloud = merged.to_pointcloud(pose=ego.pose)
        # 2.-4. plan, perceive, ground truth
        plan_braking = agent.braking
        plan = agent.plan(ego)
        result, clusters = perception.step(
            cloud, ego.pose, plan, truth.footprints if perception.needs_truth else None)
        conflicts = world.conflicts(plan)
        b_mask = conflicts.detection_mask(merged)
        if counts is not None:
            counts.update(result, b_mask)
        # 5. act
        events_before = agent.events
        if isinstance(agent, TrackPlanner):  # the static points and, for the oracle, tracks
            static = None
            if result is not None:
                m = result.static_points
                static = (cloud.x[m], cloud.y[m], cloud.rcs[m])
            cmd = agent.act(ego, clusters, plan, cycle_time, static_points=static,
                            tracks=oracle_tracks(truth) if perception.needs_truth else None)
        else:
            cmd = agent.act(ego, clusters, plan, cycle_time)
        for trigger in agent.triggers[len(attributed):]:
            attributed.append(attribute(world, trigger))

        def justified(e=ego, p=plan, braked=plan_braking) -> bool:
            # the triggering VRU conflicts with the plan the ego would drive unbraked
            a = attributed[-1].actor
            return a >= 0 and vru_justified(world, a, follower.plan(e) if braked else p,
                                            judge.plan(e))

        metrics.braking(agent.events > events_before, agent.braking, justified)
        gap, ttc = metrics.observe(world.t, ego, truth)
        if math.isnan(time_to_goal) and follower.goal_reached(ego):
            time_to_goal = world.t
        if records is not None:
            records.append(CycleRecord(world.t, ego.pose, ego.v, ego.accel, agent.braking,
                                       cloud, result, clusters, plan, truth.footprints,
                                       truth.static_footprints, b_mask,
                                       conflicts.in_conflict, float(gap), float(ttc)))
        cycles += 1
        done = (world.contact is not None or world.t >= setup.duration - 1e-9
                or not math.isnan(time_to_goal))
        if done:
            break
        if lift_db > 0:  # SPEC 14.5: the radar lowers its threshold in the stack's regions
            world.set_threshold_lift(perception.sensor_regions(), lift_db)
        step = world.step(cmd.accel, cmd.steer)
        scans = step.scans
        metrics.moved((ego.x, ego.y), step.odometry, ego.v, world.ego.accel)

    contact = world.contact
    for ev, ok in zip(attributed, metrics.justified, strict=True):
        ev.justified = ok
    return EpisodeResult(
        scenario=setup.name, params=dict(setup.params), stack=spec.name, planner=planner_name,
        seed=seed, contact=contact is not None,
        impact_speed_mps=contact.impact_speed if contact else 0.0,
        contact_time_s=contact.time if contact else math.nan,
        brake_events=agent.events, time_to_goal_s=time_to_goal, duration_s=world.t,
        cycles=cycles, set_counts=counts.as_dict() if counts is not None else None,
        false_brakes_by_cause=false_brakes_by_cause(attributed),
        brake_log=[e.summary() for e in attributed],
        warnings=int(getattr(agent.state, "warnings", 0)),
        wall_time_s=time.perf_counter() - wall0, trial=dict(setup.trial), trace=records,
        **metrics.finish(contact))
