"""Perception stacks and planners by name, in one registry each.

A stack is written ``name`` or ``name@rcs_thresh`` (``rcs@-10``, ``saferad@-15``; the
default threshold is -10 dBsm), optionally followed by overrides of ``SaferadParams`` fields
in brackets, to measure the extensions of SPEC 7 and 13: ``saferad@-10[min_pts=3]``,
``saferad@-10[region_lifts=rcs+static]``.

* ``none`` — no filter but the box; DBSCAN on every point in the box.
* ``rcs`` — the conventional cascade (SPEC 6) at the given RCS threshold.
* ``saferad`` — posteriori criticality regions, drive-tube metric (the paper's method).
* ``saferad-velocity`` — the same regions with the velocity metric (the paper's comparison).
* ``oracle`` — a ground-truth adapter: one cluster per VRU, its true footprint. Perfect
  perception, the upper bound of what perception can give the planner; the planner is
  reactive (it brakes for what is in its tube), so a VRU that enters the tube too late for
  a stop still meets the ego.
* ``blind`` — perceives nothing, so no planner brakes (lower bound).

Every stack hands the planner the same ``saferad.ClusterSummaries`` (vehicle frame).
A planner is ``brake`` (the cluster-braking planner) or ``brake@k/n`` (braking only on an
obstacle seen in k of the last n cycles).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from agents import BrakeParams, ClusterBrakePlanner, PathFollower
from agents.track_planner import TrackPlanner, TrackPlannerParams
from agents.tracker import Tracks
from saferad import ClusterSummaries, CycleResult, Path, Pipeline, PointCloud, SaferadParams
from saferad.frames import world_to_vehicle

STACKS: dict[str, str] = {
    "none": "no filter but the box",
    "rcs": "conventional cascade at the RCS threshold",
    "saferad": "posteriori criticality regions, drive-tube metric",
    "saferad-velocity": "posteriori criticality regions, velocity metric",
    "oracle": "true VRU footprints as clusters (perfect perception)",
    "blind": "no perception, never brakes (lower bound)",
}
THRESHOLDED = ("rcs", "saferad", "saferad-velocity")
DEFAULT_RCS = -10.0


def _number(value: float) -> str:
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


@dataclass(frozen=True)
class StackSpec:
    """A parsed stack name: ``kind`` from :data:`STACKS`, RCS threshold (dBsm) if it has one,
    and optional overrides of :class:`saferad.SaferadParams` fields (``overrides``, sorted
    ``(field, value)`` pairs; ``region_lifts`` as a sorted tuple of criteria)."""

    kind: str
    rcs_thresh: float | None = None
    overrides: tuple[tuple[str, Any], ...] = ()

    @property
    def name(self) -> str:
        """Canonical spelling, e.g. ``saferad@-10`` or ``saferad@-10[min_pts=3]`` (values
        exactly, no rounding)."""
        text = self.kind if self.rcs_thresh is None else f"{self.kind}@{_number(self.rcs_thresh)}"
        if self.overrides:
            items = [f"{k}={'+'.join(v)}" if k == "region_lifts" else f"{k}={_number(v)}"
                     for k, v in self.overrides]
            text += "[" + ",".join(items) + "]"
        return text

    def params(self, base: SaferadParams | None = None) -> SaferadParams:
        """``base`` (SPEC defaults) with the threshold and the overrides applied."""
        base = base or SaferadParams()
        changes: dict[str, Any] = dict(self.overrides)
        if "region_lifts" in changes:
            changes["region_lifts"] = frozenset(changes["region_lifts"])
        if self.rcs_thresh is not None:
            changes["rcs_thresh"] = self.rcs_thresh
        return base.replace(**changes)


OVERRIDE_RE = re.compile(r"^(?P<head>[^\[]+)(?:\[(?P<body>[^\]]*)\])?$")
#: SaferadParams fields a stack name may override (numbers, and region_lifts as a+b).
OVERRIDABLE = ("crit_thresh", "eps", "min_pts", "static_vr_min", "doppler_vr_max",
               "tube_safety_margin", "insecurity_zone", "t_react", "a_brake", "v_max",
               "region_lifts")


def _parse_overrides(text: str, body: str) -> tuple[tuple[str, Any], ...]:
    out: dict[str, Any] = {}
    for item in filter(None, (i.strip() for i in body.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in OVERRIDABLE:
            raise ValueError(f"stack {text!r}: override {item!r} must be FIELD=VALUE with "
                             f"FIELD one of {', '.join(OVERRIDABLE)}")
        if key == "region_lifts":
            out[key] = tuple(sorted({c.strip() for c in value.split("+") if c.strip()}))
        else:
            try:
                out[key] = int(value) if key == "min_pts" else float(value)
            except ValueError:
                raise ValueError(f"stack {text!r}: {key} needs a number, got {value!r}") \
                    from None
    spec = tuple(sorted(out.items()))
    try:  # validate now, with SaferadParams' own messages
        StackSpec("saferad", DEFAULT_RCS, spec).params()
    except (TypeError, ValueError) as exc:
        raise ValueError(f"stack {text!r}: {exc}") from None
    return spec


def parse_stack(text: str) -> StackSpec:
    """``"saferad@-15"`` -> StackSpec("saferad", -15.0); ``"saferad@-10[min_pts=3,
    region_lifts=rcs+static]"`` also overrides parameters; clear errors for anything else."""
    if not isinstance(text, str):
        raise ValueError(f"a stack is a string like 'saferad@-10', got {text!r}")
    m = OVERRIDE_RE.match(text.strip())
    if m is None:
        raise ValueError(f"stack {text!r}: write NAME, NAME@RCS or NAME@RCS[FIELD=VALUE,...]")
    overrides: tuple[tuple[str, Any], ...] = ()
    if m.group("body") is not None:
        overrides = _parse_overrides(text, m.group("body"))
    kind, _, thresh = m.group("head").strip().partition("@")
    if overrides and kind not in THRESHOLDED:
        raise ValueError(f"stack {kind!r} takes no parameter overrides (got {text!r})")
    if kind not in STACKS:
        raise ValueError(f"unknown stack {kind!r}; valid: {', '.join(STACKS)}")
    if kind not in THRESHOLDED:
        if thresh:
            raise ValueError(f"stack {kind!r} takes no RCS threshold (got {text!r})")
        return StackSpec(kind)
    if not thresh:
        return StackSpec(kind, DEFAULT_RCS, overrides)
    try:
        value = float(thresh)
    except ValueError:
        raise ValueError(f"stack {text!r}: the RCS threshold after '@' must be a number "
                         "of dBsm") from None
    if not math.isfinite(value):
        raise ValueError(f"stack {text!r}: the RCS threshold must be finite")
    return StackSpec(kind, value, overrides)


class Perception:
    """One stack running over an episode: ``step`` gives its cycle result (None for the
    ground-truth adapters) and the clusters the planner sees."""

    def __init__(self, spec: StackSpec, params: SaferadParams | None = None) -> None:
        self.spec = spec
        base = params or SaferadParams()
        self.pipeline: Pipeline | None = None
        if spec.kind == "none":
            only_box = base.replace(static_vr_min=0.0, doppler_vr_max=1e9, rcs_thresh=-1e9)
            self.pipeline = Pipeline(only_box, treatment="none")
        elif spec.kind == "rcs":
            self.pipeline = Pipeline(spec.params(base), treatment="none")
        elif spec.kind in ("saferad", "saferad-velocity"):
            metric = "drive_tube" if spec.kind == "saferad" else "velocity"
            self.pipeline = Pipeline(spec.params(base), treatment="posteriori", metric=metric)

    def step(self, cloud: PointCloud, pose: tuple[float, float, float], plan: Path,
             vru_footprints: np.ndarray) -> tuple[CycleResult | None, ClusterSummaries]:
        """``vru_footprints`` (A, 4, 2): true VRU corners, world frame (used by ``oracle``)."""
        if self.pipeline is not None:
            result = self.pipeline.step(cloud, pose, plan)
            return result, result.clusters
        if self.spec.kind == "oracle":
            return None, footprint_clusters(vru_footprints, pose)
        return None, ClusterSummaries.empty()


def footprint_clusters(footprints: np.ndarray, pose: tuple[float, float, float]
                       ) -> ClusterSummaries:
    """One cluster per footprint (A, 4, 2; world), extents in the VF of ``pose``."""
    a = footprints.shape[0]
    if a == 0:
        return ClusterSummaries.empty()
    x, y = world_to_vehicle(footprints[..., 0], footprints[..., 1], pose)
    z = np.zeros(a)
    return ClusterSummaries(x.mean(1), y.mean(1), x.min(1), x.max(1), y.min(1), y.max(1),
                            np.full(a, 4, dtype=np.int64), z, z)


PLANNER_RE = re.compile(r"^(?P<kind>brake|track)(?:@(?P<k>\d+)/(?P<n>\d+))?"
                        r"(?:\[(?P<body>[^\]]*)\])?$")
#: Planner names: the kind, then ``@k/n`` and (for ``track``) ``[static=on|off]``.
PLANNERS: dict[str, str] = {
    "brake": "reactive: brakes for clusters in its drive tube; @k/n: seen in k of n cycles",
    "track": "tracker + static grid + TTC staging on the nominal plan; @k/n: M-of-N "
             "confirmation; [static=off]: no grid",
}


def parse_planner(name: str) -> tuple[str, tuple[int, int] | None, bool]:
    """``"track@3/5[static=off]"`` -> ``("track", (3, 5), False)``; clear errors otherwise."""
    m = PLANNER_RE.match(name.strip()) if isinstance(name, str) else None
    if m is None:
        raise ValueError(f"unknown planner {name!r}; valid: 'brake', 'brake@k/n', 'track', "
                         "'track@k/n', 'track[static=off]'")
    kind = m.group("kind")
    kn = (int(m.group("k")), int(m.group("n"))) if m.group("k") else None
    static = True
    if m.group("body") is not None:
        items = [i.strip() for i in m.group("body").split(",") if i.strip()]
        for item in items:
            key, _, value = item.partition("=")
            if kind != "track" or key.strip() != "static" or value.strip() not in ("on", "off"):
                raise ValueError(f"planner {name!r}: valid option is [static=on|off] on "
                                 "'track'")
            static = value.strip() == "on"
    return kind, kn, static


def canonical_planner(name: str) -> str:
    """The one spelling of a planner name (``track[static=on]`` is ``track``)."""
    kind, kn, static = parse_planner(name)
    text = kind + (f"@{kn[0]}/{kn[1]}" if kn else "")
    return text + ("" if static else "[static=off]")


def make_planner(name: str, follower: PathFollower, params: BrakeParams | None = None
                 ) -> ClusterBrakePlanner | TrackPlanner:
    """``brake``, ``brake@k/n``, ``track``, ``track@k/n``, ``track[static=off]`` around
    ``follower``; ``params`` (``BrakeParams``) apply to ``brake`` only."""
    kind, kn, static = parse_planner(name)
    if kind == "track":
        tp = TrackPlannerParams(static=static)
        if kn:
            tp = replace(tp, tracker=replace(tp.tracker, confirm_m=kn[0], confirm_n=kn[1]))
        return TrackPlanner(follower, tp)
    params = params or BrakeParams()
    if kn:
        params = replace(params, confirm_k=kn[0], confirm_n=kn[1])
    return ClusterBrakePlanner(follower, params)


def oracle_tracks(truth) -> Tracks:
    """Perfect tracks from ground truth (``sim.GroundTruth``): every VRU with its true centre,
    velocity, heading and size, confirmed."""
    a = truth.x.shape[0]
    fp = truth.footprints  # (A, 4, 2), corners rear-right, front-right, front-left, rear-left
    half_l = np.hypot(*(fp[:, 1] - fp[:, 0]).T) / 2 if a else np.empty(0)
    half_w = np.hypot(*(fp[:, 2] - fp[:, 1]).T) / 2 if a else np.empty(0)
    big = np.full(a, 1 << 30, dtype=np.int64)
    return Tracks(np.arange(a, dtype=np.int64), np.asarray(truth.x, float),
                  np.asarray(truth.y, float), np.asarray(truth.vx, float),
                  np.asarray(truth.vy, float), np.asarray(truth.heading, float), half_l, half_w,
                  np.ones(a, bool), big, np.zeros(a, np.int64))
