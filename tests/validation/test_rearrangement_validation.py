"""``validate rearrangement``: true-state draws, the hand's friction, and one hand-made plan executed
in Drake physics (the bottle carried and set down, the other objects left alone) checked against
its goal and its planned final regions."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from drake_push.cli import main
from drake_push.core.world import place
from drake_push.planning.rearrangement.action import PoseGoal
from drake_push.validation import rearrangement as rv
from tests.demos.test_rearrangement_demo import PLACED
from tests.systems.test_rearrangement_source import FAST, synthetic_plan, table_world


def test_truth_draws_follow_the_declared_uncertainty():
    world = table_world()
    draws = [rv.draw_truth(world, np.random.default_rng([3, k])) for k in range(200)]
    again = rv.draw_truth(world, np.random.default_rng([3, 0]))
    assert np.allclose(again.poses["target"], draws[0].poses["target"]) and again.mu_c == draws[0].mu_c
    target = world.object("target")
    dxy = np.array([d.poses["target"][:2] - target.pose[:2] for d in draws])
    assert 0.007 < dxy.std() < 0.013  # sigma_xy 0.01 m, untruncated
    assert np.allclose([d.poses["can"] for d in draws], world.object("can").pose)  # no uncertainty
    lo, hi = world.object("can").type.mu_c
    mus = [d.mu_c["can"] for d in draws]
    assert lo <= min(mus) and max(mus) <= hi and max(mus) - min(mus) > 0.5 * (hi - lo)
    for d in draws[:20]:  # never two objects overlapping
        shapes = [place(world.object(n).type.section(), p) for n, p in d.poses.items()]
        assert all(a.intersection(b).area < 1e-6 for i, a in enumerate(shapes) for b in shapes[i + 1:])


def test_squeeze_flexes_only_the_closed_hand():
    plan = synthetic_plan()
    out = rv.squeezed(plan, 0.3)
    for a, b in zip(plan.steps, out.steps, strict=True):
        for s, t in zip(a.segments, b.segments, strict=True):
            closed = s.label in ("close", "lift", "transfer", "place")
            assert t.preshape.proximal == pytest.approx(s.preshape.proximal + (0.3 if closed else 0.0))
    assert rv.squeezed(plan, 0.0) is plan
    assert rv._manipulated(plan) == ["target", "target", "target"]  # the GoTo: the next action's


def _placing_plan(goal_xy):
    """The synthetic plan with a pose goal at ``goal_xy`` and the pickup's planned final pose."""
    plan = synthetic_plan()
    pickup = dc.replace(plan.steps[2], nu=np.array([[[*PLACED, 0.0]]]))
    return dc.replace(plan, steps=[*plan.steps[:2], pickup],
                      goal=PoseGoal(pose=(*goal_xy, 0.0), support="table/top", tol_xy=0.03))


def test_physics_execution_checks_goal_and_regions():
    """The bottle, gripped firmly (squeeze 0.3 rad), is carried to where the plan sets it down (its
    planned region is met, upright); a goal 10 cm off is reported as the goal's failure; the
    hand-made plan is not collision-checked and its open hand's retreat knocks the can over,
    which the check reports as an unplanned move."""
    world = table_world()
    truth = rv.Truth({n: np.asarray(o.pose, float) for n, o in world.objects.items() if o.movable},
                     {n: float(np.mean(o.type.mu_c)) for n, o in world.objects.items() if o.movable})
    r = rv.execute(world, _placing_plan((PLACED[0], PLACED[1] + 0.10)), truth, speeds=FAST, squeeze=0.3)
    whys = dict(r["failures"])
    assert not r["ok"] and "target not in the goal region" in whys["goal"]
    assert "can moved" in " ".join(w for a, w in r["failures"] if a == "unplanned")
    assert not any("target" in w for a, w in r["failures"] if a != "goal")  # its region met, upright
    # the same final state meets the right goal: the bottle is set down within 3 cm of PLACED
    assert _placing_plan(PLACED).goal.contains(np.array(r["final"]["target"])[None]), r["final"]["target"]
    assert np.allclose(r["final"]["poptarts"][:2], world.object("poptarts").pose[:2], atol=rv.STILL_XY)
    out = rv.summarize([{"scene": "s", "planner": "pushing", "planned": True, "executions": [
        {"draw": 0, "ok": r["ok"], "failures": r["failures"][-1:]}]},
        {"scene": "t", "planner": "pushing", "planned": False, "reason": "none", "executions": []}])
    assert (out["plans"], out["executions"], out["succeeded"], out["success_rate"]) == (1, 1, 0, 0.0)
    assert out["failures"] == [{"scene": "s", "planner": "pushing", "draw": 0, "action": "goal",
                                "why": whys["goal"]}]
    assert out["not_planned"] == [{"scene": "t", "planner": "pushing", "reason": "none"}]


@pytest.mark.parametrize("argv, expected", [
    (["validate", "rearrangement", "--draws", "0"], "argument --draws: must be in [1, 1000]"),
    (["validate", "rearrangement", "--workers", "0"], "argument --workers"),
    (["validate", "rearrangement", "--seed", "-1"], "argument --seed"),
    (["validate", "rearrangement", "--squeeze", "nan"], "argument --squeeze"),
])
def test_bad_options_are_one_line(capsys, argv, expected):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) <= 2 and expected in err[-1]


def test_unknown_scene_is_an_input_error():
    with pytest.raises(rv.InputError, match="unknown rearrangement scene"):
        rv.scene_world("fig9_9")
