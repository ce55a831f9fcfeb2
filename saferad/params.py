"""Every tunable number of the SAFERad algorithm, with the defaults of docs/algorithm.md.

One frozen dataclass, validated on construction. Nothing else in :mod:`saferad` hard-codes
an algorithm constant.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

from saferad.units import KMH_PER_MPS
from saferad.validation import (
    finite_float,
    min_pts_critical,
    non_negative_int,
    positive_float,
    positive_int,
)
from saferad.vehicle import DEFAULT_VEHICLE, VehicleGeometry

#: Filter criteria of the conventional cascade (SPEC 6), by name.
FILTER_CRITERIA: tuple[str, ...] = ("box", "static", "doppler", "rcs")


@dataclass(frozen=True)
class SaferadParams:
    """Parameters of criticality, filtering, criticality regions and clustering (SPEC 1-9).

    Parameters
    ----------
    vehicle : saferad.vehicle.VehicleGeometry, default RadarScenes' test vehicle
        The ego's footprint (width ``W`` 1.9 m, rear axle to front / rear bumper 3.8 / 1.0 m;
        the vehicle frame origin is the rear-axle centre). Read as ``ego_width``,
        ``d_front``, ``d_rear``; :meth:`replace` accepts those three names too.
    tube_safety_margin : float, default 0.1
        Safety zone added to ``W/2`` for the drive tube half width ``w``, m.
    insecurity_zone : float, default 2.0
        Width ``z`` of the zone beyond ``w`` where tube criticality falls to 0, m.
    v_max : float, default 30 km/h
        Domain speed at which velocity criticality saturates, m/s.
    t_react : float, default 1.0
        Reaction time of the distance criticality, s.
    a_brake : float, default 5.0
        Braking ability of the distance criticality, m/s^2.
    crit_thresh : float, default 0.1
        A point is critical when ``crit >= crit_thresh`` (the paper's F1-optimum is 0.35).
    box_x, box_y : (float, float), default (-20, 20), (-10, 10)
        Inclusive box filter in the vehicle frame, m.
    static_vr_min : float, default 0.5
        A point passes the static criterion when ``|vr_comp| >= static_vr_min``, m/s.
    doppler_vr_max : float, default 20.0
        A point passes the doppler criterion when ``|vr| <= doppler_vr_max``, m/s.
    rcs_thresh : float, default -10.0
        A point passes the RCS criterion when ``rcs >= rcs_thresh``, dBsm.
    region_radii : tuple of float, default (0.2, 0.4, 0.6, 0.8, 1.0)
        Radius of a criticality region at ages 1..t_life, m; ``t_life = len(region_radii)``.
    region_lifts : frozenset of str, default {"rcs"}
        Filter criteria waived for points inside an active region (subset of
        ``FILTER_CRITERIA``).
    eps : float, default 1.0
        DBSCAN neighbourhood radius, m (inclusive).
    min_pts : int, default 4
        DBSCAN core-point threshold, the point itself included (scikit-learn's ``min_samples``).
    vel_crit_offset, vel_crit_span : float, default 0.4, 1.1
        Velocity metric (SPEC 5): ``clip((|vr_comp| - offset) / span, 0, 1)``, m/s.

    Extensions (SPEC 14; the defaults switch each off and reproduce SPEC 4-9 bit for bit):

    accumulate : int, default 1
        ``K``, cycles (pipeline steps) whose kept points join one DBSCAN (14.1): cycle ``t``
        clusters ``F_t`` with the kept points of cycles ``t-K+1 .. t-1``, stored as world
        positions and re-projected into cycle ``t``'s vehicle frame. ``K >= 1``.
    min_pts_critical : int or None, default None
        ``m``, criticality-adaptive clustering (14.2): points with ``crit >= crit_thresh``
        weigh ``min_pts / m`` in DBSCAN's core test (scikit-learn's ``sample_weight``), so
        ``m`` critical points make a core point. Points; ``2 <= m <= min_pts``. Points of
        earlier cycles (14.1, and [decided] 14.3's too) weigh by the ``crit`` of their own
        cycle.
    a_priori : int, default 0
        ``N``, cycles of the a-priori ring buffer (14.3): buffered raw points of cycles
        ``t-N .. t-1`` that passed their own cycle's box, static and doppler criteria and lie
        within ``eps`` (world frame) of a critical point of cycle ``t`` join cycle ``t``'s
        DBSCAN. ``N >= 0``.
    cfar_lift_db : float, default 0.0
        ``Delta T``, threshold lowering at the sensor (14.5), dB >= 0: the radar lowers its
        detection threshold by this much inside the stack's active and prior regions of the
        previous cycle. The pipeline itself does not use it; the simulator's episode loop
        hands it to the radar.
    """

    vehicle: VehicleGeometry = DEFAULT_VEHICLE
    tube_safety_margin: float = 0.1
    insecurity_zone: float = 2.0
    v_max: float = 30.0 / KMH_PER_MPS
    t_react: float = 1.0
    a_brake: float = 5.0
    crit_thresh: float = 0.1
    box_x: tuple[float, float] = (-20.0, 20.0)
    box_y: tuple[float, float] = (-10.0, 10.0)
    static_vr_min: float = 0.5
    doppler_vr_max: float = 20.0
    rcs_thresh: float = -10.0
    region_radii: tuple[float, ...] = (0.2, 0.4, 0.6, 0.8, 1.0)
    region_lifts: frozenset[str] = field(default_factory=lambda: frozenset({"rcs"}))
    eps: float = 1.0
    min_pts: int = 4
    vel_crit_offset: float = 0.4
    vel_crit_span: float = 1.1
    accumulate: int = 1
    min_pts_critical: int | None = None
    a_priori: int = 0
    cfar_lift_db: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise values once, here
        if not isinstance(self.vehicle, VehicleGeometry):
            raise TypeError(f"vehicle must be a VehicleGeometry, got {type(self.vehicle).__name__}")
        for name in ("v_max", "eps", "insecurity_zone", "a_brake", "vel_crit_span"):
            set_(self, name, positive_float(name, getattr(self, name)))
        for name in ("tube_safety_margin", "t_react", "static_vr_min",
                     "doppler_vr_max", "vel_crit_offset"):
            set_(self, name, positive_float(name, getattr(self, name), allow_zero=True))
        set_(self, "rcs_thresh", finite_float("rcs_thresh", self.rcs_thresh))
        crit = finite_float("crit_thresh", self.crit_thresh)
        if not 0.0 < crit <= 1.0:
            raise ValueError(f"crit_thresh must be in (0, 1], got {crit}")
        set_(self, "crit_thresh", crit)
        for name in ("box_x", "box_y"):
            set_(self, name, _interval(name, getattr(self, name)))
        radii = self.region_radii
        if isinstance(radii, (str, bytes)) or not hasattr(radii, "__len__") or len(radii) == 0:
            raise ValueError(f"region_radii must be a non-empty sequence, got {radii!r}")
        set_(self, "region_radii",
             tuple(positive_float(f"region_radii[{i}]", r) for i, r in enumerate(radii)))
        lifts = self.region_lifts
        if isinstance(lifts, str):
            lifts = {lifts}
        unknown = sorted(set(lifts) - set(FILTER_CRITERIA))
        if unknown:
            raise ValueError(
                f"region_lifts has unknown criteria {unknown}; valid: {list(FILTER_CRITERIA)}")
        set_(self, "region_lifts", frozenset(lifts))
        set_(self, "min_pts", positive_int("min_pts", self.min_pts))
        set_(self, "accumulate", positive_int("accumulate", self.accumulate))
        set_(self, "a_priori", non_negative_int("a_priori", self.a_priori))
        if self.min_pts_critical is not None:
            set_(self, "min_pts_critical", min_pts_critical(self.min_pts_critical, self.min_pts))
        set_(self, "cfar_lift_db",
             positive_float("cfar_lift_db", self.cfar_lift_db, allow_zero=True))

    @property
    def ego_width(self) -> float:
        """Ego width ``W``, m (``vehicle.width``)."""
        return self.vehicle.width

    @property
    def d_front(self) -> float:
        """Rear axle to the front bumper, m (``vehicle.d_front``)."""
        return self.vehicle.d_front

    @property
    def d_rear(self) -> float:
        """Rear axle to the rear bumper, m (``vehicle.d_rear``)."""
        return self.vehicle.d_rear

    @property
    def tube_half_width(self) -> float:
        """Drive tube half width ``w = W/2 + safety margin``, m."""
        return 0.5 * self.ego_width + self.tube_safety_margin

    @property
    def region_lifetime(self) -> int:
        """``t_life``: the number of cycles a region stays active."""
        return len(self.region_radii)

    def replace(self, **changes: Any) -> SaferadParams:
        """A copy with ``changes`` applied (and validated); ``ego_width``, ``d_front`` and
        ``d_rear`` change the vehicle's width and bumper distances."""
        valid = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - valid - set(_GEOMETRY))
        if unknown:
            raise TypeError(f"unknown SaferadParams field(s) {unknown}; valid: {sorted(valid)}")
        geometry = {_GEOMETRY[k]: changes.pop(k) for k in list(changes) if k in _GEOMETRY}
        if geometry:
            changes["vehicle"] = replace(changes.get("vehicle", self.vehicle), **geometry)
        return replace(self, **changes)

    def as_flat_dict(self) -> dict[str, Any]:
        """Every parameter by name, the vehicle as ``ego_width, d_front, d_rear`` (the
        perception does not use the wheelbase); the replay's results document uses it."""
        out: dict[str, Any] = {"ego_width": self.ego_width, "d_front": self.d_front,
                               "d_rear": self.d_rear}
        for f in fields(self):
            if f.name != "vehicle":
                out[f.name] = getattr(self, f.name)
        return out


#: Old spellings of the vehicle's fields, accepted by :meth:`SaferadParams.replace`.
_GEOMETRY: dict[str, str] = {"ego_width": "width", "d_front": "d_front", "d_rear": "d_rear"}


def _interval(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}") from None
    lo, hi = finite_float(f"{name}[0]", lo), finite_float(f"{name}[1]", hi)
    if not lo < hi:
        raise ValueError(f"{name} must have low < high, got ({lo}, {hi})")
    return (lo, hi)
