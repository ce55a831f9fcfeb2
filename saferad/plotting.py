"""Bird's-eye plots of one pipeline cycle (matplotlib, no pyplot state: safe headless).

Drawn in the vehicle frame: the ego outline, the drive tube (half width ``w``) and its
insecurity zone (``w + z``) around the leading polyline, raw points coloured by criticality
(filled = kept by the filter, hollow = filtered out), active criticality regions (dashed
circles) and clusters (boxes at their extent, numbered).
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle
from shapely.geometry import LineString, Point

from saferad.clustering import ClusterSummaries
from saferad.params import SaferadParams
from saferad.path import Path
from saferad.pipeline import CycleResult
from saferad.pointcloud import PointCloud


def _tube_polygon(path: Path, params: SaferadParams, half_width: float) -> np.ndarray:
    line = path.leading_polyline(params.d_front, params.d_rear)
    geom = LineString(line) if len(np.unique(line, axis=0)) > 1 else Point(line[0])
    return np.asarray(geom.buffer(half_width, cap_style="flat" if geom.geom_type ==
                                  "LineString" else "round").exterior.coords)


def plot_cycle(ax: Axes, cloud: PointCloud, result: CycleResult | None,
               path: Path | None = None, params: SaferadParams | None = None, *,
               title: str | None = None, clusters: ClusterSummaries | None = None,
               extent: tuple[float, float, float, float] = (-6.0, 25.0, -10.0, 10.0),
               colorbar: bool = True) -> None:
    """Draw one cycle on ``ax`` (VF, m); ``extent`` is (x_min, x_max, y_min, y_max).

    With ``result=None`` (a perception without a pipeline) the raw points are drawn grey
    and ``clusters`` (if given) as boxes.
    """
    params = params or SaferadParams()
    if path is not None:
        zone = _tube_polygon(path, params, params.tube_half_width + params.insecurity_zone)
        tube = _tube_polygon(path, params, params.tube_half_width)
        ax.add_patch(Polygon(zone, closed=True, color="tab:orange", alpha=0.12, lw=0))
        ax.add_patch(Polygon(tube, closed=True, color="tab:orange", alpha=0.30, lw=0,
                             label="drive tube"))
    ax.add_patch(Rectangle((-params.d_rear, -params.ego_width / 2),
                           params.d_front + params.d_rear, params.ego_width,
                           fc="0.6", ec="k", lw=1.0, label="ego"))
    if result is None:
        ax.scatter(cloud.x, cloud.y, c="0.5", s=10, label="radar points", zorder=2)
        cl = clusters if clusters is not None else ClusterSummaries.empty()
    else:
        for i, (x, y, r) in enumerate(zip(result.region_x, result.region_y,
                                          result.region_radius, strict=True)):
            ax.add_patch(Circle((x, y), r, fill=False, ec="tab:red", ls="--", lw=0.8,
                                label="criticality region" if i == 0 else None))
        crit = result.crit
        kept = result.kept
        cmap = matplotlib.colormaps["plasma"]
        sc = ax.scatter(cloud.x[kept], cloud.y[kept], c=crit[kept], cmap=cmap, vmin=0, vmax=1,
                        s=18, edgecolors="k", linewidths=0.3, label="kept", zorder=3)
        ax.scatter(cloud.x[~kept], cloud.y[~kept], facecolors="none",
                   edgecolors=cmap(crit[~kept]), s=14, linewidths=0.8, label="filtered out",
                   zorder=2)
        if colorbar:
            ax.figure.colorbar(sc, ax=ax, label="criticality", shrink=0.8)
        cl = result.clusters if clusters is None else clusters
    pad = 0.15  # m around the extent, so a compact cluster stays visible
    for i in range(len(cl)):
        ax.add_patch(Rectangle((cl.x_min[i] - pad, cl.y_min[i] - pad),
                               cl.x_max[i] - cl.x_min[i] + 2 * pad,
                               cl.y_max[i] - cl.y_min[i] + 2 * pad,
                               fill=False, ec="tab:green", lw=1.5,
                               label="cluster (numbered)" if i == 0 else None))
        ax.annotate(str(i), (cl.x_max[i] + 0.2, cl.y_max[i] + 0.2), color="tab:green",
                    fontsize=8)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (vehicle frame), m")
    ax.set_ylabel("y, m")
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(loc="upper right", fontsize=7)


def new_figure(ncols: int = 1, width: float = 7.0, height: float = 5.0) -> Figure:
    """A figure not registered with pyplot (render with ``fig.savefig``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=(width * ncols, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig
