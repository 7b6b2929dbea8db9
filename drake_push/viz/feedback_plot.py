"""The figure of ``drake-push bench feedback --plot``: open loop beside feedback for the
push-grasp (success rate and executed push distance per Table 2.1 cell, thesis Fig. 6.1's point:
the feedback push is shorter) and, for rearrangement, success rate, scenes solved and objects
moved against the acceptance probability P (ch. 7, Attempt 3; P = 1 is the conservative planner),
with Fig. 7.1's fraction of draws that moved B. Either half may be missing (``--only``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_push.viz.figures import save_figure

MODES = (("open_loop", "tab:orange"), ("feedback", "tab:blue"))


def plot_feedback(out: dict, path: str | Path) -> Path:
    """Draw what ``out`` (the command's JSON) holds into ``path``; returns the path written."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # (reason: loads matplotlib)

    halves = [k for k in ("push_grasp", "rearrangement") if k in out]
    if not halves:
        raise ValueError("plot_feedback: the output holds neither push_grasp nor rearrangement")
    fig, axes = plt.subplots(len(halves), 2, figsize=(11, 4 * len(halves)), squeeze=False)
    for row, half in zip(axes, halves, strict=True):
        (_push_grasp if half == "push_grasp" else _rearrangement)(row, out[half])
    fig.tight_layout()
    written = save_figure(fig, path)
    plt.close(fig)
    return written


def _push_grasp(axes, part: dict) -> None:
    cells = part["cells"]
    names = list(dict.fromkeys(f"{c['clutter']}\nsigma{c['sigma']}" for c in cells))
    for m, (mode, colour) in enumerate(MODES):
        by = {f"{c['clutter']}\nsigma{c['sigma']}": c for c in cells if c["mode"] == mode}
        x = np.arange(len(names)) + (m - 0.5) * 0.38
        for ax, key in zip(axes, ("success_rate", "push_distance_mean"), strict=True):
            ax.bar(x, [(by[n][key] or 0.0) if n in by else 0.0 for n in names], 0.38, color=colour,
                   label=mode.replace("_", " "))
    axes[0].set(ylabel="success rate over draws", ylim=(0, 1.05), title="push-grasp: object in the hand")
    axes[1].set(ylabel="executed push (m)", title="push-grasp: mean executed push distance")
    for ax in axes:
        ax.set_xticks(np.arange(len(names)), names)
        ax.legend()


def _rearrangement(axes, part: dict) -> None:
    rows = sorted(part.get("rows", []), key=lambda r: r["P"])
    ps = [r["P"] for r in rows]
    ax = axes[0]
    ax.plot(ps, [r["success_rate"] if r["success_rate"] is not None else np.nan for r in rows], "o-",
            color="tab:blue", label="success rate (random scenes, physics)")
    fig71 = part.get("fig7_1", {}).get("per_P", {})
    if fig71:
        keys = sorted(fig71, key=float)
        ax.plot([float(k) for k in keys],
                [fig71[k]["moves_B_fraction"] if fig71[k]["moves_B_fraction"] is not None else np.nan
                 for k in keys], "s--", color="tab:red", label="Fig. 7.1: draws that moved B")
    ax.set(xlabel="acceptance probability P (1 = conservative)", ylabel="fraction", ylim=(-0.05, 1.05),
           title="rearrangement with feedback")
    ax.legend()
    ax = axes[1]
    ax.bar(ps, [r["solved"] for r in rows], 0.04, color="tab:green", label="scenes solved")
    twin = ax.twinx()
    twin.plot(ps, [r["objects_moved_mean"] if r["objects_moved_mean"] is not None else np.nan for r in rows],
              "o-", color="tab:purple", label="objects moved (mean)")
    ax.set(xlabel="acceptance probability P", ylabel="scenes solved", title="rearrangement: solved, moved")
    twin.set_ylabel("objects moved per executed draw")
    handles = [h for a in (ax, twin) for h in a.get_legend_handles_labels()[0]]
    ax.legend(handles, [h.get_label() for h in handles], loc="upper left")
