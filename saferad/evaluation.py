"""Open-loop evaluation sets A, B, C, F accumulated over cycles (SPEC 10).

Per cycle over the raw points: A = critical, B = ground-truth critical, F = kept by the
filter, C = clustered. Counts are integers; the ratios derive from them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

COUNT_KEYS: tuple[str, ...] = ("R", "F", "A", "B", "AB", "C", "BC", "B_notF", "BF_notC")


def _ratio(num: int, den: int) -> float:
    return num / den if den else float("nan")


@dataclass
class SetCounts:
    """Running counts of SPEC 10's sets; add cycles with :meth:`update`, merge with ``+``."""

    R: int = 0
    F: int = 0
    A: int = 0
    B: int = 0
    AB: int = 0
    C: int = 0
    BC: int = 0
    B_notF: int = 0
    BF_notC: int = 0
    cycles: int = 0

    def update(self, result: Any = None, B: Any = None, *, A: Any = None, F: Any = None,
               C: Any = None) -> None:
        """Add one cycle: from a ``CycleResult`` (A, F, C taken from it) or explicit masks.

        ``B`` is the ground-truth critical mask of the same cycle, shape (n,), bool.
        """
        if result is not None:
            if A is not None or F is not None or C is not None:
                raise TypeError("give either a CycleResult or the masks A, F, C, not both")
            A, F, C = result.critical, result.kept, result.labels >= 0
        masks = {}
        for name, m in (("A", A), ("B", B), ("F", F), ("C", C)):
            if m is None:
                raise TypeError(f"SetCounts.update needs mask {name}")
            arr = np.asarray(m)
            if arr.dtype != bool or arr.ndim != 1:
                raise ValueError(f"mask {name} must be a 1-D boolean array, got dtype "
                                 f"{arr.dtype} shape {arr.shape}")
            masks[name] = arr
        n = masks["A"].shape[0]
        for name, arr in masks.items():
            if arr.shape[0] != n:
                raise ValueError(f"mask {name} has length {arr.shape[0]}, expected {n}")
        A, B, F, C = masks["A"], masks["B"], masks["F"], masks["C"]
        def cnt(mask: np.ndarray) -> int:  # a Python int: counts stay JSON-serialisable
            return int(np.count_nonzero(mask))

        self.R += n
        self.F += cnt(F)
        self.A += cnt(A)
        self.B += cnt(B)
        self.AB += cnt(A & B)
        self.C += cnt(C)
        self.BC += cnt(B & C)
        self.B_notF += cnt(B & ~F)
        self.BF_notC += cnt(B & F & ~C)
        self.cycles += 1

    def __add__(self, other: SetCounts) -> SetCounts:
        if not isinstance(other, SetCounts):
            return NotImplemented
        return SetCounts(**{f.name: getattr(self, f.name) + getattr(other, f.name)
                            for f in fields(self)})

    # derived figures ---------------------------------------------------------------------
    @property
    def recall(self) -> float:
        return _ratio(self.AB, self.B)

    @property
    def precision(self) -> float:
        return _ratio(self.AB, self.A)

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r > 0 else float("nan")

    @property
    def filter_rate(self) -> float:
        """|F| / |R|: the share of raw points that pass the filter."""
        return _ratio(self.F, self.R)

    def as_dict(self) -> dict[str, float | int]:
        """Counts and every figure of SPEC 10 (shares of B as fractions, not percent)."""
        out: dict[str, float | int] = {k: getattr(self, k) for k in COUNT_KEYS}
        out["cycles"] = self.cycles
        out.update(
            recall=self.recall, precision=self.precision, f1=self.f1,
            filter_rate=self.filter_rate,
            false_positives=self.A - self.AB,  # |A n not B|
            false_negatives=self.B - self.AB,  # |not A n B|
            share_B_notF=_ratio(self.B_notF, self.B),
            share_BC=_ratio(self.BC, self.B),
            share_BF_notC=_ratio(self.BF_notC, self.B),
            share_B_not_clustered=_ratio(self.B - self.BC, self.B),
        )
        return out

    def table(self) -> str:
        """A two-column text table of the figures, percentages where they are shares."""
        d = self.as_dict()
        pct = lambda v: "n/a" if v != v else f"{100 * v:.2f} %"  # noqa: E731
        rows = [
            ("cycles", f"{d['cycles']}"), ("|R| raw points", f"{d['R']}"),
            ("filter rate |F|/|R|", pct(d["filter_rate"])),
            ("|A| critical", f"{d['A']}"), ("|B| ground truth", f"{d['B']}"),
            ("|A n B|", f"{d['AB']}"), ("recall", pct(d["recall"])),
            ("precision", pct(d["precision"])), ("F1", pct(d["f1"])),
            ("|A n not B| false positives", f"{d['false_positives']}"),
            ("|not A n B| false negatives", f"{d['false_negatives']}"),
            ("|B n not F| / |B| filtered out", pct(d["share_B_notF"])),
            ("|B n C| / |B| clustered", pct(d["share_BC"])),
            ("|B n F n not C| / |B| kept, not clustered", pct(d["share_BF_notC"])),
            ("|C| clustered points", f"{d['C']}"),
        ]
        width = max(len(r[0]) for r in rows)
        return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)
