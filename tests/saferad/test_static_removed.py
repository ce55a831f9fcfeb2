"""CycleResult.static_removed: the points the cascade removed by the static criterion alone."""

from __future__ import annotations

import numpy as np

from saferad import Path, Pipeline, PointCloud, SaferadParams

MOVING = Path.constant_motion(20 / 3.6, 0.0)


def test_static_removed_is_exactly_the_static_criterion_alone():
    # per point: (x, vr_comp, vr, rcs) and whether only the static criterion removed it
    rows = [
        (5.0, 0.0, 0.0, 0.0, True),     # in box, static, passes doppler and RCS
        (5.0, 0.499, 0.0, 0.0, True),   # just below static_vr_min 0.5
        (5.0, 0.5, 0.0, 0.0, False),    # passes static: kept, not removed
        (25.0, 0.0, 0.0, 0.0, False),   # out of the box as well
        (5.0, 0.0, 25.0, 0.0, False),   # fails doppler as well
        (5.0, 0.0, 0.0, -20.0, False),  # below the RCS threshold as well (no region)
    ]
    x, vr_comp, vr, rcs, expected = (np.array(c) for c in zip(*rows, strict=True))
    cloud = PointCloud(x, np.zeros(len(x)), vr, vr_comp, rcs)
    pipe = Pipeline(SaferadParams(rcs_thresh=-10.0), treatment="none")
    r = pipe.step(cloud, (0.0, 0.0, 0.0), MOVING)
    np.testing.assert_array_equal(r.static_removed, expected.astype(bool))
    assert not (r.static_removed & r.kept).any()


def test_region_lifts_decide_what_reaches_the_static_path():
    # a weak static point inside a region: RCS lifted (default) -> removed only as static;
    # static lifted too -> kept, so not in static_removed
    first = PointCloud([8.0], [0.0], [-5.5], [1.0], [0.0])  # critical, moving: births a region
    weak = PointCloud([8.0], [0.0], [0.0], [0.0], [-20.0])
    for lifts, removed in (({"rcs"}, True), ({"rcs", "static"}, False)):
        pipe = Pipeline(SaferadParams(region_lifts=frozenset(lifts)), treatment="posteriori")
        pipe.step(first, (0.0, 0.0, 0.0), MOVING)
        r = pipe.step(weak, (0.0, 0.0, 0.0), MOVING)
        assert r.in_region[0]
        assert bool(r.static_removed[0]) is removed and bool(r.kept[0]) is not removed
