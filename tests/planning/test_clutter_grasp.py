"""Clutter-grasp evaluation (thesis 3.1.2): rejection reasons, the failure cases of thesis
Fig. 3.11 (objects starting in contact, no room behind the target), nesting of the three
planners, predicted motions, overlap tests, the arm check and the CLI."""

import math

import numpy as np
import pytest
import shapely

from drake_push.capture.trajectory_db import TrajectorySpec, build_trajectory_db
from drake_push.core.world import place
from drake_push.planning.clutter_grasp import (
    PLANNERS,
    PRESHAPE,
    REACH,
    STAGES,
    ClutterScene,
    plan,
)
from drake_push.planning.clutter_shapes import Shape2D, overlap
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario

TYPES = ("juice_bottle", "soda_can")


@pytest.fixture(scope="module")
def dbs():
    """Small but exact-grid databases of the two cylinders (0.3 m pushes) so the tests stay fast."""
    return {t: build_trajectory_db(TrajectorySpec(t, PRESHAPE.spread, PRESHAPE.proximal, length=0.3))
            for t in TYPES}


def world_of(objects: list[str], obstacles: str = "") -> object:
    text = f"""
robot: {{base: {{xyz: [0.0, 0.0, 0.60]}}}}
furniture: [{{name: table, type: table, pose: {{x: 0.85, y: 0.0}}}}]
objects:
{"".join(f"  - {o}" + chr(10) for o in objects)}
obstacles: [{obstacles}]
"""
    return build_world(loads_scenario(text))


def scene_of(world, dbs, **kw):
    kw.setdefault("n_samples", 1)
    kw.setdefault("reach", None)  # planar tests: no workspace limit
    return ClutterScene(world, "target", dbs=dbs, **kw)


def frontal(scene):
    return scene.bearing, 0.0


def test_static_grasp_of_a_free_target(dbs):
    scene = scene_of(world_of(["{name: target, type: juice_bottle, pose: {x: 0.70, y: 0.0}}"]), dbs)
    for planner in PLANNERS:
        ev = scene.evaluate(planner, *frontal(scene))
        assert ev.success and ev.static, (planner, ev.reason)
        # the static hand stopped short of the target: nothing moves
        assert ev.moved == () and ev.push_distance >= 0


def test_obstacle_in_front_push_rejects_clutter_shoves_it_aside(dbs):
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.78, y: 0.0}}",
                      "{name: can, type: soda_can, pose: {x: 0.66, y: 0.05}}"])
    scene = scene_of(world, dbs)
    ev = scene.evaluate("push", *frontal(scene))
    assert not ev.success and ev.stage == "touch" and "can" in ev.reason
    ev = scene.evaluate("static", *frontal(scene))
    assert not ev.success and ev.stage == "touch"
    accepted = [e for e in (scene.evaluate("clutter", d, o, keep_motion=True) for d, o in scene.candidates())
                if e.success and "can" in e.moved]
    assert accepted, "clutter-grasp should find a grasp that pushes the can"
    ev = accepted[0]
    can = ev.predicted["can"]  # (pressure variants, T, 3)
    assert (np.hypot(*(can[:, -1, :2] - can[:, 0, :2]).T) > 0.01).all()  # the can is predicted to move
    target = ev.predicted.get("target")
    if target is not None:  # pushed into the hand: its centre ends in the grasp zone
        from drake_push.core import se2

        rel = se2.relative(ev.X_Wh_end, target[:, -1])
        assert scene.zone.grasped(rel, scene.com).all()


def test_fig_3_11a_objects_starting_in_contact(dbs):
    # two cans touching each other in the hand's lane, in front of the target
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.82, y: 0.0}}",
                      "{name: can_a, type: soda_can, pose: {x: 0.66, y: 0.0}}",
                      "{name: can_b, type: soda_can, pose: {x: 0.66, y: 0.0665}}"])
    scene = scene_of(world, dbs)
    ev = scene.evaluate("clutter", *frontal(scene))
    assert not ev.success and ev.stage == "start_contact", ev.reason
    assert "can_a" in ev.reason and "can_b" in ev.reason and "in contact" in ev.reason


def test_fig_3_11b_no_room_behind_the_target(dbs):
    # a wall right behind the target: the hand cannot get around it, pushing drives it into the wall
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.80, y: 0.0}}"],
                     "{name: wall, size: [0.02, 0.6, 0.3], center: [0.85, 0.0, 0.88]}")
    scene = scene_of(world, dbs)
    for planner in ("clutter", "push"):
        ev = scene.evaluate(planner, *frontal(scene))
        assert not ev.success and "no room behind the target" in ev.reason and "wall" in ev.reason, ev.reason


def test_target_pushed_into_an_object_behind_it(dbs):
    # a target that must be pushed (too far from the palm to fit statically) with a can behind it
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.74, y: 0.0}}",
                      "{name: can, type: soda_can, pose: {x: 0.85, y: 0.0}}"])
    scene = scene_of(world, dbs, n_samples=6, seed=3)
    evs = [scene.evaluate("push", d, o) for d, o in scene.candidates()]
    reasons = {e.stage for e in evs if not e.success}
    assert reasons <= set(STAGES)
    ev = scene.evaluate("clutter", *frontal(scene))
    assert not ev.success, "pushing the target straight into the can must be rejected"


def test_immovable_object_in_the_lane(dbs):
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.80, y: 0.0}}",
                      "{name: post, type: soda_can, pose: {x: 0.66, y: 0.03}, movable: false}"])
    scene = scene_of(world, dbs)
    ev = scene.evaluate("clutter", *frontal(scene))
    assert not ev.success and ev.stage == "touch" and "may not move" in ev.reason


@pytest.fixture(scope="module")
def random_scene(dbs):
    rng = np.random.default_rng(7)
    objects, placed = [], []
    while len(objects) < 5:
        kind = TYPES[len(objects) % 2]
        pose = np.array([rng.uniform(0.58, 0.92), rng.uniform(-0.2, 0.2), 0.0])
        fp = place(shapely.Point(0, 0).buffer(0.035), pose)
        if any(fp.distance(q) < 0.005 for q in placed):
            continue
        placed.append(fp)
        name = "target" if not objects else f"o{len(objects)}"
        objects.append(f"{{name: {name}, type: {kind}, pose: {{x: {pose[0]:.4f}, y: {pose[1]:.4f}}}}}")
    return scene_of(world_of(objects), dbs, n_samples=5, seed=1)


def test_planners_nest_and_every_rejection_has_a_reason(random_scene):
    counts = dict.fromkeys(PLANNERS, 0)
    for d, o in random_scene.candidates():
        evs = {p: random_scene.evaluate(p, d, o) for p in PLANNERS}
        for p, ev in evs.items():
            counts[p] += ev.success
            if not ev.success:
                assert ev.stage in STAGES and ev.reason
        assert not evs["static"].success or evs["push"].success
        assert not evs["push"].success or evs["clutter"].success
    assert counts["clutter"] >= counts["push"] >= counts["static"]
    assert counts["clutter"] > 0


def test_uncertainty_samples_make_it_harder(dbs):
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.76, y: 0.0}}",
                      "{name: can, type: soda_can, pose: {x: 0.76, y: 0.115}}"])
    one = scene_of(world, dbs, n_samples=1)
    many = scene_of(world, dbs, n_samples=20, sigma_xy=0.02, sigma_theta=0.2, seed=2)
    ok_one = sum(one.evaluate("clutter", d, o).success for d, o in one.candidates())
    ok_many = sum(many.evaluate("clutter", d, o).success for d, o in many.candidates())
    assert ok_many <= ok_one


def test_overlap_tests_match_shapely():
    rng = np.random.default_rng(0)
    disk = Shape2D(0.03, np.zeros(2), np.zeros((0, 2)), 0.03)
    box = Shape2D.of_polygon(np.array([[-0.02, -0.03], [0.02, -0.03], [0.02, 0.03], [-0.02, 0.03]]))
    geo = {id(disk): shapely.Point(0, 0).buffer(0.03, quad_segs=64),
           id(box): shapely.box(-0.02, -0.03, 0.02, 0.03)}
    for a, b in ((disk, disk), (disk, box), (box, disk), (box, box)):
        Xa = np.column_stack([rng.uniform(-0.08, 0.08, 400), rng.uniform(-0.08, 0.08, 400),
                              rng.uniform(-math.pi, math.pi, 400)])
        Xb = np.zeros((400, 3))
        got = overlap(a, Xa, b, Xb)
        want = np.array([place(geo[id(a)], X).intersects(geo[id(b)]) for X in Xa])
        dist = np.array([place(geo[id(a)], X).distance(geo[id(b)]) for X in Xa])
        clear = (dist > 1e-4) | (want & (np.array([place(geo[id(a)], X).intersection(geo[id(b)]).area
                                                   for X in Xa]) > 1e-7))
        np.testing.assert_array_equal(got[clear], want[clear])


def test_plan_with_the_arm(dbs):
    scene = scene_of(world_of(["{name: target, type: juice_bottle, pose: {x: 0.86, y: 0.05}}",
                               "{name: can, type: soda_can, pose: {x: 0.76, y: 0.06}}"]), dbs,
                     reach=REACH)
    result = plan(scene, "clutter")
    assert result.success, result.reason
    assert result.q_arm.shape[1] == 7 and len(result.X_WH) == len(result.q_arm)
    hand = result.X_WH[-1].translation()
    assert np.hypot(*(hand[:2] - result.evaluation.X_Wh_end[:2])) < 2e-3


def test_out_of_reach_is_a_reason(dbs):
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.62, y: 0.0}}"])
    ev = scene_of(world, dbs, reach=REACH).evaluate("clutter", 0.0, 0.0)
    assert not ev.success and ev.stage == "reach" and "base" in ev.reason


def test_failure_says_why(dbs):
    # a wide wall between the robot and the target: no side grasp gets there
    world = world_of(["{name: target, type: juice_bottle, pose: {x: 0.85, y: 0.0}}"],
                     "{name: wall, size: [0.02, 1.2, 0.3], center: [0.74, 0.0, 0.88]}")
    result = plan(scene_of(world, dbs), "clutter", with_arm=False)
    assert not result.success and result.evaluations == len(scene_of(world, dbs).candidates())
    assert "wall" in result.reason and "hand_immovable" in result.reason


def test_benchmark_scenes_and_summary_keys():
    import yaml

    from drake_push.bench.clutter import summarise
    from drake_push.scenario.schema import loads_scenario as loads
    from drake_push.validation.scenes import REGION, scene_dict

    d = scene_dict(3, seed=0)
    world = build_world(loads(yaml.safe_dump(d)))  # valid: no interpenetration, on the table
    assert len(world.objects) == 6 and world.object("target").type.name in TYPES
    for o in world.objects.values():
        assert REGION[0] <= o.pose[0] <= REGION[1] and REGION[2] <= o.pose[1] <= REGION[3]
    assert scene_dict(3, seed=0) == d and scene_dict(3, seed=1) != d

    def row(i, static, push, clutter):
        stats = {}
        for p, g in (("static", static), ("push", push), ("clutter", clutter)):
            stats[p] = {"grasps": g, "evaluations": 10, "eval_s_mean": 1e-3,
                        "first_grasp_s": 0.01 if g else None, "has_grasp": g > 0}
        return {"scene": i, "planners": stats}

    rows = [row(0, 3, 4, 5), row(1, 0, 0, 2), row(2, 1, 1, 1)]
    out = summarise(rows, top=2)
    assert set(out) == {"scenes", "planners"} and set(out["planners"]) == set(PLANNERS)
    keys = {"eval_ms_mean", "first_grasp_ms_median", "scenes_with_grasp", "scenes_with_grasp_top60",
            "grasps_per_scene_mean"}
    assert all(set(v) == keys for v in out["planners"].values())
    # the two most complex scenes: 1 (no static grasp) and 2 (one)
    assert out["planners"]["clutter"]["scenes_with_grasp_top60"] == 2
    assert out["planners"]["static"]["scenes_with_grasp_top60"] == 1
    assert out["planners"]["clutter"]["eval_ms_mean"] == pytest.approx(1.0)


def test_execution_in_drake_physics(dbs):
    from drake_push.validation.clutter import execution_of, simulate_execution

    scene = scene_of(world_of(["{name: target, type: juice_bottle, pose: {x: 0.90, y: 0.0}}",
                               "{name: can, type: soda_can, pose: {x: 0.80, y: 0.13}}"]), dbs, reach=REACH)
    grasp = plan(scene, "clutter")
    assert grasp.success, grasp.reason
    ex = execution_of(scene, grasp)
    out = simulate_execution(scene, ex, mode="physics", time_step=2e-3)
    assert out["target_grasped"], out
    assert out["hand_err_mm"] < 10.0
    # The brushed can: the lookup predicts 15 mm of motion, Drake 32 mm at this 2 ms step (42 mm at
    # 1 ms; on the can's plain base, before its feet, 28 and 40 mm): the model's error here is
    # 20-30 mm and the bound is there to catch a wrong lookup (a shove of the wrong object or way).
    assert set(out["obstacle_err_mm"]) == {"can"} and out["obstacle_err_mm"]["can"] < 25.0
    # what moved, as simulated, against what the plan predicts (the can is shoved aside)
    assert set(out["moved_mm"]) == {"target", "can"}
    predicted = 1000 * np.hypot(*(ex.object_poses["target"][-1][:2] - scene.world.objects["target"].pose[:2]))
    assert abs(out["moved_mm"]["target"] - predicted) < 15.0, (out["moved_mm"], predicted)
    assert out["moved_mm"]["can"] > 10.0


def test_stacked_lookups_match_each_database(dbs):
    from drake_push.planning.clutter_tables import StackedDatabases

    order = [dbs["juice_bottle"], dbs["soda_can"], dbs["juice_bottle"]]
    table = StackedDatabases(order)
    rng = np.random.default_rng(4)
    X = np.column_stack([rng.uniform(0.03, 0.2, 60), rng.uniform(-0.15, 0.15, 60), rng.uniform(-3, 3, 60)])
    o = np.repeat([0, 1, 2], 20)
    s = np.linspace(0.0, 0.2, 7)
    got = table.predict(o, X, s, 0.2)
    back, front = table.interval(o, X)
    for k, db in enumerate(order):
        sel = o == k
        want, _ = db.predict(X[sel], s)
        np.testing.assert_allclose(got[:, sel], want, atol=1e-9)
        b, f = db.contact_interval(X[sel])
        np.testing.assert_allclose(back[sel], b)
        np.testing.assert_allclose(front[sel], f)
        np.testing.assert_allclose(table.grasp_distance(o[sel], X[sel]), db.grasp_distance(X[sel]))
