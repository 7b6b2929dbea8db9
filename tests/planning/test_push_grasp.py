"""Push-grasp planner (Algorithm 1): plans that capture every sample, failures that say
why, arm IK along the path, execution from fresh samples, the plan-source system."""

import math

import numpy as np
import pytest

from drake_push.core import se2
from drake_push.core.uncertainty import sigma_level
from drake_push.planning.execution import execute_plans
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp
from drake_push.planning.swept_hand import swept_hand
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario

SCENE = """
robot: {base: {xyz: [0.0, 0.0, 0.6]}}
furniture: [{name: table, type: table, pose: {x: 0.85, y: 0.0}}]
objects:
  - {name: target, type: juice_bottle, pose: {x: 0.72, y: 0.05}}
%s
task: {grasp_target: target}
"""
RING = "\n".join(
    f"  - {{name: o{i}, type: soda_can, pose: {{x: {0.72 + 0.115 * math.cos(a):.4f}, "
    f"y: {0.05 + 0.115 * math.sin(a):.4f}}}}}" for i, a in enumerate(np.linspace(0, 2 * np.pi, 7)[:-1]))


def world_of(extra: str = ""):
    return build_world(loads_scenario(SCENE % extra), "test")


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        path = tmp_path_factory.mktemp("cache")
        mp.setenv("DRAKE_PUSH_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def open_table(cache_dir):
    world = world_of()
    return world, GraspPlanner(world, "target")


def goal(world, sigma, seed=0):
    level = sigma_level(sigma)
    return level.distribution(world.object("target").pose).sample(level.samples, seed)


def test_plan_captures_every_sample_and_the_arm_follows(open_table):
    world, planner = open_table
    scene = make_scene(world, "target", goal_samples=goal(world, 3))
    plan = plan_push_grasp(planner, scene)
    assert plan.success, plan.reason
    region = planner.regions[plan.preshape]
    d = region.min_push_distance(se2.relative(plan.X_Wh_start, scene.goal_samples))
    assert np.all(d <= plan.push_distance + 1e-9)
    assert plan.push_distance == pytest.approx(d.max())
    # the hand path: straight along the direction, the arm at its ends by forward kinematics
    u = np.array([math.cos(plan.direction), math.sin(plan.direction)])
    np.testing.assert_allclose(plan.X_Wh_end[:2], plan.X_Wh_start[:2] + plan.push_distance * u, atol=1e-9)
    model = planner.models[plan.preshape]
    for q, X in ((plan.q_arm[0], plan.X_WH[0]), (plan.q_arm[-1], plan.X_WH[-1])):
        np.testing.assert_allclose(model.hand_pose(q).translation(), X.translation(), atol=2e-3)
    np.testing.assert_allclose(plan.X_WH[-1].translation()[:2], plan.X_Wh_end[:2], atol=1e-6)
    assert model.path_collision_free(plan.q_arm)[0]
    assert plan.planning_s < 5.0


def test_executed_from_fresh_samples_inside_the_uncertainty(open_table):
    world, planner = open_table
    scene = make_scene(world, "target", goal_samples=goal(world, 2))
    plan = plan_push_grasp(planner, scene)
    assert plan.success
    fresh = sigma_level(2).distribution(world.object("target").pose, truncate=2.0,
                                        include_mean=False).sample(20, 9)
    (ex,) = execute_plans(planner, scene, [plan], [fresh], np.random.default_rng(0))
    assert ex.success_rate >= 0.95
    # far outside the modelled uncertainty the same plan fails, and says why
    far = fresh + np.array([0.0, 0.25, 0.0])
    (bad,) = execute_plans(planner, scene, [plan], [far], np.random.default_rng(0))
    assert bad.success_rate == 0.0 and set(bad.reasons) <= {"not grasped", "hand starts on the object"}


def test_predicted_motion_ends_in_the_hand(open_table):
    from drake_push.capture.grasp import GraspZone
    from drake_push.planning.prediction import predict_motion

    world, planner = open_table
    scene = make_scene(world, "target", goal_samples=goal(world, 2)[:6])
    plan = plan_push_grasp(planner, scene)
    motion = predict_motion(planner, scene, plan)
    assert motion.shape[0] == 6 and motion.shape[2] == 3
    np.testing.assert_allclose(motion[:, 0], scene.goal_samples, atol=1e-9)
    zone = GraspZone.from_hand(planner.object_polygons[plan.preshape])
    end_in_hand = se2.relative(plan.X_Wh_end, motion[:, -1])
    assert zone.grasped(end_in_hand, world.object("target").type.center_of_mass).all()


def test_ring_of_cans_blocks_every_push_and_the_failure_names_them(cache_dir):
    world = world_of(RING)
    planner = GraspPlanner(world, "target", with_arm=False)
    plan = plan_push_grasp(planner, make_scene(world, "target"))
    assert not plan.success
    assert "sweep hits" in plan.reason and any(f"o{i}" in plan.reason for i in range(6))
    assert plan.candidates == planner.n_directions * len(planner.preshapes) * len(planner.offsets)
    assert plan.failures["hand_sweep"] + plan.failures.get("object_sweep", 0) > 0


def test_too_much_uncertainty_is_outside_the_capture_region(open_table):
    world, planner = open_table
    wide = goal(world, 4, seed=1) + np.array([0.0, 0.0, 0.0])
    wide[:, 1] = world.object("target").pose[1] + np.linspace(-0.3, 0.3, len(wide))
    plan = plan_push_grasp(planner, make_scene(world, "target", goal_samples=wide))
    assert not plan.success and "capture region" in plan.reason


def test_hand_sweep_covers_start_and_end():
    import shapely

    square = [np.array([[0.0, -0.05], [0.02, -0.05], [0.02, 0.05], [0.0, 0.05]])]
    from drake_push.planning.swept_hand import stack_polygons

    (hull,) = swept_hand(stack_polygons(square), np.array([1.0, 2.0, np.pi / 2]), 0.3)
    assert hull.area == pytest.approx(0.1 * 0.32)
    assert hull.contains(shapely.Point(1.0, 2.3))
    assert not hull.contains(shapely.Point(1.0, 2.4))


# --- the Table 2.1 benchmark's scenes --------------------------------------------------------------

@pytest.mark.parametrize("clutter", ["none", "medium", "high"])
def test_scene_generator_follows_its_rules(clutter):
    import shapely

    from drake_push.bench.push_grasp import CLUTTER_RULES, OBSTACLE_TYPES, scene_dict
    from drake_push.core.world import place
    from drake_push.scenario.schema import Scenario

    (n_lo, n_hi), (d_lo, d_hi), spacing = CLUTTER_RULES[clutter]
    for index in range(3):
        raw = scene_dict(clutter, index)
        assert raw == scene_dict(clutter, index)  # fixed seeds
        import yaml

        world = build_world(loads_scenario(yaml.safe_dump(raw)), "gen")  # valid, nothing interpenetrates
        assert isinstance(world.scenario, Scenario)
        target = world.object("target")
        others = [o for o in world.objects.values() if o.name != "target"]
        assert n_lo <= len(others) <= n_hi
        t_fp = place(target.type.section(), target.pose)
        for o in others:
            assert o.type.name in OBSTACLE_TYPES
            gap = place(o.type.section(), o.pose).distance(t_fp)
            assert d_lo - 1e-3 <= gap <= d_hi + 1e-3
        fps = [place(o.type.section(), o.pose) for o in others]
        for i, a in enumerate(fps):
            for b in fps[i + 1:]:
                assert a.distance(b) >= spacing - 1e-9
        assert isinstance(t_fp, shapely.Polygon)


def test_bench_scene_rows_and_checks(cache_dir, tmp_path):
    from drake_push.bench.push_grasp import Case, checks, run_scene, summarise, write_scene

    path = write_scene("medium", 0, tmp_path)
    rows = run_scene(Case("medium", 0, 0, str(path), sigmas=(1, 3), exec_samples=5))
    assert {(r["sigma"], r["planner"]) for r in rows} == {(1, "tsr"), (1, "pg"), (3, "tsr"), (3, "pg")}
    by = {(r["sigma"], r["planner"]): r for r in rows}
    assert by[(1, "pg")]["planned"] and by[(1, "tsr")]["planned"]
    assert not by[(3, "tsr")]["planned"] and by[(3, "tsr")]["reason"]
    cells = summarise(rows, 1)
    assert {c["planner"] for c in cells} == {"tsr", "pg"}
    assert all(c["scenes"] == 1 for c in cells)
    result = checks(cells)
    assert result["full_scene_counts"] is False  # one scene per cell is not the benchmark


def test_swept_hand_patterns_and_overlap_tests_match_geos(open_table):
    """The array sweeps equal the convex-hull sweeps; the circle / separating-axis overlap
    tests agree with GEOS (a cylinder is its true circle, so it may only add touching hits)."""
    import shapely

    from drake_push.planning.grasp_scene import GraspScene
    from drake_push.planning.swept_hand import polygon_hits, stack_polygons, swept_hands

    world, planner = open_table
    p = planner.preshapes[1]
    rng = np.random.default_rng(3)
    M = 400
    X = np.column_stack([rng.uniform(0.5, 0.9, M), rng.uniform(-0.2, 0.2, M), rng.uniform(-np.pi, np.pi, M)])
    D = rng.uniform(0.0, 0.3, M)
    groups = planner.swept[p].world(X, D)
    ref = swept_hands(stack_polygons(planner.full_polygons[p]), X, D).reshape(M, -1)
    for k, C in enumerate(groups):
        mine = shapely.polygons(C)
        np.testing.assert_allclose(shapely.area(mine), shapely.area(ref[:, k]), rtol=1e-9, atol=1e-12)
    obstacles = [shapely.Point(0.7, 0.0).buffer(0.033, 16), shapely.box(0.6, 0.1, 0.64, 0.16),
                 shapely.affinity.rotate(shapely.box(0.8, -0.1, 0.85, -0.05), 30),
                 shapely.Polygon([(0.55, -0.2), (0.6, -0.2), (0.6, -0.1), (0.58, -0.12), (0.55, -0.1)])]
    scene = GraspScene(world, "target", np.zeros((1, 3)), ["c", "b", "r", "n"], obstacles, 0.6)
    assert list(scene.obstacle_kind) == [1, 2, 2, 0]
    who, what = polygon_hits(scene, groups)
    mine = np.zeros((M, 4), dtype=bool)
    mine[who, what] = True
    geos = np.stack([shapely.intersects(ref, o).any(axis=1) for o in obstacles], 1)
    np.testing.assert_array_equal(mine[:, 1:], geos[:, 1:])
    assert (mine[:, 0] >= geos[:, 0]).all() and (mine[:, 0] & ~geos[:, 0]).sum() <= 2
    assert geos.any(axis=0).all() and not geos.all(axis=0).any()


def test_wrist_reach_is_necessary_for_ik(open_table):
    """Poses the wrist-sphere test rejects are unreachable by IK; a plan's poses pass it."""
    from drake_push.plant.kinematics import push_hand_pose

    world, planner = open_table
    wrist = planner.wrist
    assert 0.2 < wrist.r_min < wrist.r_max < 1.0
    scene = make_scene(world, "target", goal_samples=goal(world, 1))
    plan = plan_push_grasp(planner, scene)
    assert plan.success
    z = scene.support_z + scene.push_height
    for X in (plan.X_Wh_start, plan.X_Wh_end):
        assert wrist.reachable(X[None, :2], np.array([X[2]]), z)[0]
    model = planner.models[plan.preshape]
    far = np.array([1.02, 0.1])  # wrist centre beyond r_max of the shoulder
    assert not wrist.reachable(far[None], np.array([0.1]), z)[0]
    assert not model.solve_ik(push_hand_pose([*far, z], 0.1), restarts=2).success


def test_untouched_samples_sweep_nothing():
    from drake_push.planning.object_sweep import pushed

    X = np.zeros((1, 3, 3))
    X[0, :, 0] = [0.10, 0.20, 0.30]
    xc = np.full((1, 3), 0.05)
    np.testing.assert_array_equal(pushed(X, xc, np.array([0.15])), [[True, True, False]])
