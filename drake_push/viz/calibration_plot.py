"""The calibration's error-vs-training-fraction curve (``validate mcube --calibrate --plot``)."""

from __future__ import annotations

from pathlib import Path

from drake_push.viz.figures import save_figure


def plot_curve(curve: list[dict], path: str | Path) -> str:
    """Test errors (position, orientation) of the calibrated model against the
    training fraction, with Zhou's fitted models on the same test records; returns
    the file written."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn

    f = [r["fraction"] for r in curve]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, kind, unit in ((axes[0], "pos_err_mm", "mm"), (axes[1], "ori_err_deg", "deg")):
        ax.plot(f, [r[kind] for r in curve], "o-", label="ours, calibrated on the fraction")
        ax.plot(f, [r[f"zhou_quadratic_{kind}"] for r in curve], "s--",
                label="Zhou quadratic (fitted on all records)")
        ax.plot(f, [r[f"zhou_poly4_{kind}"] for r in curve], "^--",
                label="Zhou poly4 (fitted on all records)")
        ax.set_xscale("log")
        ax.set_xticks(f)
        ax.set_xticklabels([f"{x:g}" for x in f])
        ax.minorticks_off()
        ax.set_xlabel("training fraction of each group")
        ax.set_ylabel(f"mean test error ({unit})")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("MCube: calibrated push model on held-out records")
    fig.tight_layout()
    path = save_figure(fig, path, dpi=120)
    plt.close(fig)
    return str(path)
