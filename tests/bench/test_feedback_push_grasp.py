"""bench feedback, the push-grasp half: one tiny cell run end to end (a Table 2.1 scene, open loop
and feedback, one true pose in Drake's physics), the summary's schema, and bad --cells."""

import json
import subprocess
import sys

import pytest

from drake_push.bench import feedback_push_grasp as bench
from drake_push.core.errors import InputError

KEYS = {"clutter", "sigma", "mode", "scenes", "succeeded_scenes", "success_rate", "push_distance_mean",
        "execution_s_mean", "plan_s_mean", "replans_mean"}


def test_one_tiny_cell(tmp_path):
    out = bench.run_bench(scenes=1, cells=(("none", 4),), draws=1, scenes_dir=tmp_path)
    cells = {c["mode"]: c for c in out["cells"]}
    assert set(cells) == {"open_loop", "feedback"}
    for c in cells.values():
        assert set(c) >= KEYS and c["clutter"] == "none" and c["sigma"] == 4 and c["scenes"] == 1
        assert c["succeeded_scenes"] <= c["planned_scenes"] <= 1
    rows = out["rows"]
    fb = [r for r in rows if r["mode"] == "feedback"]
    assert len(fb) == 1 and fb[0]["planned"], fb  # P = 0.7 plans this scene (P = 1 does not)
    r = fb[0]
    assert cells["feedback"]["success_rate"] == float(r["grasped"])
    assert 0 < r["push_distance"] <= r["planned_push"] + 0.15 * (1 + r["replans"])
    assert r["execution_s"] > 3.0 and len(r["plan_s"]) == 1 + r["replans"]
    assert cells["feedback"]["push_distance_mean"] == pytest.approx(r["push_distance"])
    both = {c["mode"]: c["planned_scenes"] for c in cells.values()} == {"open_loop": 1, "feedback": 1}
    for c in cells.values():  # over the scenes both modes executed
        assert c["paired_scenes"] == int(both)
        assert c["push_distance_paired_mean"] == (c["push_distance_mean"] if both else None)
    assert "none_sigma4_feedback_ge_8_scenes_success_ge_0.95" in out["checks"]
    json.dumps(out)  # the CLI's --json


def test_cells_are_checked():
    assert bench.parse_cells(["high:2", "none:4", "high:2"]) == (("high", 2), ("none", 4))
    assert bench.parse_cells(None) == bench.CELLS
    with pytest.raises(InputError, match="CLUTTER:SIGMA"):
        bench.parse_cells(["high:5"])
    proc = subprocess.run([sys.executable, "-m", "drake_push.cli", "bench", "feedback", "--cells", "lots:2"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.strip().count("\n") == 0 and "CLUTTER:SIGMA" in proc.stderr


def test_search_space_options_reach_both_modes(tmp_path, monkeypatch):
    seen = []
    real = bench.GraspPlanner

    def spy(*args, **kw):
        seen.append((kw.get("n_directions"), kw.get("offsets")))
        return real(*args, **kw)

    monkeypatch.setattr(bench, "GraspPlanner", spy)
    out = bench.run_bench(scenes=1, cells=(("high", 3),), draws=1, scenes_dir=tmp_path, n_directions=4,
                          offsets=(0.0, 0.01, -0.01))
    assert out["search"] == {"directions": 4, "offsets": [0.0, 0.01, -0.01]}
    assert seen and all(s == (4, (0.0, 0.01, -0.01)) for s in seen)
    cmd = [sys.executable, "-m", "drake_push.cli", "bench", "feedback", "--only", "push_grasp",
           "--directions", "0"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--directions" in proc.stderr
