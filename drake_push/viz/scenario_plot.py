"""``drake-push scenario plot``: a top-down view of a scenario for the people writing one.

Drawn in the world plane (metres): the supports (the surfaces objects stand on, shaded by height),
the immovable obstacles (hatched), every object's outline (movable ones coloured, fixed ones grey)
with its pose uncertainty (a circle of 2 ``sigma_xy`` about the centre and the outline turned by
+-2 ``sigma_theta``), the robot base, the camera and where it looks, and the task: the push as an
arrow of its distance, the grasp or search target marked.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from shapely import affinity

from drake_push.core.paths import figure_path
from drake_push.core.world import WorldModel
from drake_push.viz.figures import save_figure

#: Uncertainty drawn at this many standard deviations.
N_SIGMA = 2.0


def _rings(geometry) -> list[np.ndarray]:
    polys = getattr(geometry, "geoms", [geometry])
    return [np.asarray(p.exterior.coords) for p in polys if not p.is_empty]


def plot_scenario(world: WorldModel, path: str | Path, title: str | None = None) -> dict:
    """Draw ``world`` from above into ``path`` (PNG, PDF or SVG by suffix); returns what was drawn."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn
    from matplotlib.patches import Circle, Polygon  # matplotlib loads only when a figure is drawn

    path = figure_path(path)
    task = world.scenario.task
    fig, ax = plt.subplots(figsize=(7, 7))
    heights = sorted({s.z for s in world.supports.values()})
    cmap = plt.get_cmap("YlOrBr")
    stacked: dict[tuple, list] = {}  # supports above one another (shelves) share one label
    for sup in world.supports.values():
        shade = cmap(0.25 + 0.5 * heights.index(sup.z) / max(1, len(heights) - 1))
        for ring in _rings(sup.region_W):
            ax.add_patch(Polygon(ring[:, :2], closed=True, facecolor=shade, edgecolor="0.4", lw=0.8,
                                 alpha=0.6, zorder=1))
        stacked.setdefault(tuple(np.round(sup.region_W.bounds, 3)), []).append(sup)
    for (x0, y0, _, _), sups in stacked.items():
        text = "\n".join(f"{s.name} z {s.z:.2f} m" for s in sorted(sups, key=lambda s: s.z))
        ax.annotate(text, (x0, y0), xytext=(3, 3), textcoords="offset points", fontsize=6.5,
                    color="0.3", va="bottom", zorder=2)
    for box in world.obstacles:
        for ring in _rings(box.footprint_W):
            ax.add_patch(Polygon(ring, closed=True, facecolor="0.75", edgecolor="k", hatch="//", lw=1,
                                 zorder=3))
        ax.annotate(box.name, tuple(box.center_W[:2]), fontsize=7, ha="center", zorder=6)
    targets = {t for t in (task.grasp_target, task.search_target,
                           task.push.target if task.push is not None else None) if t}
    colours = plt.get_cmap("tab10")
    for i, obj in enumerate(world.objects.values()):
        colour = colours(i % 10) if obj.movable else "0.5"
        x, y, theta = obj.pose
        fp = obj.footprint_W()
        for ring in _rings(fp):
            ax.add_patch(Polygon(ring, closed=True, facecolor=colour, edgecolor="k",
                                 lw=2.0 if obj.name in targets else 0.8, alpha=0.55, zorder=4))
        if obj.sigma_theta > 0:
            for sign in (-1, 1):
                turned = affinity.rotate(fp, sign * N_SIGMA * obj.sigma_theta, origin=(x, y),
                                         use_radians=True)
                for ring in _rings(turned):
                    ax.plot(*ring.T, color=colour, lw=0.7, ls="--", zorder=4)
        if obj.sigma_xy > 0:
            ax.add_patch(Circle((x, y), N_SIGMA * obj.sigma_xy, fill=False, edgecolor=colour, lw=1.2,
                                ls=":", zorder=5))
        ax.plot([x, x + 0.03 * math.cos(theta)], [y, y + 0.03 * math.sin(theta)], color="k", lw=1, zorder=5)
        label = obj.name + ("" if obj.movable else " (fixed)")
        ax.annotate(label, (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8, zorder=6)
    drawn_task = []
    if task.push is not None:
        t = world.object(task.push.target)
        a = math.radians(task.push.approach_deg)
        d = np.array([math.cos(a), math.sin(a)])
        start = t.pose[:2] - d * (task.push.standoff + 0.05)
        ax.annotate("", xy=tuple(start + d * task.push.distance), xytext=tuple(start),
                    arrowprops={"arrowstyle": "->", "color": "C3", "lw": 2}, zorder=7)
        ax.plot([], [], color="C3", lw=2, label=f"push: {task.push.distance:.2f} m at "
                f"{task.push.approach_deg:g} deg toward {task.push.target}")
        drawn_task.append("push")
    for what, name, marker in (("grasp", task.grasp_target, "*"), ("search", task.search_target, "X")):
        if name:
            p = world.object(name).pose
            ax.plot(p[0], p[1], marker, color="C3", ms=14, mec="k", zorder=8, ls="",
                    label=f"{what} target: {name}")
            drawn_task.append(what)
    base = world.X_WB.translation()
    ax.plot(base[0], base[1], "s", color="k", ms=10, zorder=8, ls="", label="robot base")
    if world.camera is not None:
        p_WC = world.camera.X_WC.translation()
        forward = world.camera.X_WC.rotation().matrix()[:, 2]
        ax.plot(p_WC[0], p_WC[1], "^", color="C0", ms=10, mec="k", zorder=8, ls="", label="camera")
        if np.hypot(*forward[:2]) > 1e-6:
            f = forward[:2] / np.hypot(*forward[:2]) * 0.15
            ax.annotate("", xy=(p_WC[0] + f[0], p_WC[1] + f[1]), xytext=(p_WC[0], p_WC[1]),
                        arrowprops={"arrowstyle": "->", "color": "C0"}, zorder=8)
    ax.plot([], [], color="0.3", ls=":", label=f"{N_SIGMA:g} sigma_xy position uncertainty")
    ax.plot([], [], color="0.3", ls="--", label=f"outline turned by +-{N_SIGMA:g} sigma_theta")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.08)
    ax.set_xlabel("x (m, world; away from the robot)")
    ax.set_ylabel("y (m, world)")
    ax.set_title(title or f"{world.scenario.name}: top view")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return {"figure": str(path), "supports": len(world.supports), "objects": len(world.objects),
            "obstacles": len(world.obstacles), "task": drawn_task}
