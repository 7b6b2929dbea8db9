"""The feedback push-grasp demo in short form (fewer particles): the push stops before its
planned end, the bottle ends in the hand, and the replay is written."""

from drake_push import DIAGRAMS_DIR
from drake_push.demos import demo_for
from drake_push.demos.feedback_push_grasp import run_feedback_push_grasp_demo
from drake_push.scenario.resolve import load_world
from drake_push.viz.meshcat_replay import get_meshcat


def test_the_push_stops_early_and_grasps(tmp_path):
    path = DIAGRAMS_DIR / "feedback_push_grasp.yaml"
    world = load_world(path)
    assert demo_for(world, path) == "feedback_push_grasp"
    html = tmp_path / "fpg.html"
    meshcat = get_meshcat()
    r = run_feedback_push_grasp_demo(world, html, meshcat, source=path, n_particles=80)
    assert r["target_grasped"] is True and r["status"] == "done", r
    assert r["executed_push_m"] < r["planned_push_m"] - 0.05, r  # Fig. 6.1: d' much shorter than d
    assert html.stat().st_size > 10_000
    assert meshcat.HasPath("/remaining_push") and meshcat.HasPath("/particles/mean")  # what the replay draws
