from __future__ import annotations

import numpy as np
import pytest

from sim import World, lively_lot
from sim.geometry import boxes_overlap
from sim.scenario import EgoSpec, LotLayout, Scenario, StaticObject


def test_layout_spots_by_hand():
    lay = LotLayout(aisle_length=10.0, aisle_width=6.0, spot_width=2.5, spot_depth=5.0,
                    rows_per_side=2)
    spots = lay.spot_centres()
    assert spots.shape == (16, 3)  # 4 bays per row, 2 rows per side, 2 sides
    np.testing.assert_allclose(spots[:4, 0], [-3.75, -1.25, 1.25, 3.75])
    np.testing.assert_allclose(spots[:4, 1], -5.5)  # right side, first row: 3 + 2.5
    np.testing.assert_allclose(spots[4:8, 1], -10.5)
    np.testing.assert_allclose(spots[8:12, 1], 5.5)
    assert lay.spot_index(1, 0, 2) == 10
    assert lay.half_depth == 13.0
    with pytest.raises(ValueError, match="no spot"):
        lay.spot_index(0, 0, 0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lively_lot_is_consistent(seed):
    sc = lively_lot(np.random.default_rng(seed), n_parked=30)
    kinds = [v.kind.name for v in sc.vrus]
    assert kinds.count("pedestrian") == 5 and kinds.count("cyclist") == 2
    assert kinds.count("child") == 1 and kinds.count("pedestrian_group") == 1
    w = World(sc, seed=seed)
    assert w.n_parked == 30 and not set(w.parked_spots.tolist()) & set(sc.free_spots)
    # over 30 s no VRU ever stands inside a parked car or a wall, nor leaves the lot
    t = np.arange(0.0, 30.0, 0.1)
    st = w.actors.states(t)
    box = (st.x[..., None], st.y[..., None], st.heading[..., None],
           (w.actors.length / 2)[:, None], (w.actors.width / 2)[:, None])
    assert not boxes_overlap(box, w.statics.box).any()
    lay = sc.layout
    assert np.all(np.abs(st.x) < lay.spots_per_row * lay.spot_width / 2 + 1)
    assert np.all(np.abs(st.y) < lay.half_depth)
    assert np.ptp(st.s, axis=0).min() > 1.0  # everyone moves at some point


def test_lively_lot_is_reproducible():
    a = lively_lot(np.random.default_rng(4))
    b = lively_lot(np.random.default_rng(4))
    assert a == b
    assert a != lively_lot(np.random.default_rng(5))


def test_bad_scenarios_are_clear():
    with pytest.raises(ValueError, match="spot index 999 out of range"):
        Scenario(free_spots=(999,))
    with pytest.raises(ValueError, match="n_parked must be in"):
        Scenario(n_parked=1000)
    with pytest.raises(ValueError, match="accel_range"):
        EgoSpec(accel_range=(1.0, 2.0))
    with pytest.raises(TypeError, match="kind must be a TargetClass"):
        StaticObject("car", 0.0, 0.0)
    with pytest.raises(TypeError, match="statics must hold"):
        Scenario(statics=((1, 2),))
    with pytest.raises(ValueError, match="bays for crossers"):
        lively_lot(np.random.default_rng(0), n_pedestrians=60)
