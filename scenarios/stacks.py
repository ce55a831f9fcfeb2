"""Perception stacks and planners by name, in one registry each.

A stack is written ``name`` or ``name@rcs_thresh`` (``rcs@-10``, ``saferad@-15``; the
default threshold is -10 dBsm), optionally followed by overrides of ``SaferadParams`` fields
in brackets, to measure the extensions of SPEC 7, 13 and 14: ``saferad@-10[min_pts=3]``,
``saferad@-10[region_lifts=rcs+static]``, ``saferad@-10[accumulate=3]``,
``saferad@-10[min_pts_critical=2]``, ``saferad@-10[a_priori=3]``,
``saferad@-10[cfar_lift_db=3]``; ``prior=lot`` adds the map's prior discs (SPEC 14.4, from
:mod:`sim.priors`): ``saferad@-10[prior=lot]``.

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
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents import BrakeParams, ClusterBrakePlanner, PathFollower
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
            items = [f"{k}={'+'.join(v)}" if k == "region_lifts" else
                     f"{k}={v}" if k == "prior" else f"{k}={_number(v)}"
                     for k, v in self.overrides]
            text += "[" + ",".join(items) + "]"
        return text

    @property
    def prior(self) -> str | None:
        """Source of the prior discs (SPEC 14.4): ``"lot"`` or None."""
        return dict(self.overrides).get("prior")

    def params(self, base: SaferadParams | None = None) -> SaferadParams:
        """``base`` (SPEC defaults) with the threshold and the overrides applied."""
        base = base or SaferadParams()
        changes: dict[str, Any] = dict(self.overrides)
        changes.pop("prior", None)
        if "region_lifts" in changes:
            changes["region_lifts"] = frozenset(changes["region_lifts"])
        if self.rcs_thresh is not None:
            changes["rcs_thresh"] = self.rcs_thresh
        return base.replace(**changes)


OVERRIDE_RE = re.compile(r"^(?P<head>[^\[]+)(?:\[(?P<body>[^\]]*)\])?$")
#: SaferadParams fields a stack name may override (numbers, and region_lifts as a+b), and
#: ``prior`` (the prior discs' source, :data:`PRIORS`).
OVERRIDABLE = ("crit_thresh", "eps", "min_pts", "static_vr_min", "doppler_vr_max",
               "tube_safety_margin", "insecurity_zone", "t_react", "a_brake", "v_max",
               "region_lifts", "accumulate", "min_pts_critical", "a_priori", "cfar_lift_db",
               "prior")
INTEGER_FIELDS = ("min_pts", "accumulate", "min_pts_critical", "a_priori")
PRIORS = ("lot",)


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
        elif key == "prior":
            if value.strip() not in PRIORS:
                raise ValueError(f"stack {text!r}: prior must be one of {', '.join(PRIORS)}, "
                                 f"got {value!r}")
            out[key] = value.strip()
        else:
            try:
                out[key] = int(value) if key in INTEGER_FIELDS else float(value)
            except ValueError:
                kind = "an integer" if key in INTEGER_FIELDS else "a number"
                raise ValueError(f"stack {text!r}: {key} needs {kind}, got {value!r}") \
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

    def __init__(self, spec: StackSpec, params: SaferadParams | None = None,
                 prior_regions: np.ndarray | None = None) -> None:
        """``prior_regions``: the map's ``(M, 3)`` world discs (SPEC 14.4), used when the
        stack asks for them (``[prior=...]``)."""
        self.spec = spec
        self.prior_regions = prior_regions if spec.prior is not None else None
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
            result = self.pipeline.step(cloud, pose, plan, self.prior_regions)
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


PLANNER_RE = re.compile(r"^brake(?:@(\d+)/(\d+))?$")


def make_planner(name: str, follower: PathFollower,
                 params: BrakeParams | None = None) -> ClusterBrakePlanner:
    """``brake`` or ``brake@k/n`` wrapped around ``follower``."""
    m = PLANNER_RE.match(name.strip()) if isinstance(name, str) else None
    if m is None:
        raise ValueError(f"unknown planner {name!r}; valid: 'brake' or 'brake@k/n' "
                         "(confirmation k of n cycles)")
    params = params or BrakeParams()
    if m.group(1):
        params = BrakeParams(**{**params.__dict__, "confirm_k": int(m.group(1)),
                                "confirm_n": int(m.group(2))})
    return ClusterBrakePlanner(follower, params)
