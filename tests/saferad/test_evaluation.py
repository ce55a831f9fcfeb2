"""SetCounts: SPEC 10 figures from masks counted by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saferad import SetCounts

T, F_ = True, False


def test_counts_and_figures_by_hand():
    s = SetCounts()
    # 6 points: A = {0,1,2}, B = {1,2,3,4}, F = {0,1,3,5}, C = {1,5}
    s.update(A=np.array([T, T, T, F_, F_, F_]), B=np.array([F_, T, T, T, T, F_]),
             F=np.array([T, T, F_, T, F_, T]), C=np.array([F_, T, F_, F_, F_, T]))
    # 2 more points: A = {0}, B = {0}, F = {0}, C = {0}
    s.update(A=np.array([T, F_]), B=np.array([T, F_]), F=np.array([T, F_]),
             C=np.array([T, F_]))
    d = s.as_dict()
    assert (d["R"], d["A"], d["B"], d["AB"], d["F"], d["C"]) == (8, 4, 5, 3, 5, 3)
    assert (d["BC"], d["B_notF"], d["BF_notC"]) == (2, 2, 1)  # B∩C {1, 0'}; B∖F {2, 4}; {3}
    assert d["recall"] == pytest.approx(3 / 5) and d["precision"] == pytest.approx(3 / 4)
    assert d["f1"] == pytest.approx(2 * 0.75 * 0.6 / 1.35)
    assert d["filter_rate"] == pytest.approx(5 / 8)
    assert (d["false_positives"], d["false_negatives"]) == (1, 2)
    assert d["share_BC"] == pytest.approx(0.4) and d["share_B_not_clustered"] == pytest.approx(0.6)
    assert d["cycles"] == 2
    assert "recall" in s.table() and "60.00 %" in s.table()


def test_empty_counts_give_nan_ratios_and_merge_adds():
    s = SetCounts()
    assert math.isnan(s.recall) and math.isnan(s.f1)
    a, b = SetCounts(R=3, B=1, AB=1, A=2), SetCounts(R=2, B=1, A=0)
    m = a + b
    assert (m.R, m.B, m.AB, m.A) == (5, 2, 1, 2) and m.recall == 0.5


def test_update_rejects_bad_masks():
    s = SetCounts()
    with pytest.raises(ValueError, match="mask B has length 1, expected 2"):
        s.update(A=np.array([T, F_]), B=np.array([T]), F=np.array([T, F_]), C=np.array([T, F_]))
    with pytest.raises(ValueError, match="boolean"):
        s.update(A=np.array([1, 0]), B=np.array([T, F_]), F=np.array([T, F_]),
                 C=np.array([T, F_]))
    with pytest.raises(TypeError, match="needs mask C"):
        s.update(A=np.array([T]), B=np.array([T]), F=np.array([T]))


def test_counts_are_plain_ints_for_json():
    import json

    s = SetCounts()
    m = np.array([T, F_])
    s.update(A=m, B=m, F=m, C=m)
    d = json.loads(json.dumps(s.as_dict()))
    assert d["AB"] == 1 and type(s.AB) is int
