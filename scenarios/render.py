"""Bird's-eye animations of closed-loop episodes (matplotlib, GIF through Pillow).

Each frame is one perception cycle seen from the ego (vehicle frame): the drive tube of the
published plan, radar points coloured by criticality (hollow = filtered out), criticality
regions, clusters, and the true footprints of the VRUs (blue; red when in conflict) and of
parked cars (grey).
"""

from __future__ import annotations

from pathlib import Path as FsPath

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.patches import Polygon

from saferad.frames import world_to_vehicle
from saferad.plotting import new_figure, plot_cycle
from saferad.units import KMH_PER_MPS
from scenarios.episode import EpisodeResult


def _draw_footprints(ax, footprints: np.ndarray, pose, **style) -> None:
    for corners in footprints:
        x, y = world_to_vehicle(corners[:, 0], corners[:, 1], pose)
        ax.add_patch(Polygon(np.column_stack((x, y)), closed=True, **style))


def render_episode(result: EpisodeResult, out: str | FsPath, *, every: int = 2,
                   fps: float | None = None,
                   extent: tuple[float, float, float, float] = (-8.0, 22.0, -11.0, 11.0)
                   ) -> FsPath:
    """Write ``result``'s trace (run with ``trace=True``) as a GIF at ``out``.

    ``every`` keeps one cycle in so many; ``fps`` defaults to real time.
    """
    if not result.trace:
        raise ValueError("the episode has no trace: run it with trace=True")
    if not isinstance(every, int) or every < 1:
        raise ValueError(f"every must be a positive integer, got {every!r}")
    frames = result.trace[::every]
    if len(frames) > 1:
        dt = (frames[1].t - frames[0].t)
    else:
        dt = 0.1
    fps = fps or 1.0 / dt
    fig = new_figure(width=7.5, height=5.5)
    ax = fig.subplots()
    outcome = (f"contact at {result.impact_speed_mps * KMH_PER_MPS:.1f} km/h" if result.contact
               else f"no contact, min gap {result.min_gap_m:.2f} m")

    def draw(i: int) -> None:
        c = frames[i]
        ax.clear()
        _draw_footprints(ax, c.static_footprints, c.ego_pose, fc="0.85", ec="0.6", lw=0.5)
        conflict = c.vru_in_conflict
        plot_cycle(ax, c.cloud, c.result, c.plan, clusters=c.clusters, extent=extent,
                   colorbar=False,
                   title=(f"{result.scenario} / {result.stack}, seed {result.seed}: "
                          f"t = {c.t:.2f} s, v = {c.ego_speed * KMH_PER_MPS:.1f} km/h"
                          f"{', BRAKING' if c.braking else ''}\n{outcome}"))
        for k, fp in enumerate(c.vru_footprints):
            _draw_footprints(ax, fp[None], c.ego_pose, fill=False,
                             ec="tab:red" if conflict[k] else "tab:blue", lw=1.5)

    anim = FuncAnimation(fig, draw, frames=len(frames))
    out = FsPath(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    return out
