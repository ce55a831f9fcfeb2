"""The bird's-eye plot and the synthetic generators used by the demo and benchmarks."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle

from saferad import Path, Pipeline, PointCloud
from saferad.plotting import new_figure, plot_cycle
from saferad.synthetic import crossing_sequence, random_frame


def test_plot_draws_one_circle_per_active_region_and_one_box_per_cluster():
    pipe = Pipeline()
    plan = Path.constant_motion(5.0, 0.1)
    c = PointCloud([8.0, 8.3, 8.1, 8.4], [0.2, 0.1, -0.2, 0.3], [-4.0] * 4, [1.0] * 4,
                   [-5.0, -14.0, -16.0, -12.0])
    pipe.step(c, (0.0, 0.0, 0.0), plan)
    r = pipe.step(c, (0.0, 0.0, 0.0), plan)
    fig = new_figure()
    ax = fig.subplots()
    plot_cycle(ax, c, r, plan)
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == r.n_active_regions == 4
    assert len(r.clusters) == 1
    assert sum(t.get_text() == "0" for t in ax.texts) == 1


def test_random_frame_has_exactly_n_points_and_is_reproducible():
    a = random_frame(370, np.random.default_rng(1))
    b = random_frame(370, np.random.default_rng(1))
    assert len(a) == 370
    np.testing.assert_array_equal(a.x, b.x)


def test_crossing_sequence_geometry_and_truth():
    v_ego, v_ped, heading = 15 / 3.6, 1.4, np.deg2rad(120.0)
    seq = crossing_sequence(n_cycles=80, seed=3, conflict_time=4.0, cycle_time=0.05)
    meet_x = 3.8 + v_ego * 4.0  # the ego's front bumper at t = 4 s
    for c in (seq[0], seq[40], seq[-1]):
        assert c.ego_pose == (v_ego * c.time, 0.0, 0.0)
        left = 4.0 - c.time
        expected = (meet_x - v_ped * np.cos(heading) * left, -v_ped * np.sin(heading) * left)
        assert np.allclose(c.pedestrian_xy, expected)
    for c in seq:  # truth marks pedestrian detections only
        assert np.all(c.cloud.label[c.truth] == 7)
    # t = 0: in 3 s the ego front reaches 16.6 m, the pedestrian is still beyond 21 m
    assert not seq[0].truth.any()
    assert seq[-1].truth.any()  # 0.05 s before the meeting
