"""Capture-region figures: thesis Fig. 2.3 b-d (``plot capture``) and Fig. 2.5a
(``validate capture --plot``)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from shapely.geometry import Polygon

from drake_push.capture.geometry import theta_period
from drake_push.capture.region import DEFAULT_PROXIMAL, region_for, region_outline
from drake_push.core.errors import InputError
from drake_push.core.objects import object_type
from drake_push.core.robot_facts import Preshape
from drake_push.plant.hand import hand_footprint
from drake_push.viz.figures import save_figure


def plot_capture(object_name: str, distances: list[float], path: str | Path, box: str = "poptart_box",
                 proximal: float = DEFAULT_PROXIMAL) -> dict:
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn
    from matplotlib.transforms import ScaledTranslation  # with matplotlib, when a figure is drawn

    if not distances or any(not (0 < d <= 1.0) for d in distances):
        raise InputError(f"--distances must be in (0, 1] m, got {distances}")
    if theta_period(object_type(object_name)) != 0.0:
        raise InputError(f"{object_name}: panels (b, c) need a rotationally symmetric object (a cylinder)")
    t0 = time.perf_counter()
    region = region_for(object_name, proximal)
    box_region = region_for(box, proximal)
    build = time.perf_counter() - t0
    hand = hand_footprint(Preshape(0.0, proximal), region.spec.band)
    fig = plt.figure(figsize=(15, 5))
    ax_b = fig.add_subplot(1, 3, 1)
    ax_c = fig.add_subplot(1, 3, 2)
    ax_d = fig.add_subplot(1, 3, 3, projection="3d")
    for ax in (ax_b, ax_c):
        for P in hand.polygons:
            ax.fill(*np.vstack([P, P[:1]]).T, color="0.6")
        ax.set_aspect("equal")
        ax.set_xlabel("x_h (push direction) [m]")
        ax.set_ylabel("y_h [m]")
    D = region.d_max
    y, lo, hi = region_outline(region, D)
    direct = region.s_star[np.isin(region.y, y), 0] == 0
    dy = region.spec.dy
    for yy, a, b, d in zip(y, lo, hi, direct, strict=True):
        ax_b.fill([a, b, b, a], [yy - dy / 2, yy - dy / 2, yy + dy / 2, yy + dy / 2],
                  color="tab:green" if d else "tab:orange", lw=0)
    ax_b.plot([], [], "s", color="tab:green", label="captured on contact")
    ax_b.plot([], [], "s", color="tab:orange", label="funnelled in by a finger")
    # legends below the panels' x labels (inside, they covered the region they explain)
    below = ScaledTranslation(0.0, -0.5, fig.dpi_scale_trans)  # 0.5 inch under the axes
    ax_b.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=ax_b.transAxes + below,
                ncol=2, fontsize=8)
    ax_b.set_title(f"(b) {object_name}: capture region, D_max = {D:g} m")
    for d, color in zip(sorted(distances), plt.cm.viridis(np.linspace(0, 0.9, len(distances))), strict=True):
        y, lo, hi = region_outline(region, d)
        keep = hi > lo
        ax_c.plot(np.r_[lo[keep], hi[keep][::-1], lo[keep][:1]], np.r_[y[keep], y[keep][::-1], y[keep][:1]],
                  color=color, label=f"D = {d:g} m")
    ax_c.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=ax_c.transAxes + below,
                ncol=4, fontsize=8)
    ax_c.set_xlim(-0.1, max(distances) + 0.25)
    ax_c.set_title("(c) capture regions for several push distances")
    # (d) the box's 3-D region for a 0.3 m push: slice outlines stacked in theta
    d3 = min(0.3, box_region.d_max)
    for j, th in enumerate(box_region.theta):
        y, lo, hi = region_outline(box_region, d3, j)
        keep = hi > lo
        if keep.sum() < 2:
            continue
        poly = Polygon(np.column_stack([np.r_[lo[keep], hi[keep][::-1]], np.r_[y[keep], y[keep][::-1]]]))
        xs, ys = poly.exterior.xy
        ax_d.plot(xs, ys, np.full(len(xs), np.degrees(th)), color=plt.cm.plasma(j / len(box_region.theta)))
    ax_d.set_xlabel("x_h [m]")
    ax_d.set_ylabel("y_h [m]")
    ax_d.set_zlabel("theta [deg]", labelpad=10)
    ax_d.set_box_aspect(None, zoom=0.85)  # room for the theta label inside the figure
    ax_d.set_title(f"(d) {box}: 3-D capture region, D = {d3:g} m")
    fig.tight_layout()
    path = save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return {"figure": str(path), "object": object_name, "box": box, "distances": sorted(distances),
            "region_build_s": {object_name: region.build_s, box: box_region.build_s},
            "cache": {object_name: region.cache_state, box: box_region.cache_state},
            "load_or_build_s": build}


def plot_validation(region, trials, pred, ok, distance, path) -> str:
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn


    fig, ax = plt.subplots(figsize=(6, 6))
    hand = hand_footprint(Preshape(region.spec.spread, region.spec.proximal), region.spec.band)
    for P in hand.polygons:
        ax.fill(*np.vstack([P, P[:1]]).T, color="0.6")
    y, lo, hi = region_outline(region, distance)
    keep = hi > lo
    ax.plot(np.r_[lo[keep], hi[keep][::-1], lo[keep][:1]], np.r_[y[keep], y[keep][::-1], y[keep][:1]], "k-",
            label="predicted capture region")
    xy = np.array([[t.x, t.y] for t in trials])
    ax.scatter(*xy[ok].T, marker="o", s=14, color="tab:green", label="grasped (Drake)")
    ax.scatter(*xy[~ok].T, marker="x", s=14, color="tab:red", label="not grasped (Drake)")
    ax.set_aspect("equal")
    ax.set_xlabel("x_h [m]")
    ax.set_ylabel("y_h [m]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{region.spec.object_name}, push {distance:g} m, in Drake's contact simulation")
    path = save_figure(fig, path, dpi=110)
    plt.close(fig)
    return str(path)
