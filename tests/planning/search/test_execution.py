"""Executing a search: placement in explored space (thesis 5.6) and replanning (5.7)."""

import dataclasses as dc

import numpy as np
import pytest
import shapely

from drake_push.core.objects import object_type
from drake_push.planning.search.execution import (
    PlacementSurface,
    explored_placement,
    run_search,
    seen_objects,
)
from drake_push.planning.search.geometry import (
    CandidateGrid,
    ReachModel,
    _target_outline,
    _target_points,
    _transform_planar,
    look_at_camera,
    object_mesh,
    search_problem,
    segment_hits,
)
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import FurnitureConfig, ObjectConfig, PlanarPose, Scenario

Z = 0.73
TARGET = object_type("salt_shaker")
CAMERA = look_at_camera([-1.3, 0.0, Z + 0.8], [0.0, 0.0, Z])
GRID = CandidateGrid(resolution=0.03)


@pytest.fixture(scope="module")
def world():
    return build_world(Scenario(
        furniture=[FurnitureConfig("table", "table", PlanarPose())],
        objects=[ObjectConfig("box1", "large_box", PlanarPose(-0.2, 0.0, 0.0)),
                 ObjectConfig("hid", "soda_can", PlanarPose(0.05, 0.0, 0.0)),
                 ObjectConfig("j2", "juice_bottle", PlanarPose(-0.25, 0.4, 0.0)),
                 ObjectConfig("box2", "large_box", PlanarPose(0.1, -0.45, 30.0))]))


def test_hidden_object_is_found_and_triggers_a_replan(world):
    assert seen_objects(world, CAMERA, list(world.objects)) == {"box1", "j2", "box2"}
    run = run_search(world, CAMERA, TARGET, (0.3, 0.0, 0.0), Z, grid=GRID)
    assert run.found and run.failure is None
    assert run.initially_hidden == ("hid",)
    assert run.steps[0].removed == "box1" and run.steps[0].revealed == ("hid",)
    assert run.replans == 1
    assert run.steps[-1].found and not any(s.found for s in run.steps[:-1])
    assert np.all(np.diff([s.elapsed for s in run.steps]) > 0)
    assert run.time == run.steps[-1].elapsed
    assert "hid" in [s.removed for s in run.steps]  # the can stood in front of the target


def test_visible_target_costs_nothing(world):
    run = run_search(world, CAMERA, TARGET, (0.2, 0.55, 0.0), Z, grid=GRID)
    assert run.found and run.time == 0.0 and run.steps == []


def test_surface_slots_without_reuse(world):
    surface = PlacementSurface((1.0, -0.5, 1.7, 0.5))
    run = run_search(world, CAMERA, TARGET, (0.3, 0.0, 0.0), Z, grid=GRID, surface=surface,
                     reuse_explored=False)
    assert run.found
    assert {s.placement for s in run.steps} == {"surface"}
    spots = [s.placed_at for s in run.steps]
    assert len(set(spots)) == len(spots)


def test_explored_placement_meets_the_four_constraints(world):
    known = dc.replace(world, objects={k: v for k, v in world.objects.items() if k != "hid"})
    scene = search_problem(known, CAMERA, TARGET, GRID)
    obj = known.objects["j2"]
    remaining = [known.objects["box1"], known.objects["box2"]]
    pose = explored_placement(known, obj, scene, CAMERA, TARGET, remaining)
    assert pose is not None
    placed = dc.replace(obj, pose=pose)
    fp = placed.footprint_W()
    hidden = shapely.union_all(shapely.polygons(_transform_planar(_target_outline(TARGET),
                                                                  scene.poses)))
    assert not fp.intersects(hidden)  # 1. no penetration of unexplored volume
    pts = _transform_planar(_target_points(TARGET), scene.poses).reshape(-1, 3)
    pts[:, 2] += Z
    mesh = object_mesh(placed)
    hits, _ = segment_hits(mesh, np.zeros(len(mesh.faces), dtype=int), CAMERA.X_WC.translation(),
                           pts, 1)
    assert not hits.any()  # 2. occludes no unexplored volume (checked by ray casting)
    for r in remaining:  # 3. out of the reach lanes of the objects still to move
        half = ReachModel().hand_width / 2
        lane = shapely.box(-0.4, r.pose[1] - half, r.pose[0], r.pose[1] + half)
        assert not fp.intersects(lane)
    for o in known.objects.values():  # 4. no collision
        if o.name != "j2":
            assert not fp.intersects(o.footprint_W())
    assert obj.support.region_W.contains(fp)
