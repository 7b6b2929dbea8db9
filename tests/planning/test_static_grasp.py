"""The uncertainty-TSR baseline: static grasps that enclose every goal sample, or why not."""

import numpy as np
import pytest

from drake_push.capture.grasp import GraspZone
from drake_push.core import se2
from drake_push.core.uncertainty import sigma_level
from drake_push.planning.arm_check import ArmChecks
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp
from drake_push.planning.static_grasp import plan_static_grasp
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario

SCENE = """
robot: {base: {xyz: [0.0, 0.0, 0.6]}}
furniture: [{name: table, type: table, pose: {x: 0.85, y: 0.0}}]
objects:
  - {name: target, type: soda_can, pose: {x: 0.70, y: -0.05}}
task: {grasp_target: target}
"""


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("DRAKE_PUSH_CACHE", str(tmp_path_factory.mktemp("cache")))
        world = build_world(loads_scenario(SCENE), "test")
        yield world, GraspPlanner(world, "target")


def samples(world, sigma, seed=0):
    lv = sigma_level(sigma)
    return lv.distribution(world.object("target").pose).sample(lv.samples, seed)


def test_static_grasp_encloses_every_sample_without_pushing(setup):
    world, planner = setup
    scene = make_scene(world, "target", goal_samples=samples(world, 2))
    plan = plan_static_grasp(planner, scene)
    assert plan.success, plan.reason
    assert plan.planner == "tsr"
    zone = GraspZone.from_hand(planner.object_polygons[plan.preshape])
    X_hO = se2.relative(plan.X_Wh_end, scene.goal_samples)
    assert zone.grasped(X_hO, world.object("target").type.center_of_mass).all()
    # the hand stops before touching any sample: every sample is ahead of the hand's first contact
    region = planner.regions[plan.preshape]
    from drake_push.planning.grasp_candidates import x_contact_max

    assert np.all(X_hO[:, 0] >= x_contact_max(region, X_hO))
    assert len(plan.q_arm) >= 1


def test_large_uncertainty_defeats_the_static_grasp_not_the_push_grasp(setup):
    world, planner = setup
    scene = make_scene(world, "target", goal_samples=samples(world, 3))
    static = plan_static_grasp(planner, scene)
    assert not static.success
    assert "do not fit" in static.reason
    assert plan_push_grasp(planner, scene).success


def test_the_batched_reach_prefilter_answers_as_the_single_one(setup):
    """ArmChecks.reach (all candidates of a preshape at once) is the per-candidate prefilter."""
    world, planner = setup
    scene = make_scene(world, "target", goal_samples=samples(world, 1))
    arm = ArmChecks(planner, 4)
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(0.2, 1.4, 200), rng.uniform(-0.8, 0.8, 200),
                         rng.uniform(-np.pi, np.pi, 200)])
    d = rng.uniform(0.0, 0.4, 200)
    d[::17] = np.nan  # no plan at that candidate: never within reach
    batched = arm.reach(X.reshape(20, 10, 3), d.reshape(20, 10), scene).ravel()
    z = scene.support_z + scene.push_height
    single = [bool(np.isfinite(di)) and planner.within_reach(Xi, di, z) for Xi, di in zip(X, d, strict=True)]
    assert batched.tolist() == single
    assert 0 < sum(single) < len(single)  # both answers occur
