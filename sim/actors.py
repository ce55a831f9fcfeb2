"""Target classes and scripted vulnerable road users (VRUs).

A VRU walks or rides a polyline of waypoints with a speed profile of piecewise-linear speed
in time, so its state at any time is closed-form and scenarios can time it exactly (start,
walk, stop, wait, go). :class:`ActorSet` packs many VRUs into padded arrays and evaluates
all of them at many times in one vectorised call; the world and the radar use it to query
states at physics sub-steps, radar scan times and plan times alike.

Not here: the ego (``sim.world``) and radar physics (``sim.radar``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from saferad.radarscenes import Label  # RadarScenes raw label ids

#: Scattering models a target class may use (see ``sim.radar.scatterers``).
SCATTER_MODELS = ("outline", "pedestrian", "cyclist", "diffuse", "group")


@dataclass(frozen=True)
class TargetClass:
    """Physical and radar properties of one kind of target.

    Sizes in m (``length`` along the heading, ``width`` across, ``height`` the top, which
    occludes rays below it and scales body segments), RCS in dBsm. Sources: radar-model and
    radar-calibration notes; [K] marks an engineering assumption.

    - ``rcs_mean, rcs_std, rcs_clip``: whole-target log-normal RCS, drawn once per target,
      shared among its scatterers.
    - ``swerling``: per-cycle fluctuation of every scatterer, 0, 1 or 3.
    - ``model``: ``outline`` (scatterers every ``spacing`` m along the visible edges),
      ``diffuse`` (scatterers inside the footprint, one per ``spacing``² m²),
      ``pedestrian``, ``group`` or ``cyclist`` (body segments with gait micro-Doppler).
    - ``z_range``: heights of outline / diffuse scatterers (m).
    - ``aspect_db``: loss when the ray grazes a face, ``aspect_db * sin^2(incidence)`` [K].
    - ``centres``: share of a box vehicle's RCS (outline model, label CAR or TRUCK) in its
      dominant scattering centres — the two wheel houses of the flank facing the sensor and
      the bumper / lamp corner nearest it, or the specular point of a face whose normal slab
      holds the sensor (Bühren & Yang 2006; ``sim.radar.scatterers.centre_layout``); the
      outline shares the rest as without it. 0: no centres (every class but the large
      vehicle, radar19, docs/experiments/README.md).
    - ``wheelbase``, ``hub_height``: a box vehicle's axle spacing and wheel-hub height (its
      tyre's radius), m: where the wheel houses of its dominant centres are; both > 0 when
      ``centres`` > 0, the wheelbase shorter than the length (0: unknown).
    """

    name: str
    label: int
    length: float
    width: float
    height: float
    rcs_mean: float
    rcs_std: float
    rcs_clip: tuple[float, float]
    swerling: int
    model: str = "outline"
    spacing: float = 0.5
    z_range: tuple[float, float] = (0.2, 1.0)
    aspect_db: float = 0.0
    centres: float = 0.0
    wheelbase: float = 0.0
    hub_height: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length", "width", "height", "spacing"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.swerling not in (0, 1, 3):
            raise ValueError(f"swerling must be 0, 1 or 3, got {self.swerling}")
        if self.model not in SCATTER_MODELS:
            raise ValueError(f"model must be one of {SCATTER_MODELS}, got {self.model!r}")
        if self.rcs_std < 0 or self.aspect_db < 0:
            raise ValueError("rcs_std and aspect_db must be >= 0")
        lo, hi = self.rcs_clip
        if not lo <= hi:
            raise ValueError(f"rcs_clip must be (low, high) with low <= high, got {self.rcs_clip}")
        z0, z1 = self.z_range
        if not 0 <= z0 <= z1:
            raise ValueError(f"z_range must be (low, high) with 0 <= low <= high, got "
                             f"{self.z_range}")
        if self.label not in set(Label):
            raise ValueError(f"label must be a RadarScenes raw id 0..11, got {self.label}")
        if isinstance(self.centres, bool) or not isinstance(self.centres, (int, float)):
            raise TypeError(f"centres must be a number, got {self.centres!r}")
        if not 0.0 <= self.centres < 1.0:
            raise ValueError(f"centres must be in [0, 1), got {self.centres!r}")
        if self.centres > 0.0 and not (self.model == "outline"
                                       and self.label in (Label.CAR, Label.TRUCK)):
            raise ValueError(f"centres > 0 needs a box vehicle (outline model, label CAR or "
                             f"TRUCK), got {self.name!r}")
        for name in ("wheelbase", "hub_height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f"{name} must be a number, got {v!r}")
            if not v >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {v!r}")
        if self.centres > 0.0 and not (0.0 < self.wheelbase < self.length
                                       and 0.0 < self.hub_height < self.height):
            raise ValueError(f"centres > 0 needs 0 < wheelbase < length and 0 < hub_height < "
                             f"height, got {self.wheelbase!r}, {self.hub_height!r} for "
                             f"{self.name!r}")


#: Adult pedestrian: Euro NCAP EPTa box 0.60 (along the heading) x 0.50 x 1.80 m (Vector
#: catalogue `NCAP_Adult`, ncap-scenarios notes section 2); whole-body RCS +2.4 +- 4 dBsm:
#: RadarScenes' own per-detection RCS summed at 10 m (2.2 detections x the log-normal mean
#: of -4.5 +- 5.5 dBsm), the rule the car's +21 follows; 3GPP TR 38.901's human model
#: (mean -1.37, sigma 3.94) is within 1 sigma. Segments Swerling I (Nakagami m = 1, Lee 2016).
PEDESTRIAN = TargetClass("pedestrian", Label.PEDESTRIAN, 0.60, 0.50, 1.80, 2.4, 4.0,
                         (-8.0, 10.0), 1, model="pedestrian")
#: Child: Euro NCAP EPTc box 0.711 x 0.298 x 1.154 m (`NCAP_Child`, same notes); 3 dB below
#: an adult (radar-model notes).
CHILD = TargetClass("child", Label.PEDESTRIAN, 0.711, 0.298, 1.154, -4.4, 4.0, (-15.0, 3.0), 1,
                    model="pedestrian")
#: Pedestrian group (members not separable): 1.2 x 1.6 m, three adults [K]; +7.2 +- 3 dBsm,
#: RadarScenes' group detections summed at 10 m as for the adult (5.0 x the mean).
GROUP = TargetClass("pedestrian_group", Label.PEDESTRIAN_GROUP, 1.2, 1.6, 1.75, 7.2, 3.0,
                    (-2.0, 14.0), 1, model="group")
#: Cyclist: Euro NCAP EBTa bicycle box 1.89 x 0.50 m (`NCAP_Bicycle`), 1.7 m with the rider;
#: RCS +2 +- 5 dBsm [K] (-7..+5 from behind, ACEA 2018,
#: larger side-on), frame Swerling III, segments with wheel and pedal micro-Doppler.
CYCLIST = TargetClass("cyclist", Label.BICYCLE, 1.89, 0.5, 1.7, 2.0, 5.0, (-7.0, 12.0), 3,
                      model="cyclist")
#: Passenger car (moving or parked): 4.5 x 1.8 x 1.5 m; whole-car +21 +- 5 dBsm, the sum over
#: RadarScenes' detections of a car at 10 m (6.5 x +3.5 dBsm mean, ±7 dB spread) [K; above
#: MathWorks' 10 dBsm point target], Swerling III scatterers every 0.3 m of visible outline
#: at 0.2-1.0 m [K].
#: Wheels (for dominant centres, off on cars: radar19): wheelbase 2.7 m [K, compact cars
#: 2.6-2.8 m], hub at the radius of a 205/55 R16 tyre, 0.2032 + 0.55 x 0.205 = 0.316 m.
CAR = TargetClass("car", Label.CAR, 4.5, 1.8, 1.5, 21.0, 5.0, (6.0, 34.0), 3,
                  spacing=0.3, z_range=(0.2, 1.0), aspect_db=6.0, wheelbase=2.7,
                  hub_height=0.316)
#: Parked car: a car; labelled CAR in the simulator's labels, STATIC in RadarScenes'.
PARKED_CAR = TargetClass("parked_car", Label.CAR, 4.5, 1.8, 1.5, 21.0, 5.0, (6.0, 34.0), 3,
                         spacing=0.3, z_range=(0.2, 1.0), aspect_db=6.0, wheelbase=2.7,
                         hub_height=0.316)


def _panel_area(length: float, width: float, z_range: tuple[float, float]) -> float:
    """Body-panel area (m²) of a box vehicle's outline: perimeter times panel height."""
    return 2.0 * (length + width) * (z_range[1] - z_range[0])


def _panels(height: float) -> tuple[float, float]:
    """Heights of a van's or large vehicle's body panels: from 0.3 m to 0.5 m below its top
    (roof edge, roof units) [K, the convention of the earlier 7 x 2.4 x 3 m class]."""
    return (0.3, height - 0.5)


#: RCS per m² of body panel of vans and large vehicles, dBsm: the earlier 7 x 2.4 x 3 m
#: class's +25 dBsm [K] over its 41.4 m² of panels (0.3-2.5 m); a box vehicle's whole RCS
#: is this times its own panel area (:func:`_panel_area`), i.e. the same RCS per scatterer
#: at the same spacing. Spread +- 5 dB and the clip (-10, +13 dB about the mean) as that
#: class's.
_BOX_DB_PER_M2 = 25.0 - 10.0 * math.log10(_panel_area(7.0, 2.4, (0.3, 2.5)))


def _box_vehicle(name: str, label: int, length: float, width: float, height: float,
                 wheelbase: float, hub_height: float, centres: float = 0.0) -> TargetClass:
    z = _panels(height)
    db = _BOX_DB_PER_M2 + 10.0 * math.log10(_panel_area(length, width, z))
    return TargetClass(name, label, length, width, height, db, 5.0, (db - 10.0, db + 13.0), 3,
                       spacing=0.15, z_range=z, aspect_db=6.0, centres=centres,
                       wheelbase=wheelbase, hub_height=hub_height)


#: Large vehicle, RadarScenes' class (raw labels LARGE_VEHICLE, TRUCK, BUS, TRAIN merged;
#: radarscenes-format notes section 6): a 12 m solo bus or full-size rigid truck, 12.0 x
#: 2.55 x 3.1 m. EU Directive 96/53/EC as amended (2002/7/EC, 2015/719), Annex I: a motor
#: vehicle other than a bus at most 12.00 m long, every vehicle at most 2.55 m wide and
#: 4.00 m high (transportxxl.eu's table of the directive's dimensions); the standard city
#: bus is the 12 m solo bus, e.g. the Mercedes-Benz Citaro, 12,135 x 2,550 mm (Daimler
#: vehicle profile, 2013) and Citaro LE Ü 12,170 x 2,550 x 3,120 mm with its air
#: conditioning (Daimler technical information). The height is the bus's [K: a rigid box
#: truck is taller, up to the 4 m limit; the class's mix of trucks, buses and trains is not
#: known here, radar13]. Labelled TRUCK (a vehicle outline for the radar, like CAR).
#: Panels 0.3-2.6 m (:func:`_panels`), scatterers every 0.15 m (ribs, panels, wheels) [K];
#: whole RCS by panel area (``_BOX_DB_PER_M2``): 66.9 m², +27.1 +- 5 dBsm.
#: Dominant centres (radar19, 2026-12-24): 90 % of the RCS in the two wheel houses of the
#: facing flank and the nearest bumper corner (or a face's specular point). A bus's or box
#: truck's sides are flat panels: a flat plate's specular lobe is λ / L wide, 0.02° for a 12 m
#: flank at 3.9 mm (Knott, Shaeffer & Tuley, Radar Cross Section, ch. 5-6), so away from
#: broadside the panels return little and wheel houses, corners and edges dominate; a car's
#: doubly curved body has a specular point at every aspect (no centres on cars: with them the
#: near car rows collapse, radar19). The 0.9 share was one of three fixed before measuring
#: (0.9 / 0.97 / 0.99); applying it to the large vehicle alone was chosen after seeing the
#: runs and confirmed on five fresh object seeds (docs/experiments/README.md). Wheelbase
#: 5,845 mm and 275/70 R 22.5 tyres of the Citaro (Daimler technical information): hub at
#: 0.2858 + 0.70 x 0.275 = 0.478 m.
LARGE_VEHICLE = _box_vehicle("large_vehicle", Label.TRUCK, 12.0, 2.55, 3.1, 5.845, 0.478,
                             centres=0.9)
#: Panel van, a parked vehicle of the lot (sim/lot.py): a mid-size van that fits a 5 m bay,
#: the Mercedes-Benz Vito (447, 2014) compact length 4,895 mm, width 1,928 mm, height at
#: most 1,910 mm (goauto.com.au review 2015, probuildermag.co.uk launch report). Labelled
#: CAR: RadarScenes' vans are cars (its large-vehicle class is trucks, buses, trains).
#: Panels 0.3-1.41 m, scatterers every 0.15 m, RCS by panel area as the large vehicle's:
#: 15.2 m², +20.6 +- 5 dBsm.
#: Wheels (no centres, see the large vehicle): the Vito compact's 3,200 mm wheelbase [K],
#: hub at a 225/55 R17's radius 0.216 + 0.55 x 0.225 = 0.340 m [K, tyre size].
VAN = _box_vehicle("van", Label.CAR, 4.895, 1.928, 1.91, 3.2, 0.340)
#: Wall / facade segment (10 m, 0.3 m thick, 2.5 m): +15 +- 3 dBsm, structure (joints,
#: windows, pipes) as scatterers every 0.25 m [K].
WALL = TargetClass("wall", Label.STATIC, 10.0, 0.3, 2.5, 15.0, 3.0, (0.0, 25.0), 3,
                   spacing=0.15, z_range=(0.1, 2.5), aspect_db=10.0)
#: Building façade behind the lot's boundary wall (10 m segment, 10 m tall: three storeys of
#: about 3.3 m [K]), seen from inside the lot only above the wall's top (a ray from the
#: sensor at 0.5 m to a point below it crosses the wall lower still): scatterers over
#: 2.5-10 m, with the wall's reflectivity per unit area (+15 dBsm per 10 m x 2.5 m) over
#: that 7.5 m, +19.8 +- 3 dBsm; the wall's shadow and the elevation beam thin them further.
#: Scatterers every 0.3 m [K] (every 0.15 m, as the wall's, gives the same scene within 3 %
#: at 15 % more radar time). Not a multipath mirror: paths from the lot's low targets to it
#: cross the wall.
_BUILDING_H = 10.0
_BUILDING_DB = 10.0 * math.log10((_BUILDING_H - WALL.height) / WALL.height)
BUILDING = TargetClass("building", Label.STATIC, 10.0, 0.3, _BUILDING_H,
                       WALL.rcs_mean + _BUILDING_DB, 3.0,
                       (WALL.rcs_clip[0] + _BUILDING_DB, WALL.rcs_clip[1] + _BUILDING_DB), 3,
                       spacing=0.3, z_range=(WALL.height, _BUILDING_H), aspect_db=10.0)
#: Concrete pillar 0.6 x 0.6 m [K]: +8 +- 3 dBsm.
PILLAR = TargetClass("pillar", Label.STATIC, 0.6, 0.6, 2.5, 8.0, 3.0, (0.0, 15.0), 3,
                     spacing=0.3, z_range=(0.1, 2.5), aspect_db=3.0)
#: Kerb segment 5 m x 0.15 m x 0.15 m [K]: -2 +- 3 dBsm per segment, low scatterers.
KERB = TargetClass("kerb", Label.STATIC, 5.0, 0.15, 0.15, -2.0, 3.0, (-10.0, 6.0), 3,
                   spacing=0.5, z_range=(0.02, 0.15), aspect_db=6.0)
#: Lamp / sign pole 0.12 m, 3 m tall [K]: +3 +- 3 dBsm.
POLE = TargetClass("pole", Label.STATIC, 0.12, 0.12, 3.0, 3.0, 3.0, (-5.0, 10.0), 3,
                   spacing=0.1, z_range=(0.1, 2.0))
#: Tree trunk in a planted strip, 0.3 m thick, 5 m with the crown (which occludes) [K]:
#: +2 +- 3 dBsm, scatterers 0.1-2.5 m. Estimate: a cylinder of radius a much longer than
#: the first Fresnel zone sqrt(λR) returns about 2 pi a R |Γ|² (the cylinder formula
#: 2 pi a L² / λ with L² = λR; Knott, Shaeffer & Tuley, *Radar Cross Section*, ch. 5);
#: a = 0.15 m at R = 10 m gives 9.4 m² for a conductor, and wet wood (ε_r ≈ 6, |Γ|² ≈ 0.18)
#: 1.7 m² ≈ +2.3 dBsm.
TREE = TargetClass("tree", Label.STATIC, 0.3, 0.3, 5.0, 2.0, 3.0, (-6.0, 10.0), 3,
                   spacing=0.15, z_range=(0.1, 2.5))
#: Steel bollard at a row end, 0.15 m x 1.0 m [K]: +5 +- 3 dBsm (the trunk's estimate for
#: a conductor, a = 0.075 m at 10 m: 4.7 m² ≈ +6.7 dBsm, less the part under the beam).
BOLLARD = TargetClass("bollard", Label.STATIC, 0.15, 0.15, 1.0, 5.0, 3.0, (-4.0, 12.0), 3,
                      spacing=0.1, z_range=(0.1, 1.0))
#: Window or door reveal in a façade, 0.1 m x 0.1 m, its frame corners at 0.8-2.2 m [K]:
#: +2 +- 4 dBsm, the trihedral corner of a frame with 5 cm edges, 4 pi a^4 / (3 λ²) =
#: 1.7 m² ≈ +2.3 dBsm at 76.5 GHz (Knott, Shaeffer & Tuley, ch. 5), weaker off its axis.
REVEAL = TargetClass("reveal", Label.STATIC, 0.1, 0.1, 2.5, 2.0, 4.0, (-10.0, 10.0), 3,
                     spacing=0.1, z_range=(0.8, 2.2), aspect_db=10.0)
#: Hedge / planted strip [K]: diffuse scatterers, -4 +- 3 dBsm per 5 m x 1 m, Swerling I.
VEGETATION = TargetClass("vegetation", Label.STATIC, 5.0, 1.0, 1.2, -4.0, 3.0, (-12.0, 4.0),
                         1, model="diffuse", spacing=0.3, z_range=(0.1, 1.2))

VRU_CLASSES: dict[str, TargetClass] = {c.name: c for c in (PEDESTRIAN, CHILD, GROUP, CYCLIST)}


@dataclass(frozen=True)
class SpeedProfile:
    """Speed as a piecewise-linear function of time: knots ``times`` (s, increasing) and
    ``speeds`` (m/s, >= 0). Speed is 0 before the first knot and holds the last value after
    the last; travelled distance is the exact integral (piecewise quadratic)."""

    times: tuple[float, ...]
    speeds: tuple[float, ...]

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        v = np.asarray(self.speeds, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size < 1:
            raise ValueError(f"times and speeds must be 1-D of equal length >= 1, got "
                             f"{t.shape} and {v.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ValueError("times and speeds must be finite")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"times must be strictly increasing, got {self.times}")
        if np.any(v < 0):
            raise ValueError(f"speeds must be >= 0, got {self.speeds}")

    @classmethod
    def walk(cls, speed: float, path_length: float, *, t_start: float = 0.0, accel: float = 1.0,
             stops: Sequence[tuple[float, float]] = ()) -> SpeedProfile:
        """Start at ``t_start``, accelerate at ``accel`` to ``speed``, walk, stop (decelerating
        at ``accel``) exactly at each arc length ``s`` of ``stops = [(s, wait_s), ...]``, wait,
        go again, and stop at the end of the path (``path_length``, m).
        """
        if not speed > 0 or not accel > 0:
            raise ValueError(f"speed and accel must be > 0, got {speed}, {accel}")
        if not path_length > 0:
            raise ValueError(f"path_length must be > 0, got {path_length}")
        marks = [(float(s), float(w)) for s, w in stops]
        for s, w in marks:
            if not 0 < s < path_length or w < 0:
                raise ValueError(f"stop ({s}, {w}) must have 0 < s < path_length and wait >= 0")
        if any(b[0] <= a[0] for a, b in zip(marks, marks[1:], strict=False)):
            raise ValueError("stops must be in increasing arc length")
        ends = [s for s, _ in marks] + [float(path_length)]
        waits = [w for _, w in marks] + [0.0]
        times, speeds = [], []
        t, s0 = float(t_start), 0.0
        for s_end, wait in zip(ends, waits, strict=True):
            d = s_end - s0
            ramp = speed * speed / accel  # distance to accelerate and brake at full speed
            if d >= ramp:
                v_peak, t_ramp, t_cruise = speed, speed / accel, (d - ramp) / speed
            else:  # never reaches full speed: a triangle
                v_peak = math.sqrt(d * accel)
                t_ramp, t_cruise = v_peak / accel, 0.0
            times += [t, t + t_ramp]
            speeds += [0.0, v_peak]
            if t_cruise > 0:
                times.append(t + t_ramp + t_cruise)
                speeds.append(v_peak)
            t = t + 2 * t_ramp + t_cruise
            times.append(t)
            speeds.append(0.0)
            t += wait
            s0 = s_end
        # merge knots at equal times (a zero wait): keep the later
        out_t, out_v = [], []
        for ti, vi in zip(times, speeds, strict=True):
            if out_t and ti <= out_t[-1] + 1e-12:
                out_v[-1] = vi
            else:
                out_t.append(ti)
                out_v.append(vi)
        return cls(tuple(out_t), tuple(out_v))

    def time_at(self, s: float) -> float:
        """The first time (s) at which the travelled distance reaches ``s`` m (the inverse
        of the profile's distance; ValueError if it never does)."""
        t = np.asarray(self.times, dtype=float)
        v = np.asarray(self.speeds, dtype=float)
        if s <= 0:
            return float(t[0])
        done = 0.0
        for i in range(t.size - 1):
            dt = t[i + 1] - t[i]
            seg = 0.5 * (v[i] + v[i + 1]) * dt
            if done + seg >= s - 1e-12 and seg > 0:
                rest, k = s - done, (v[i + 1] - v[i]) / dt
                if abs(k) < 1e-12:
                    return float(t[i] + rest / v[i])
                # v_i tau + k tau^2 / 2 = rest, the root on [0, dt]
                tau = (-v[i] + math.sqrt(max(v[i] * v[i] + 2 * k * rest, 0.0))) / k
                return float(t[i] + min(max(tau, 0.0), dt))
            done += seg
        if v[-1] > 0:
            return float(t[-1] + (s - done) / v[-1])
        raise ValueError(f"the profile never covers {s} m (it stops after {done:.3f} m)")


@dataclass(frozen=True)
class VRU:
    """A scripted vulnerable road user: class, waypoints (world frame, m) and speed profile.

    The actor stands at the first waypoint until its profile starts and at the last once the
    path is used up. ``track_id`` is stable for the episode (RadarScenes-style 36-char id is
    derived from it by the world when not given).
    """

    kind: TargetClass
    waypoints: tuple[tuple[float, float], ...]
    profile: SpeedProfile
    track_id: str = ""

    def __post_init__(self) -> None:
        w = np.asarray(self.waypoints, dtype=float)
        if w.ndim != 2 or w.shape[1] != 2 or w.shape[0] < 2:
            raise ValueError(f"waypoints must have shape (K >= 2, 2), got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ValueError("waypoints must be finite")
        if np.any(np.hypot(*np.diff(w, axis=0).T) <= 0):
            raise ValueError("consecutive waypoints must differ")

    @property
    def path_length(self) -> float:
        w = np.asarray(self.waypoints, dtype=float)
        return float(np.hypot(*np.diff(w, axis=0).T).sum())

    @classmethod
    def walking(cls, kind: TargetClass, waypoints: Sequence[Sequence[float]], speed: float, *,
                t_start: float = 0.0, accel: float = 1.0,
                stops: Sequence[tuple[float, float]] = (), track_id: str = "") -> VRU:
        """A VRU walking ``waypoints`` at ``speed`` with :meth:`SpeedProfile.walk`."""
        wp = tuple((float(x), float(y)) for x, y in waypoints)
        length = float(np.hypot(*np.diff(np.asarray(wp), axis=0).T).sum())
        return cls(kind, wp, SpeedProfile.walk(speed, length, t_start=t_start, accel=accel,
                                               stops=stops), track_id)


@dataclass
class ActorStates:
    """States of ``A`` actors at times of shape ``T`` (arrays of shape ``T + (A,)``).

    ``x, y`` centre (world, m), ``heading`` (rad), ``vx, vy`` (world, m/s), ``speed`` (m/s),
    ``s`` arc length travelled (m).
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    speed: np.ndarray
    s: np.ndarray


@dataclass
class ActorSet:
    """Many VRUs packed into padded arrays for vectorised evaluation."""

    vrus: tuple[VRU, ...]
    _knot_t: np.ndarray = field(init=False, repr=False)
    _knot_v: np.ndarray = field(init=False, repr=False)
    _knot_s: np.ndarray = field(init=False, repr=False)
    _wp: np.ndarray = field(init=False, repr=False)
    _cum: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.vrus = tuple(self.vrus)
        n = len(self.vrus)
        kmax = max((len(v.profile.times) for v in self.vrus), default=1)
        wmax = max((len(v.waypoints) for v in self.vrus), default=2)
        kt = np.full((n, kmax), np.inf)
        kv = np.zeros((n, kmax))
        ks = np.zeros((n, kmax))
        wp = np.zeros((n, wmax, 2))
        cum = np.full((n, wmax), np.inf)
        for i, v in enumerate(self.vrus):
            t = np.asarray(v.profile.times)
            sp = np.asarray(v.profile.speeds)
            k = t.size
            kt[i, :k], kv[i, :k] = t, sp
            kv[i, k:] = sp[-1]
            seg = 0.5 * (sp[1:] + sp[:-1]) * np.diff(t)
            ks[i, :k] = np.concatenate(([0.0], np.cumsum(seg)))
            ks[i, k:] = ks[i, k - 1]
            w = np.asarray(v.waypoints)
            m = w.shape[0]
            wp[i, :m], wp[i, m:] = w, w[-1]
            cum[i, :m] = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(w, axis=0).T))))
        self._knot_t, self._knot_v, self._knot_s, self._wp, self._cum = kt, kv, ks, wp, cum
        self.length = np.array([v.kind.length for v in self.vrus])
        self.width = np.array([v.kind.width for v in self.vrus])
        self.path_length = np.array([v.path_length for v in self.vrus])
        self._last_seg = np.array([len(v.waypoints) - 2 for v in self.vrus], dtype=int)
        # per polyline segment: heading and its cos / sin, evaluated by numpy as the
        # per-time definition does (element-wise, so the same values)
        d = wp[:, 1:] - wp[:, :-1]
        self._seg_heading = np.arctan2(d[..., 1], d[..., 0])  # (A, W - 1)
        self._seg_cos, self._seg_sin = np.cos(self._seg_heading), np.sin(self._seg_heading)
        # packed for the kernel (fewer arguments: less dispatch per call)
        self._knots = np.stack([kt, kv, ks])  # (3, A, K)
        self._per_actor = np.stack([self.path_length, self._last_seg.astype(float)])
        self._seg = np.stack([self._seg_heading, self._seg_cos, self._seg_sin])

    def __len__(self) -> int:
        return len(self.vrus)

    def states(self, t) -> ActorStates:
        """All actors at times ``t`` (any shape ``T``, s); arrays of shape ``T + (A,)``.

        Compiled (:func:`_states_kernel`, issue 15); the values are those of the numpy
        definition in ``tests/sim/test_actor_kernel.py`` bit for bit."""
        t = np.asarray(t, dtype=float)
        out = _states_kernel(t.reshape(-1), self._knots, self._wp, self._cum,
                             self._per_actor, self._seg)
        if t.ndim == 1:
            return ActorStates(*out)
        shape = t.shape + (len(self.vrus),)
        return ActorStates(*(out[i].reshape(shape) for i in range(7)))


@numba.njit(cache=True, nogil=True)
def _states_kernel(t, knots, wp, cum, per_actor, seg_tab):
    """Per time ``t[k]`` and actor ``i``: ``x, y, heading, vx, vy, speed, s`` (the fields of
    :class:`ActorStates`) in ``out[:, k, i]``; ``knots`` (3, A, K) the knot times, speeds and
    distances, ``per_actor`` (2, A) path length and last segment, ``seg_tab`` (3, A, W - 1)
    per segment heading, cos and sin; with the element-wise arithmetic of the numpy
    definition (same operations in the same order; ``np.clip`` as ``min(max(.))`` with NaN
    kept; headings and their cos/sin come from per-segment tables made by numpy)."""
    kt, kv, ks = knots[0], knots[1], knots[2]
    n_t, n_a = t.shape[0], kt.shape[0]
    n_k, n_w = kt.shape[1], cum.shape[1]
    out = np.empty((7, n_t, n_a))
    for k in range(n_t):
        tk = t[k]
        for i in range(n_a):
            j = -1
            for q in range(n_k):
                if kt[i, q] <= tk:
                    j += 1
            jc = min(max(j, 0), n_k - 1)
            t0, v0, s0 = kt[i, jc], kv[i, jc], ks[i, jc]
            jn = min(jc + 1, n_k - 1)
            t1, v1 = kt[i, jn], kv[i, jn]
            dt = tk - t0
            slope = (v1 - v0) / (t1 - t0) if (np.isfinite(t1) and jn > jc) else 0.0
            speed = v0 + slope * dt
            s = s0 + v0 * dt + 0.5 * slope * dt * dt
            if j < 0:
                speed = 0.0
                s = 0.0
            plen = per_actor[0, i]
            if not np.isnan(s):
                s = s if s > 0.0 else 0.0
                s = s if s < plen else plen
            if s >= plen:
                speed = 0.0
            m = -1
            for q in range(n_w):
                if cum[i, q] <= s:
                    m += 1
            seg = min(max(m, 0), int(per_actor[1, i]))
            c0, c1 = cum[i, seg], cum[i, seg + 1]
            seglen = c1 - c0 if np.isfinite(c1) else 1.0
            f = (s - c0) / seglen
            if not np.isnan(f):
                f = f if f > 0.0 else 0.0
                f = f if f < 1.0 else 1.0
            p0x, p0y = wp[i, seg, 0], wp[i, seg, 1]
            p1x, p1y = wp[i, seg + 1, 0], wp[i, seg + 1, 1]
            out[0, k, i] = p0x + f * (p1x - p0x)
            out[1, k, i] = p0y + f * (p1y - p0y)
            out[2, k, i] = seg_tab[0, i, seg]
            out[3, k, i] = speed * seg_tab[1, i, seg]
            out[4, k, i] = speed * seg_tab[2, i, seg]
            out[5, k, i] = speed
            out[6, k, i] = s
    return out
