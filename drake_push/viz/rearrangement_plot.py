"""The rearrangement benchmark's figure (``bench rearrangement --plot``): Table 4.1's planning
seconds per action kind (ours and the thesis'), and the random set's planning seconds and objects
moved per planner."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_push.viz.figures import save_figure

KINDS = ("goto_s", "pickup_s", "sweep_s", "pushgrasp_s")


def plot_bench(out: dict, rows: list[dict], path: str | Path, thesis: dict) -> str:
    """Draws the figure to ``path`` (PNG); returns it. ``thesis``: Table 4.1's numbers per planner."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    ax = axes[0]
    table = out.get("table_4_1") or {}
    labels = []
    for i, p in enumerate(("pushing", "pick_and_place")):
        for j, (who, stats) in enumerate((("ours", table.get(p) or {}), ("thesis", thesis[p]))):
            bottom = 0.0
            x = 2.5 * i + j
            for k, colour in zip(KINDS, ("C0", "C1", "C2", "C3"), strict=True):
                v = stats.get(k) or 0.0
                ax.bar(x, v, bottom=bottom, color=colour, label=k[:-2] if x == 0 else None)
                bottom += v
            labels.append((x, f"{p}\n{who}"))
    ax.set_xticks([x for x, _ in labels], [t for _, t in labels], fontsize=8)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_ylabel("mean planning s (log above 0.1)")
    ax.set_title("Table 4.1: planning time by action")
    ax.legend(fontsize=8)

    rnd = [r for r in rows if r["kind"] == "random"]
    ax = axes[1]
    for p in ("pushing", "pick_and_place", "pushing_mcr"):
        secs = np.sort([r["planners"][p]["planning_s"] for r in rnd
                        if p in r["planners"] and r["planners"][p]["found"]])
        if len(secs):
            ax.step(secs, np.arange(1, len(secs) + 1), where="post", label=f"{p} ({len(secs)} solved)")
    ax.set_xscale("log")
    ax.set_xlabel("planning s")
    ax.set_ylabel("scenes solved within")
    ax.set_title(f"random set: {len(rnd)} scenes")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)

    ax = axes[2]
    for k, p in enumerate(("pushing", "pick_and_place", "pushing_mcr")):
        moved = [r["planners"][p]["objects_moved"] for r in rnd
                 if p in r["planners"] and r["planners"][p]["found"]]
        if moved:
            counts = np.bincount(moved, minlength=6)
            ax.bar(np.arange(len(counts)) + 0.27 * (k - 1), counts, width=0.27, label=p)
    ax.set_xlabel("objects moved (besides the goal)")
    ax.set_ylabel("solved scenes")
    ax.set_title("objects moved per plan")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = save_figure(fig, path, dpi=110)
    plt.close(fig)
    return str(path)
