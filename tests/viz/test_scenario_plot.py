"""``drake-push scenario plot``: a top-down view of a scenario (issue 17, item 6)."""

from __future__ import annotations

import json

import matplotlib.image as mpimg
import numpy as np

from drake_push import DIAGRAMS_DIR
from drake_push.cli import main
from tests.docs.test_readme import _scenario_example


def test_scenario_plot_draws_supports_objects_obstacles_and_task(tmp_path, capsys):
    scenario = tmp_path / "example.yaml"  # the README's example: an obstacle, a push, uncertainty
    scenario.write_text("name: example\n" + _scenario_example())
    figure = tmp_path / "top.png"
    assert main(["scenario", "plot", str(scenario), "-o", str(figure), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["figure"] == str(figure) and out["obstacles"] == 1 and out["objects"] == 1
    assert out["supports"] == 1 and out["task"] == ["push"]
    image = mpimg.imread(figure)
    assert image.shape[0] > 300 and image.shape[1] > 300
    assert np.std(image[..., :3]) > 0.05  # something is drawn, not a blank canvas


def test_scenario_plot_human_summary_names_the_targets(tmp_path, capsys):
    figure = tmp_path / "shelf"  # no suffix: written as PNG
    assert main(["scenario", "plot", str(DIAGRAMS_DIR / "search_shelf.yaml"), "-o", str(figure)]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"wrote {figure}.png") and "task: search" in text
    assert (tmp_path / "shelf.png").stat().st_size > 10_000
