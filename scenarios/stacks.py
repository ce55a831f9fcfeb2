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
* ``oracle`` — a ground-truth adapter: one cluster per VRU, its true footprint, and for a
  tracking planner perfect tracks (true positions and velocities, :func:`oracle_tracks`).
  Perfect perception, the upper bound of what perception can give the planner.
* ``blind`` — perceives nothing, so no planner brakes (lower bound).

Every stack hands the planner the same ``saferad.ClusterSummaries`` (vehicle frame).
:data:`STACKS` maps each name to a :class:`StackDef` (description and factory); only a stack
whose definition says ``needs_truth`` (the oracle) is handed the true VRU footprints.

A planner is written ``name``, ``name@args`` and/or ``name[options]`` (``track@2/3``,
``track[static=off]``); :data:`PLANNERS` maps each name to a :class:`PlannerDef`.
``brake`` is the cluster-braking planner, ``brake@k/n`` brakes only on an obstacle seen in
k of the last n cycles (``brake@1/1`` is ``brake``). ``track`` is the tracking AEB (tracker,
static grid, TTC staging on the nominal plan: :mod:`agents.track_planner`), ``track@m/n``
its M-of-N confirmation variant (``track@2/3`` is ``track``), ``track[static=off]`` without
the grid, ``track[min_moving=0.1]`` with another Doppler-moving share for its dynamic path
(``agents.AebParams.min_moving``). With ``oracle``, ``track`` is fed perfect tracks
(:func:`oracle_tracks`).
:func:`canonical_planner` gives the one spelling of a planner (what results are keyed by).
"""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from agents import BrakeParams, ClusterBrakePlanner, PathFollower, Planner
from agents.track_planner import TrackPlanner, TrackPlannerParams
from agents.tracker import Tracks
from saferad import ClusterSummaries, CycleResult, Path, Pipeline, PointCloud, SaferadParams
from saferad.frames import world_to_vehicle
from saferad.vehicle import VehicleGeometry

DEFAULT_RCS = -10.0
#: A bound no finite value crosses: the ``none`` stack's doppler and RCS criteria pass all.
NO_LIMIT = sys.float_info.max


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
        if key in out:
            raise ValueError(f"stack {text!r}: {key} is given twice")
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
                raise ValueError(f"stack {text!r}: {key} needs {kind}, got {value.strip()!r}") \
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
        raise TypeError(f"a stack is a string like 'saferad@-10', got {text!r}")
    m = OVERRIDE_RE.match(text.strip())
    if m is None:
        raise ValueError(f"stack {text!r}: write NAME, NAME@RCS or NAME@RCS[FIELD=VALUE,...]")
    overrides: tuple[tuple[str, Any], ...] = ()
    if m.group("body") is not None:
        overrides = _parse_overrides(text, m.group("body"))
    kind, _, thresh = m.group("head").strip().partition("@")
    if kind in STACKS and overrides and not STACKS[kind].thresholded:
        raise ValueError(f"stack {kind!r} takes no parameter overrides (got {text!r})")
    if kind not in STACKS:
        raise ValueError(f"unknown stack {kind!r}; valid: {', '.join(STACKS)}")
    if not STACKS[kind].thresholded:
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


class _PipelineStack:
    """A SAFERad pipeline as a stack."""

    needs_truth = False

    def __init__(self, pipeline: Pipeline) -> None:
        self.pipeline = pipeline
        self.prior_regions: np.ndarray | None = None  # the map's discs (SPEC 14.4)

    def step(self, cloud: PointCloud, pose: tuple[float, float, float], plan: Path,
             vru_footprints: np.ndarray | None = None
             ) -> tuple[CycleResult | None, ClusterSummaries]:
        result = self.pipeline.step(cloud, pose, plan, self.prior_regions)
        return result, result.clusters


class _OracleStack:
    """One cluster per true VRU footprint."""

    needs_truth = True
    pipeline = None

    def step(self, cloud: PointCloud, pose: tuple[float, float, float], plan: Path,
             vru_footprints: np.ndarray | None = None
             ) -> tuple[CycleResult | None, ClusterSummaries]:
        if vru_footprints is None:
            raise ValueError("the oracle stack needs the true VRU footprints")
        return None, footprint_clusters(vru_footprints, pose)


class _BlindStack:
    """Perceives nothing."""

    needs_truth = False
    pipeline = None

    def step(self, cloud: PointCloud, pose: tuple[float, float, float], plan: Path,
             vru_footprints: np.ndarray | None = None
             ) -> tuple[CycleResult | None, ClusterSummaries]:
        return None, ClusterSummaries.empty()


@dataclass(frozen=True)
class StackDef:
    """A stack of the registry: its ``description``, whether its name takes an RCS
    threshold and overrides (``thresholded``), whether it reads ground truth
    (``needs_truth``), and ``factory(spec, base)`` building its per-episode runner from the
    parsed name and the base parameters (ego geometry included)."""

    description: str
    factory: Callable[[StackSpec, SaferadParams], Any]
    thresholded: bool = False
    needs_truth: bool = False


def _none(spec: StackSpec, base: SaferadParams) -> _PipelineStack:
    only_box = base.replace(static_vr_min=0.0, doppler_vr_max=NO_LIMIT, rcs_thresh=-NO_LIMIT)
    # its cascade calls nothing static; what is static by Doppler is SPEC 6's criterion
    return _PipelineStack(Pipeline(only_box, treatment="none", v_static=base.static_vr_min))


def _saferad(metric: str) -> Callable[[StackSpec, SaferadParams], _PipelineStack]:
    def build(spec: StackSpec, base: SaferadParams) -> _PipelineStack:
        return _PipelineStack(Pipeline(spec.params(base), treatment="posteriori", metric=metric))
    return build


#: Every perception stack by name.
STACKS: dict[str, StackDef] = {
    "none": StackDef("no filter but the box", _none),
    "rcs": StackDef("conventional cascade at the RCS threshold",
                    lambda spec, base: _PipelineStack(Pipeline(spec.params(base),
                                                               treatment="none")),
                    thresholded=True),
    "saferad": StackDef("posteriori criticality regions, drive-tube metric",
                        _saferad("drive_tube"), thresholded=True),
    "saferad-velocity": StackDef("posteriori criticality regions, velocity metric",
                                 _saferad("velocity"), thresholded=True),
    "oracle": StackDef("true VRU footprints as clusters (perfect perception)",
                       lambda spec, base: _OracleStack(), needs_truth=True),
    "blind": StackDef("no perception, never brakes (lower bound)",
                      lambda spec, base: _BlindStack()),
}


class Perception:
    """One stack running over an episode: ``step`` gives its cycle result (None for the
    ground-truth adapters) and the clusters the planner sees. ``vehicle`` (default: that of
    ``params``) is the ego's footprint the stack's drive tube follows; ``prior_regions``
    the map's ``(M, 3)`` world discs (SPEC 14.4), used when the stack asks for them
    (``[prior=lot]``)."""

    def __init__(self, spec: StackSpec, params: SaferadParams | None = None, *,
                 vehicle: VehicleGeometry | None = None,
                 prior_regions: np.ndarray | None = None) -> None:
        self.spec = spec
        base = params or SaferadParams()
        if vehicle is not None:
            base = base.replace(vehicle=vehicle)
        self.params = base
        self._stack = STACKS[spec.kind].factory(spec, base)
        self.pipeline: Pipeline | None = self._stack.pipeline
        self.needs_truth: bool = STACKS[spec.kind].needs_truth
        self.set_prior_regions(prior_regions)

    def set_prior_regions(self, discs: np.ndarray | None) -> None:
        """The map's ``(M, 3)`` world discs (SPEC 14.4) for a stack that asks for them."""
        if self.spec.prior is not None and self.pipeline is not None:
            self._stack.prior_regions = discs

    def step(self, cloud: PointCloud, pose: tuple[float, float, float], plan: Path,
             vru_footprints: np.ndarray | None = None
             ) -> tuple[CycleResult | None, ClusterSummaries]:
        """``vru_footprints`` (A, 4, 2): true VRU corners, world frame (only for a stack
        that ``needs_truth``)."""
        return self._stack.step(cloud, pose, plan, vru_footprints)

    @property
    def cfar_lift_db(self) -> float:
        """SPEC 14.5's lift (dB) this stack asks the radar for; 0 without a pipeline."""
        return self.pipeline.params.cfar_lift_db if self.pipeline is not None else 0.0

    def sensor_regions(self) -> np.ndarray:
        """SPEC 14.5: the world discs ``(M, 3)`` the radar lowers its threshold in for the
        next cycle: the pipeline's regions active then and the prior discs in use."""
        if self.pipeline is None:
            return np.zeros((0, 3))
        parts = [self.pipeline.active_regions()]
        if self._stack.prior_regions is not None:
            parts.append(np.asarray(self._stack.prior_regions, dtype=float).reshape(-1, 3))
        return np.concatenate(parts)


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


# -- planners -------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlannerSpec:
    """A parsed planner name: ``kind`` from :data:`PLANNERS` and its normalised ``args``."""

    kind: str
    args: tuple[Any, ...] = ()

    @property
    def name(self) -> str:
        """The canonical spelling (see :func:`canonical_planner`)."""
        return PLANNERS[self.kind].canonical(self.args)


@dataclass(frozen=True)
class PlannerDef:
    """A planner of the registry: ``description``; ``parse(text, args, options)`` validates
    the text after ``@`` and inside ``[...]`` (``None`` when absent) into normalised args,
    raising ValueError naming ``text``; ``canonical(args)`` spells the name back;
    ``factory(args, follower, params, geometry)`` builds the :class:`agents.Planner`
    (``params``: planner parameters or None)."""

    description: str
    parse: Callable[[str, str | None, str | None], tuple[Any, ...]]
    canonical: Callable[[tuple[Any, ...]], str]
    factory: Callable[[tuple[Any, ...], PathFollower, Any, VehicleGeometry | None], Planner]


_PLANNER_RE = re.compile(r"^(?P<kind>[^@\[\]]+)(?:@(?P<args>[^\[\]]*))?"
                         r"(?:\[(?P<options>[^\]]*)\])?$")
_CONFIRM_RE = re.compile(r"^(\d+)/(\d+)$")


def _brake_parse(text: str, args: str | None, options: str | None) -> tuple[int, int]:
    if options is not None:
        raise ValueError(f"planner {text!r}: 'brake' takes no [options]")
    if args is None:
        return (1, 1)
    m = _CONFIRM_RE.match(args.strip())
    if m is None:
        raise ValueError(f"planner {text!r}: write 'brake' or 'brake@k/n' (confirmation k "
                         "of n cycles)")
    k, n = int(m.group(1)), int(m.group(2))
    try:
        BrakeParams(confirm_k=k, confirm_n=n)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"planner {text!r}: {exc}") from None
    return (k, n)


def _brake_factory(args: tuple[int, int], follower: PathFollower,
                   params: BrakeParams | None, geometry: VehicleGeometry | None
                   ) -> ClusterBrakePlanner:
    params = params or BrakeParams()
    changes: dict[str, Any] = {"confirm_k": args[0], "confirm_n": args[1]}
    if geometry is not None:
        changes["geometry"] = geometry
    return ClusterBrakePlanner(follower, replace(params, **changes))


def _track_parse(text: str, args: str | None, options: str | None
                 ) -> tuple[int, int, bool, float]:
    defaults = TrackPlannerParams()
    base = defaults.tracker
    m, n = base.confirm_m, base.confirm_n
    if args is not None:
        c = _CONFIRM_RE.match(args.strip())
        if c is None:
            raise ValueError(f"planner {text!r}: write 'track', 'track@m/n' (confirmation m "
                             "of n cycles) or 'track[static=off]'")
        m, n = int(c.group(1)), int(c.group(2))
    static, min_moving = True, defaults.aeb.min_moving
    for item in filter(None, (i.strip() for i in (options or "").split(","))):
        key, _, value = (v.strip() for v in item.partition("="))
        if key == "static" and value in ("on", "off"):
            static = value == "on"
        elif key == "min_moving":
            try:
                min_moving = float(value)
                replace(defaults.aeb, min_moving=min_moving)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"planner {text!r}: min_moving needs a share in [0, 1], got "
                                 f"{value!r} ({exc})") from None
        else:
            raise ValueError(f"planner {text!r}: 'track' takes [static=on|off] and "
                             f"[min_moving=SHARE], got {item!r}")
    try:
        replace(base, confirm_m=m, confirm_n=n)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"planner {text!r}: {exc}") from None
    return (m, n, static, min_moving)


def _track_canonical(a: tuple[int, int, bool, float]) -> str:
    defaults = TrackPlannerParams()
    base = defaults.tracker
    text = "track" if a[:2] == (base.confirm_m, base.confirm_n) else f"track@{a[0]}/{a[1]}"
    options = ([] if a[2] else ["static=off"]) + \
        ([] if a[3] == defaults.aeb.min_moving else [f"min_moving={_number(a[3])}"])
    return text + (f"[{','.join(options)}]" if options else "")


def _track_factory(args: tuple[int, int, bool, float], follower: PathFollower,
                   params: TrackPlannerParams | None, geometry: VehicleGeometry | None
                   ) -> TrackPlanner:
    params = params or TrackPlannerParams()
    aeb = replace(params.aeb, min_moving=args[3])
    if geometry is not None:
        aeb = replace(aeb, geometry=geometry)
    return TrackPlanner(follower, replace(
        params, static=args[2], aeb=aeb,
        tracker=replace(params.tracker, confirm_m=args[0], confirm_n=args[1])))


#: Every planner by name.
PLANNERS: dict[str, PlannerDef] = {
    "brake": PlannerDef(
        "brakes for clusters in its drive tube; brake@k/n: on an obstacle seen in k of the "
        "last n cycles", _brake_parse,
        lambda a: "brake" if a == (1, 1) else f"brake@{a[0]}/{a[1]}", _brake_factory),
    "track": PlannerDef(
        "tracks clusters, keeps a static grid, brakes by TTC on the nominal plan; "
        "track@m/n: M-of-N confirmation; track[static=off]: no grid; "
        "track[min_moving=0.1]: the Doppler-moving share a track needs to brake", _track_parse,
        _track_canonical, _track_factory),
}


def parse_planner(text: str) -> PlannerSpec:
    """``"brake@2/3"`` -> PlannerSpec("brake", (2, 3)); clear errors for anything else."""
    if not isinstance(text, str):
        raise TypeError(f"a planner is a string like 'brake' or 'brake@2/3', got {text!r}")
    m = _PLANNER_RE.match(text.strip())
    kind = m.group("kind").strip() if m else None
    if kind not in PLANNERS:
        raise ValueError(f"unknown planner {text!r}; valid: "
                         + ", ".join(f"{k} ({d.description})" for k, d in PLANNERS.items()))
    return PlannerSpec(kind, PLANNERS[kind].parse(text, m.group("args"), m.group("options")))


def canonical_planner(text: str) -> str:
    """The one spelling of a planner: ``" brake"``, ``"brake"`` and ``"brake@1/1"`` all give
    ``"brake"``; ``"brake@2/3"`` stays. Raises ValueError for an invalid planner."""
    return parse_planner(text).name


def make_planner(name: str, follower: PathFollower, params: Any = None, *,
                 geometry: VehicleGeometry | None = None) -> Planner:
    """The planner ``name`` wrapped around ``follower``; ``geometry`` (default: that of
    ``params``) is the ego's footprint its obstacle tube follows."""
    spec = parse_planner(name)
    return PLANNERS[spec.kind].factory(spec.args, follower, params, geometry)


def oracle_tracks(truth: Any) -> Tracks:
    """Perfect tracks from ground truth (a ``sim.GroundTruth``): every VRU with its true
    centre, velocity, heading and size, confirmed -- what the ``oracle`` stack hands a
    tracking planner."""
    a = truth.x.shape[0]
    fp = truth.footprints  # (A, 4, 2): corners rear-right, front-right, front-left, rear-left
    half_l = np.hypot(*(fp[:, 1] - fp[:, 0]).T) / 2 if a else np.empty(0)
    half_w = np.hypot(*(fp[:, 2] - fp[:, 1]).T) / 2 if a else np.empty(0)
    return Tracks(np.arange(a, dtype=np.int64), np.asarray(truth.x, float),
                  np.asarray(truth.y, float), np.asarray(truth.vx, float),
                  np.asarray(truth.vy, float), np.asarray(truth.heading, float), half_l, half_w,
                  np.ones(a, bool), np.full(a, 1 << 30, dtype=np.int64), np.zeros(a, np.int64))
