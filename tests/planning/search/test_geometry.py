"""Scene geometry -> abstract problem: visibility by ray casting, straight-reach accessibility."""

import numpy as np
import pytest
import trimesh

from drake_push.core.errors import InputError
from drake_push.core.objects import object_type
from drake_push.planning.search.geometry import (
    CandidateGrid,
    ReachModel,
    in_view,
    look_at_camera,
    scene_mesh,
    search_problem,
    segment_hits,
)
from drake_push.planning.search.planners import solve
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import FurnitureConfig, ObjectConfig, PlanarPose, Scenario

TABLE_Z = 0.73
TARGET = object_type("salt_shaker")
CAMERA = look_at_camera([-1.3, 0.0, TABLE_Z + 0.8], [0.0, 0.0, TABLE_Z])
GRID = CandidateGrid(resolution=0.03)


def table_world(*objects):
    return build_world(Scenario(
        furniture=[FurnitureConfig("table", "table", PlanarPose())],
        objects=[ObjectConfig(n, t, PlanarPose(x, y, th)) for n, t, x, y, th in objects]))


def test_one_bottle_hides_what_is_behind_it():
    world = table_world(("j", "juice_bottle", 0.0, 0.0, 0.0))
    s = search_problem(world, CAMERA, TARGET, GRID)
    assert s.problem.names == ("j",)
    assert s.occluded_by.all() and s.counts["occluded"] == len(s.poses) > 0
    # every hidden pose is behind the bottle, seen from the camera (x grows away from it)
    assert np.all(s.poses[:, 0] > 0.0) and np.all(np.abs(s.poses[:, 1]) < 0.15)
    assert s.problem.total_volume == pytest.approx(len(s.poses) * s.cell_volume)
    reach = ReachModel()
    assert s.reach_length[0] == pytest.approx(0.4)  # from the table's front edge x = -0.4
    assert s.problem.times[0] == pytest.approx(2 * 0.4 / 0.1 + reach.grasp_time + reach.place_time)
    assert sum(s.counts[k] for k in ("colliding", "visible", "out_of_view", "behind_furniture",
                                     "occluded")) == s.counts["total"]


def test_front_object_blocks_the_reach_and_large_boxes_occlude_jointly():
    world = table_world(("front", "large_box", -0.2, 0.0, 0.0),
                        ("back", "juice_bottle", 0.25, 0.0, 0.0),
                        ("left", "large_box", 0.0, 0.33, 0.0))
    p = search_problem(world, CAMERA, TARGET, GRID).problem
    assert p.blocked_by[p.names.index("back")] & 1 << p.names.index("front")
    assert p.blocked_by[p.names.index("front")] == 0
    joint = [set(p.names_of(m)) for m in p.occluder_masks if bin(m).count("1") > 1]
    assert {"front", "back"} in joint  # the bottle stands in the box's shadow
    plans = {a: solve(p, a) for a in ("greedy", "astar", "cc")}
    assert plans["cc"].expected_time == pytest.approx(plans["astar"].expected_time)
    for plan in plans.values():
        assert p.order_violation(plan.order) is None


def test_hidden_volume_in_the_sweep_blocks_the_reach():
    # camera far to the left: the box's shadow falls across the bottle's reach lane,
    # although the box itself is outside the lane
    camera = look_at_camera([-1.0, 1.2, TABLE_Z + 0.6], [0.0, 0.0, TABLE_Z])
    world = table_world(("box", "large_box", -0.2, 0.25, 0.0),
                        ("bottle", "juice_bottle", 0.3, 0.0, 0.0))
    s = search_problem(world, camera, TARGET, GRID)
    p = s.problem
    box = world.objects["box"].footprint_W()
    lane = ReachModel().hand_width / 2
    assert box.bounds[1] > lane  # not physically in the lane
    assert p.blocked_by[p.names.index("bottle")] == 1 << p.names.index("box")


def test_out_of_view_and_no_hidden_volume():
    narrow = look_at_camera([-1.3, 0.0, TABLE_Z + 0.8], [0.0, 0.0, TABLE_Z], fov_y_deg=10.0)
    world = table_world(("j", "juice_bottle", 0.0, 0.0, 0.0))
    assert search_problem(world, narrow, TARGET, GRID).counts["out_of_view"] > 0
    # a camera that looks away from the only object: nothing can be revealed by removing it
    away = look_at_camera([-1.3, 0.0, TABLE_Z + 0.8], [0.3, -0.6, TABLE_Z], fov_y_deg=8.0)
    far = table_world(("c", "soda_can", 0.0, 0.5, 0.0))
    with pytest.raises(InputError, match="cannot be hidden"):
        search_problem(far, away, TARGET, GRID)


def test_in_view_projection():
    pts = np.array([[0.0, 0.0, TABLE_Z], [-1.3, 0.0, TABLE_Z + 0.8 - 0.01], [0.0, 50.0, TABLE_Z]])
    assert in_view(CAMERA, pts).tolist() == [True, False, False]


def test_ray_backends_agree():
    world = table_world(("a", "large_box", -0.1, 0.1, 20.0), ("b", "juice_bottle", 0.2, -0.2, 0.0))
    mesh, owner = scene_mesh(world)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.4, 0.4, 500), rng.uniform(-0.7, 0.7, 500),
                           TABLE_Z + rng.uniform(0.01, 0.1, 500)])
    origin = CAMERA.X_WC.translation()
    slow = segment_hits(mesh, owner, origin, pts, 2, backend="trimesh")
    assert slow[0].any()
    if trimesh.ray.has_embree:
        fast = segment_hits(mesh, owner, origin, pts, 2, backend="embree")
        assert (fast[0] == slow[0]).mean() > 0.99  # float32 BVH: grazing rays may differ
    with pytest.raises(InputError, match="unknown ray backend"):
        segment_hits(mesh, owner, origin, pts, 2, backend="optix")


def test_shelf_boards_hide_nothing_and_block_views():
    world = build_world(Scenario(
        furniture=[FurnitureConfig("shelf", "bookshelf", PlanarPose())],
        objects=[ObjectConfig("j", "juice_bottle", PlanarPose(-0.05, 0.0, 0.0), "shelf/shelf_1")]))
    camera = look_at_camera([-1.2, 0.0, 2.2], [0.0, 0.0, 0.9], fov_y_deg=80)
    s = search_problem(world, camera, TARGET, GRID)
    assert s.counts["behind_furniture"] > 0  # the lower shelves, seen from above
    assert s.problem.names == ("j",)
