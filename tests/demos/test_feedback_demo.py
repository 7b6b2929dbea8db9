"""The closed-loop Fig. 7.1 demo (station + camera estimator + rearrangement planner system),
short form: ``drake-push demo diagrams/feedback_fig7_1.yaml``."""

import json

from drake_push import DIAGRAMS_DIR
from drake_push.cli import main


def test_fig7_1_demo_sweeps_A_looks_and_grasps_the_can_without_moving_B(tmp_path, capsys):
    html = tmp_path / "fig7_1.html"
    assert main(["demo", str(DIAGRAMS_DIR / "feedback_fig7_1.yaml"), "--html", str(html), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] and out["finished"], out["reason"]
    assert out["p_leave"] == 0.5 and len(out["plan_s"]) == 1 + out["replans"]
    assert any("sweep A" in a for a in out["actions"]) and any("push_grasp can" in a for a in out["actions"])
    assert "A" in out["moved"] and "B" not in out["moved"]
    assert html.stat().st_size > 10_000
