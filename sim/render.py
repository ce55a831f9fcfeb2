"""Pictures of the world: highway-env frames with radar overlays, matplotlib bird's-eye
views and animated GIFs.

:class:`Renderer` draws with highway-env's graphics (``WorldSurface``, ``RoadGraphics``,
``VehicleGraphics``) on an offscreen pygame surface and adds what highway-env cannot draw
(highway-env notes section 6): radar points coloured by RCS or criticality, the drive tube
of a plan and cluster boxes. Headless: ``SDL_VIDEODRIVER=dummy`` gives black frames in
highway-env, so ``offscreen`` is set when the variable is unset. Camera fixed on the lot;
as in highway-env, +y points down in the picture.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from saferad.frames import vehicle_to_world
from saferad.units import KMH_PER_MPS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from saferad import Path
    from sim.scan import RadarScan
    from sim.world import World

#: RCS range (dBsm) of the point colour map.
RCS_RANGE = (-30.0, 20.0)


def _pygame():
    os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    return pygame


def _colours(values: np.ndarray, lo: float, hi: float, cmap: str) -> np.ndarray:
    from matplotlib import colormaps

    t = np.clip((np.asarray(values, dtype=float) - lo) / (hi - lo), 0.0, 1.0)
    return (colormaps[cmap](t)[:, :3] * 255).astype(np.uint8)


def plan_footprints(world: World, path: Path, pose=None, margin: float = 0.0) -> np.ndarray:
    """Ego footprints (corners, shape (N + 1, 4, 2), world) along ``path`` from ``pose``."""
    from sim.geometry import box_corners

    pose = world.ego.pose if pose is None else pose
    xv = np.concatenate(([0.0], path.x))
    yv = np.concatenate(([0.0], path.y))
    yaw = np.concatenate(([0.0], path.yaw)) + pose[2]
    xw, yw = vehicle_to_world(xv, yv, pose)
    return box_corners(*world.ego_spec.geometry.box(xw, yw, yaw, margin))


class Renderer:
    """Draws frames of ``width`` x ``height`` px showing the whole lot.

    The renderer owns the highway-env mirror of the world (:func:`sim.hwenv.build_road`,
    rebuilt when it is handed another world, synced on every frame)."""

    def __init__(self, width: int = 800, height: int = 450) -> None:
        if width < 16 or height < 16:
            raise ValueError(f"frame must be at least 16 x 16 px, got {width} x {height}")
        self.size = (int(width), int(height))
        self._surface = None
        self._road = None
        self._road_world: World | None = None

    def road(self, world: World):
        """The highway-env ``Road`` mirroring ``world`` now."""
        from sim.hwenv import build_road, sync_road

        if self._road is None or self._road_world is not world:
            self._road, self._road_world = build_road(world), world
        sync_road(self._road, world)
        return self._road

    def _setup(self, world: World):
        pg = _pygame()
        from highway_env.road.graphics import WorldSurface

        lay = world.scenario.layout
        hx = lay.spots_per_row * lay.spot_width / 2 + 3.0
        hy = lay.half_depth + 3.0
        surf = WorldSurface(self.size, 0, pg.Surface(self.size))
        surf.scaling = min(self.size[0] / (2 * hx), self.size[1] / (2 * hy))
        surf.centering_position = [0.5, 0.5]
        surf.move_display_window_to(np.array([0.0, 0.0]))
        return surf

    def frame(self, world: World, scan: RadarScan | None = None, *,
              values: np.ndarray | None = None, path: Path | None = None,
              clusters=None) -> np.ndarray:
        """An RGB frame, shape ``(height, width, 3)``, uint8.

        ``scan``: detections to draw (world positions ``x_seq, y_seq``), coloured by RCS, or
        by ``values`` in [0, 1] (e.g. criticality) when given; ``path``: a ``saferad.Path``
        in the ego's current vehicle frame, drawn as the translucent drive tube; ``clusters``:
        ``saferad.ClusterSummaries`` in the ego's current vehicle frame, drawn as boxes.
        """
        pg = _pygame()
        from highway_env.road.graphics import RoadGraphics
        from highway_env.vehicle.graphics import VehicleGraphics

        if self._surface is None:
            self._surface = self._setup(world)
        surf = self._surface
        road = self.road(world)
        RoadGraphics.display(road, surf)
        RoadGraphics.display_road_objects(road, surf, offscreen=True)
        for v in road.vehicles:
            VehicleGraphics.display(v, surf, offscreen=True)
        if path is not None:
            layer = pg.Surface(self.size, pg.SRCALPHA)
            for quad in plan_footprints(world, path):
                pg.draw.polygon(layer, (80, 160, 255, 60), [surf.vec2pix(p) for p in quad])
            surf.blit(layer, (0, 0))
        if clusters is not None and len(clusters):
            for i in range(len(clusters)):
                xs = np.array([clusters.x_min[i], clusters.x_max[i], clusters.x_max[i],
                               clusters.x_min[i]])
                ys = np.array([clusters.y_min[i], clusters.y_min[i], clusters.y_max[i],
                               clusters.y_max[i]])
                wx, wy = vehicle_to_world(xs, ys, world.ego.pose)
                pg.draw.polygon(surf, (255, 255, 255),
                                [surf.pos2pix(a, b) for a, b in zip(wx, wy, strict=True)], 2)
        if scan is not None and len(scan):
            if values is not None:
                if len(values) != len(scan):
                    raise ValueError(f"values has {len(values)} entries, scan {len(scan)}")
                cols = _colours(values, 0.0, 1.0, "autumn_r")
            else:
                cols = _colours(scan.rcs, *RCS_RANGE, "viridis")
            r = max(2, surf.pix(0.15))
            for x, y, col in zip(scan.x_seq.tolist(), scan.y_seq.tolist(), cols.tolist(),
                                 strict=True):
                pg.draw.circle(surf, col, surf.pos2pix(x, y), r)
        return np.ascontiguousarray(pg.surfarray.array3d(surf).transpose(1, 0, 2))


def birdseye(world: World, scan: RadarScan | None = None, *, path: Path | None = None,
             ax=None) -> Figure:
    """A matplotlib bird's-eye view (y up, world frame): bays, parked cars, walls, VRUs,
    the ego, radar points coloured by RCS and the drive tube of ``path``."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    from sim.hwenv import COLORS

    if ax is None:
        fig, ax = plt.subplots(figsize=(10, 6))
    else:
        fig = ax.figure
    gt = world.ground_truth()
    lay = world.scenario.layout
    spots = lay.spot_centres()
    bays = [[(x - lay.spot_width / 2, y - lay.spot_depth / 2), (x + lay.spot_width / 2,
             y - lay.spot_depth / 2), (x + lay.spot_width / 2, y + lay.spot_depth / 2),
             (x - lay.spot_width / 2, y + lay.spot_depth / 2)] for x, y, _ in spots]
    ax.add_collection(PolyCollection(bays, facecolors="none", edgecolors="0.7", lw=0.5))
    kinds = world.statics.kinds
    cols = [np.array(COLORS.get(k.name, (128, 128, 128))) / 255 for k in kinds]
    ax.add_collection(PolyCollection(list(gt.static_footprints), facecolors=cols,
                                     edgecolors="k", lw=0.5))
    vcols = [np.array(COLORS.get(v.kind.name, (230, 60, 60))) / 255 for v in world.scenario.vrus]
    if len(vcols):
        ax.add_collection(PolyCollection(list(gt.footprints), facecolors=vcols, edgecolors="k",
                                         lw=0.5))
    if path is not None:
        ax.add_collection(PolyCollection(list(plan_footprints(world, path)),
                                         facecolors=(0.3, 0.6, 1.0, 0.15), edgecolors="none"))
    ax.add_collection(PolyCollection([gt.ego_footprint], facecolors=np.array(COLORS["ego"]) / 255,
                                     edgecolors="k"))
    if scan is not None and len(scan):
        sc = ax.scatter(scan.x_seq, scan.y_seq, c=scan.rcs, s=6, cmap="viridis",
                        vmin=RCS_RANGE[0], vmax=RCS_RANGE[1], zorder=5)
        fig.colorbar(sc, ax=ax, label="RCS (dBsm)", shrink=0.7)
    hx = lay.spots_per_row * lay.spot_width / 2 + 2
    ax.set_xlim(-hx, hx)
    ax.set_ylim(-lay.half_depth - 2, lay.half_depth + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"t = {world.t:.2f} s, ego {world.ego.v * KMH_PER_MPS:.1f} km/h")
    return fig


def save_gif(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: float = 10.0) -> None:
    """Write RGB frames (each ``(H, W, 3)`` uint8) as an animated GIF."""
    from PIL import Image

    frames = list(frames)
    if not frames:
        raise ValueError("save_gif needs at least one frame")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    images[0].save(os.fspath(path), save_all=True, append_images=images[1:],
                   duration=int(round(1000 / fps)), loop=0)


def episode_gif(world: World, steps: int, path: str | os.PathLike, *, accel: float = 0.0,
                steer: float = 0.0, every: int = 1, size: tuple[int, int] = (640, 360)) -> int:
    """Step ``world`` ``steps`` times with a constant command and save a GIF of it; returns
    the frame count."""
    ren = Renderer(*size)
    frames = []
    for k in range(steps):
        world.step(accel, steer)
        if k % every == 0:
            frames.append(ren.frame(world, world.merged_scan()))
    save_gif(frames, path, fps=1.0 / (world.dt * every))
    return len(frames)
