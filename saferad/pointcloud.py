"""One radar cycle's detections as a struct of arrays (SPEC 2).

Required fields (float64, vehicle frame unless said): ``x, y`` (m), ``vr`` (measured radial
velocity, m/s, negative = approaching), ``vr_comp`` (ego-motion-compensated radial velocity,
m/s), ``rcs`` (dBsm). Optional per-point fields: ``timestamp`` (µs), ``sensor_id``,
``label`` (RadarScenes label id), ``track_id``, ``uuid``; any dtype, same length.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numba
import numpy as np

from saferad.validation import float_array, require_finite

REQUIRED_FIELDS: tuple[str, ...] = ("x", "y", "vr", "vr_comp", "rcs")
OPTIONAL_FIELDS: tuple[str, ...] = ("timestamp", "sensor_id", "label", "track_id", "uuid")
#: Alternative names accepted when building from a dict or structured array (RadarScenes).
ALIASES: dict[str, str] = {"vr_compensated": "vr_comp", "label_id": "label"}


_F64 = np.dtype(np.float64)


@numba.njit(cache=True, nogil=True)
def _all_finite(x, y, vr, vr_comp, rcs):
    """Whether every value of the five (equal-length) float vectors is finite."""
    for i in range(x.shape[0]):
        if not (math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(vr[i]) and
                math.isfinite(vr_comp[i]) and math.isfinite(rcs[i])):
            return False
    return True


class PointCloud:
    """Detections of one radar cycle; every field is a 1-D array of the same length ``n``.

    Construction validates: each required field is real and 1-D, all lengths agree, no
    NaN or inf in required fields (the error names the field and the count of bad values).
    Instances are treated as immutable; :meth:`select` and :meth:`concatenate` make new ones.
    """

    __slots__ = (*REQUIRED_FIELDS, *OPTIONAL_FIELDS)

    x: np.ndarray
    y: np.ndarray
    vr: np.ndarray
    vr_comp: np.ndarray
    rcs: np.ndarray

    def __init__(
        self,
        x: Any,
        y: Any,
        vr: Any,
        vr_comp: Any,
        rcs: Any,
        *,
        timestamp: Any = None,
        sensor_id: Any = None,
        label: Any = None,
        track_id: Any = None,
        uuid: Any = None,
    ) -> None:
        values = {"x": x, "y": y, "vr": vr, "vr_comp": vr_comp, "rcs": rcs}
        n = None
        f64 = _F64
        if (type(x) is np.ndarray and x.dtype == f64 and x.ndim == 1 and
                type(y) is np.ndarray and y.dtype == f64 and y.shape == x.shape and
                type(vr) is np.ndarray and vr.dtype == f64 and vr.shape == x.shape and
                type(vr_comp) is np.ndarray and vr_comp.dtype == f64 and
                vr_comp.shape == x.shape and type(rcs) is np.ndarray and rcs.dtype == f64 and
                rcs.shape == x.shape and _all_finite(x, y, vr, vr_comp, rcs)):
            # float64 vectors of one length, all finite: what the checks below accept as
            # they are, in one compiled pass (the common case: clouds the radar made)
            values = {}
            n = x.shape[0]
            for name, arr in (("x", x), ("y", y), ("vr", vr), ("vr_comp", vr_comp),
                              ("rcs", rcs)):
                object.__setattr__(self, name, arr)
        for name, value in values.items():
            arr = float_array(f"PointCloud field {name!r}", value)
            if n is None:
                n = arr.shape[0]
            elif arr.shape[0] != n:
                raise ValueError(
                    f"PointCloud field {name!r} has length {arr.shape[0]}, expected {n} "
                    f"(the length of 'x')")
            require_finite(f"PointCloud field {name!r}", arr)
            object.__setattr__(self, name, arr)
        optional = {"timestamp": timestamp, "sensor_id": sensor_id, "label": label,
                    "track_id": track_id, "uuid": uuid}
        for name, value in optional.items():
            if value is not None:
                arr = value if type(value) is np.ndarray else np.asarray(value)
                if arr.ndim != 1 or arr.shape[0] != n:
                    raise ValueError(
                        f"PointCloud field {name!r} has shape {arr.shape}, expected ({n},)")
                value = arr
            object.__setattr__(self, name, value)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("PointCloud is immutable; use select() or a new PointCloud")

    def __reduce__(self) -> tuple:
        # pickling and copying rebuild through the validating constructor
        return (PointCloud.from_dict, (self.to_dict(),))

    # construction -------------------------------------------------------------------------
    @classmethod
    def empty(cls) -> PointCloud:
        """A cloud with no points."""
        z = np.empty(0)
        return cls(z, z, z, z, z)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PointCloud:
        """Build from a mapping of field name to array (``vr_compensated``, ``label_id`` accepted).

        Unknown keys are an error, so a misspelt field is never silently dropped.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"from_dict needs a mapping of field name to array, got "
                            f"{type(data).__name__}")
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            name = ALIASES.get(key, key)
            if name not in REQUIRED_FIELDS and name not in OPTIONAL_FIELDS:
                raise ValueError(f"unknown PointCloud field {key!r}; valid: "
                                 f"{list(REQUIRED_FIELDS + OPTIONAL_FIELDS)}")
            if name in kwargs:
                raise ValueError(f"PointCloud field {name!r} given twice (as {key!r})")
            kwargs[name] = value
        missing = [f for f in REQUIRED_FIELDS if f not in kwargs]
        if missing:
            raise ValueError(f"PointCloud is missing required field(s) {missing}")
        return cls(**kwargs)

    @classmethod
    def from_structured(cls, array: np.ndarray) -> PointCloud:
        """Build from a numpy structured array; fields other than the known ones are ignored."""
        names = getattr(getattr(array, "dtype", None), "names", None)
        if names is None:
            raise TypeError("from_structured needs a numpy structured array")
        known = {n: array[n] for n in names
                 if ALIASES.get(n, n) in REQUIRED_FIELDS + OPTIONAL_FIELDS}
        return cls.from_dict(known)

    @classmethod
    def concatenate(cls, clouds: Iterable[PointCloud]) -> PointCloud:
        """Points of all ``clouds`` in order; an optional field is kept only if all have it."""
        clouds = list(clouds)
        if not clouds:
            return cls.empty()
        kwargs = {f: np.concatenate([getattr(c, f) for c in clouds]) for f in REQUIRED_FIELDS}
        for f in OPTIONAL_FIELDS:
            parts = [getattr(c, f) for c in clouds]
            if all(p is not None for p in parts):
                kwargs[f] = np.concatenate(parts)
        return cls(**kwargs)

    # access -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return self.x.shape[0]

    def __repr__(self) -> str:
        extra = [f for f in OPTIONAL_FIELDS if getattr(self, f) is not None]
        return f"PointCloud(n={len(self)}, optional={extra})"

    @property
    def xy(self) -> np.ndarray:
        """Positions, shape (n, 2), vehicle frame, m."""
        return np.column_stack((self.x, self.y))

    def select(self, index: Any) -> PointCloud:
        """The points picked by a boolean mask of length ``n`` or an integer index array."""
        index = np.asarray(index)
        if index.dtype == bool and index.shape != (len(self),):
            raise ValueError(f"mask has shape {index.shape}, expected ({len(self)},)")
        kwargs = {f: getattr(self, f)[index] for f in REQUIRED_FIELDS}
        for f in OPTIONAL_FIELDS:
            value = getattr(self, f)
            if value is not None:
                kwargs[f] = value[index]
        return PointCloud(**kwargs)

    def to_dict(self) -> dict[str, np.ndarray]:
        """Field name to array, optional fields only where present."""
        out = {f: getattr(self, f) for f in REQUIRED_FIELDS}
        out.update({f: getattr(self, f) for f in OPTIONAL_FIELDS if getattr(self, f) is not None})
        return out
