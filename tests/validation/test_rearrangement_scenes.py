"""Random rearrangement scenes (thesis ch. 4's benchmark): seeded, valid (apart, on their support
with a margin, within the declared counts), cluttered between the robot and the goal, and the
random set and Table 4.1's scenes cover what they say."""

import collections
import functools
import itertools

import numpy as np
import pytest
import shapely

from drake_push.core.errors import InputError
from drake_push.planning.rearrangement.action import InHand
from drake_push.scenario.rearrangement import rearrangement_task
from drake_push.validation.rearrangement_scenes import (
    CORRIDOR_HALF_WIDTH,
    EDGE_MARGIN,
    FURNITURE,
    GOAL_TYPES,
    HEAVY_TYPES,
    MAX_HEAVY_ON_SHELF,
    MAX_ON_SHELF,
    MIN_GAP,
    N_HEAVY,
    N_OBJECTS,
    UNCERTAINTY_LEVELS,
    random_rearrangement_scenario,
    random_rearrangement_world,
    random_set,
    scene_dict,
    table_4_1_seeds,
)

#: Poses are written rounded (0.1 mm, 0.01 deg): outlines may move by this much (m).
ROUNDING = 2e-4


@functools.cache
def sample_worlds():
    return [(seed, params, random_rearrangement_world(seed, **params)) for seed, params in random_set(24)]


def test_same_seed_same_scene_other_seed_other_scene():
    a, b = random_rearrangement_scenario(7), random_rearrangement_scenario(7)
    assert (a.objects, a.furniture, a.task) == (b.objects, b.furniture, b.task)  # Drake's configs lack ==
    assert scene_dict(7) == scene_dict(7)
    assert scene_dict(7)["objects"] != scene_dict(8)["objects"]
    params = random_set(10)[3][1]
    assert scene_dict(3, **params) == scene_dict(3, **params)


def test_scenes_are_valid_worlds_with_the_goal_in_hand():
    for _seed, params, world in sample_worlds():
        assert world.scenario.name.startswith(f"rearrange_{params['furniture']}_")
        obj, goal, planner, goto = rearrangement_task(world)
        assert (obj, planner, goto) == ("goal", "pushing", "rrt") and isinstance(goal, InHand)
        assert world.objects["goal"].type.graspable
        assert world.objects["goal"].type.name == params["goal_type"]


def test_objects_are_apart_and_inside_their_support_with_the_margin():
    for seed, params, world in sample_worlds():
        support = FURNITURE[params["furniture"]]["support"]
        prints = {o.name: o.footprint_W() for o in world.objects.values()}
        for o in world.objects.values():
            assert o.support.name == support
            assert o.support.region_W.buffer(-EDGE_MARGIN + ROUNDING).covers(prints[o.name]), (seed, o.name)
        for a, b in itertools.combinations(prints, 2):
            assert prints[a].distance(prints[b]) >= MIN_GAP - ROUNDING, (seed, a, b)


def test_counts_types_and_uncertainty_are_as_asked():
    for seed, params, world in sample_worlds():
        objects = list(world.objects.values())
        assert len(objects) == params["n_objects"]
        assert N_OBJECTS[0] <= len(objects) <= N_OBJECTS[1]
        heavy = [o for o in objects if o.type.name in HEAVY_TYPES]
        assert len(heavy) == params["n_heavy"] and N_HEAVY[0] <= len(heavy) <= N_HEAVY[1]
        assert all(not o.type.liftable for o in heavy)
        sigmas = {(o.sigma_xy, o.sigma_theta, o.samples) for o in objects}
        expected = {"none": (0.0, 0.0, 1), "sigma2": (0.005, 0.034, 10), "2cm": (0.02, 0.05, 10)}
        assert sigmas == {expected[params["uncertainty"]]}, seed


def test_most_scenes_have_clutter_between_the_robot_and_the_goal():
    blocked = 0
    for _seed, _params, world in sample_worlds():
        goal = world.objects["goal"]
        base = world.X_WB.translation()[:2]
        corridor = shapely.LineString([base, goal.pose[:2]]).buffer(CORRIDOR_HALF_WIDTH)
        blocked += any(o.footprint_W().intersects(corridor) for o in world.objects.values() if o is not goal)
    assert blocked >= 0.8 * len(sample_worlds())


def test_the_goal_is_in_the_reachable_band():
    for _seed, params, world in sample_worlds():
        x0, x1, y0, y1 = FURNITURE[params["furniture"]]["goal_box"]
        x, y, _ = world.objects["goal"].pose
        assert x0 - ROUNDING <= x <= x1 + ROUNDING and y0 - ROUNDING <= y <= y1 + ROUNDING


def test_random_set_covers_furniture_uncertainty_and_heavy_counts():
    rs = random_set(100)
    assert [s for s, _ in rs] == list(range(100))
    assert random_set(100) == rs
    params = [p for _, p in rs]
    assert {p["furniture"] for p in params} == set(FURNITURE)
    assert {p["uncertainty"] for p in params} == set(UNCERTAINTY_LEVELS)
    assert {p["n_heavy"] for p in params} == {0, 1, 2}
    assert {p["n_objects"] for p in params} == set(range(N_OBJECTS[0], N_OBJECTS[1] + 1))
    pairs = collections.Counter((p["furniture"], p["uncertainty"]) for p in params)
    assert len(pairs) == 6 and min(pairs.values()) >= 15
    assert random_set(5, seed0=40)[0][0] == 40


def test_the_fullest_shelf_scenes_of_the_random_set_build():
    shelf = [(s, p) for s, p in random_set(100) if p["furniture"] == "shelf"
             and p["n_heavy"] == MAX_HEAVY_ON_SHELF and p["n_objects"] == MAX_ON_SHELF]
    assert shelf
    for seed, params in shelf[:3]:  # the fullest: a large object and 4 more on the cabinet's shelf
        assert len(random_rearrangement_world(seed, **params).objects) == MAX_ON_SHELF
    assert all(p["n_objects"] <= MAX_ON_SHELF for _, p in random_set(100) if p["furniture"] == "shelf")


def test_table_4_1_seeds_are_five_table_scenes_with_different_goal_types():
    seeds = table_4_1_seeds()
    assert len(set(seeds)) == 5
    worlds = [random_rearrangement_world(s) for s in seeds]
    assert [w.objects["goal"].type.name for w in worlds] == list(GOAL_TYPES)
    for w in worlds:
        assert w.scenario.furniture[0].type == "table"
        assert all(o.sigma_xy == 0 and o.type.graspable and o.type.liftable for o in w.objects.values())


@pytest.mark.parametrize(("kw", "expected"), [
    ({"furniture": "fridge"}, "furniture must be one of table, shelf"),
    ({"uncertainty": "sigma3"}, "uncertainty must be one of none, sigma2, 2cm"),
    ({"n_objects": 9}, "n_objects must be one of"),
    ({"n_objects": 3, "n_heavy": 3}, "n_heavy must be one of 0, 1, 2"),
    ({"goal_type": "large_box"}, "goal_type must be one of"),
])
def test_bad_parameters_are_input_errors(kw, expected):
    with pytest.raises(InputError, match=expected):
        random_rearrangement_scenario(0, **kw)


def test_scenes_are_written_as_scenario_files():
    scenario = random_rearrangement_scenario(5)
    assert scenario.task.rearrange.goal_object == "goal"
    assert np.isfinite([o.pose.x for o in scenario.objects]).all()
