from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from sim_fixtures import bare_world, standing

from saferad import Path
from sim import PEDESTRIAN, World, lively_lot
from sim.render import Renderer, birdseye, episode_gif, save_gif


@pytest.fixture
def busy_world():
    w = World(lively_lot(np.random.default_rng(0), n_parked=12), seed=0)
    for _ in range(4):
        w.step(0.5, 0.0)
    return w


def test_frame_is_a_real_picture_with_overlays(busy_world):
    ren = Renderer(400, 240)
    plain = ren.frame(busy_world)
    assert plain.shape == (240, 400, 3) and plain.dtype == np.uint8
    assert len(np.unique(plain.reshape(-1, 3), axis=0)) > 5 and plain.mean() > 40
    scan = busy_world.merged_scan()
    assert len(scan) > 20
    with_pts = ren.frame(busy_world, scan)
    assert np.count_nonzero(np.any(with_pts != plain, axis=-1)) > 50
    tube = ren.frame(busy_world, path=Path.constant_motion(3.0, 0.2))
    assert np.count_nonzero(np.any(tube != plain, axis=-1)) > 200
    crit = ren.frame(busy_world, scan, values=np.linspace(0, 1, len(scan)))
    assert not np.array_equal(crit, with_pts)  # coloured by criticality, not RCS
    with pytest.raises(ValueError, match="values has"):
        ren.frame(busy_world, scan, values=np.zeros(3))


def test_frame_follows_the_ego():
    ren = Renderer(400, 240)
    w = bare_world([standing(PEDESTRIAN, 5.0, 5.0)], ego=(-10.0, 0.0, 0.0, 5.0))
    a = ren.frame(w)
    for _ in range(10):
        w.step(0.0, 0.0)
    b = ren.frame(w)
    green = np.array([50, 200, 0])
    ca = np.argwhere(np.all(a == green, axis=-1))[:, 1].mean()
    cb = np.argwhere(np.all(b == green, axis=-1))[:, 1].mean()
    # 5 m at the lot-fitting scale (400 px / 46 m ≈ 8.7 px/m): about 43 px to the right
    assert 30 < cb - ca < 55


def test_birdseye_and_gif(busy_world, tmp_path):
    fig = birdseye(busy_world, busy_world.merged_scan(), path=Path.constant_motion(2.0, 0.0))
    png = tmp_path / "bev.png"
    fig.savefig(png)
    img = np.asarray(Image.open(png).convert("RGB"))
    assert img.std() > 20
    n = episode_gif(busy_world, 6, tmp_path / "ep.gif", accel=0.3, every=2, size=(200, 120))
    assert n == 3
    gif = Image.open(tmp_path / "ep.gif")
    assert gif.n_frames == 3 and gif.size == (200, 120)
    with pytest.raises(ValueError, match="at least one frame"):
        save_gif([], tmp_path / "x.gif")


def test_headless_render_sets_offscreen_driver_and_draws(tmp_path):
    import os
    import subprocess
    import sys

    code = (
        "import os, numpy as np\n"
        "from sim import World, lively_lot\n"
        "from sim.render import Renderer\n"
        "w = World(lively_lot(np.random.default_rng(1), n_parked=5), seed=1)\n"
        "f = Renderer(160, 90).frame(w)\n"
        "n = len(np.unique(f.reshape(-1, 3), axis=0))\n"
        "print(os.environ['SDL_VIDEODRIVER'], int(f.mean()), n)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out[0] == "offscreen"
    assert int(out[1]) > 40 and int(out[2]) > 5


def test_cluster_boxes_are_drawn(busy_world):
    from saferad.clustering import ClusterSummaries

    ren = Renderer(400, 240)
    plain = ren.frame(busy_world)
    one = np.array([1.0])
    clusters = ClusterSummaries(one * 8, one * 0, one * 6, one * 10, one * -1, one * 1,
                                np.array([4]), one * 0.5, one * 0.0)
    boxed = ren.frame(busy_world, clusters=clusters)
    changed = np.any(boxed != plain, axis=-1)
    assert np.count_nonzero(changed) > 40
    assert np.all(boxed[changed] == 255)  # white outlines only
