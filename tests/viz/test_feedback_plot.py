"""bench feedback's figure: both halves, either alone, and an output holding neither."""

import pytest

from drake_push.viz.feedback_plot import plot_feedback

PUSH_GRASP = {"cells": [
    {"clutter": c, "sigma": s, "mode": m, "success_rate": r, "push_distance_mean": d}
    for c, s in (("high", 2), ("none", 4)) for m, r, d in (("open_loop", 0.5, 0.3), ("feedback", 0.9, None))]}
REARRANGEMENT = {
    "rows": [{"P": p, "solved": k, "success_rate": r, "objects_moved_mean": o}
             for p, k, r, o in ((0.5, 3, 0.8, 1.0), (0.7, 2, None, None), (1.0, 1, 1.0, 2.0))],
    "fig7_1": {"per_P": {"0.5": {"moves_B_fraction": 0.0}, "1.0": {"moves_B_fraction": 1.0}}}}


@pytest.mark.parametrize("halves", [("push_grasp", "rearrangement"), ("push_grasp",), ("rearrangement",)])
def test_the_figure_draws_what_the_output_holds(tmp_path, halves):
    from PIL import Image

    parts = {"push_grasp": PUSH_GRASP, "rearrangement": REARRANGEMENT}
    path = plot_feedback({h: parts[h] for h in halves}, tmp_path / "f.png")
    width, height = Image.open(path).size
    assert width > 800 and height == pytest.approx(400 * len(halves), rel=0.2)  # one row of panels per half


def test_an_output_with_neither_half_is_refused(tmp_path):
    with pytest.raises(ValueError, match="neither"):
        plot_feedback({}, tmp_path / "f.png")
    assert not (tmp_path / "f.png").exists()
