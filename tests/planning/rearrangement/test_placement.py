"""Stable placements (StablePoses(o) - NGR): on a support, inside it with a margin, off the NGR, the
other objects, avoidVol and the furniture; on another support when one is covered; PoseGoal regions."""

import time

import numpy as np
import pytest
import shapely

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.world import place
from drake_push.planning.rearrangement.action import AwayGoal, InHand, PoseGoal
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.placement import SUPPORT_MARGIN, Placement, stable_placements
from drake_push.planning.volumes import Volume, object_volume
from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import loads_scenario

SHELF = """
name: two_boards
robot:
  base: {xyz: [0.0, 0.0, 0.60], rpy_deg: [0, 0, 0]}
furniture:
  - {name: shelf, type: bookshelf, pose: {x: 0.85, y: 0.0, theta_deg: 0}}
objects:
  - {name: can, type: soda_can, pose: {x: 0.80, y: 0.10, theta_deg: 0}, support: shelf/shelf_1}
  - {name: box, type: poptart_box, pose: {x: 0.82, y: -0.15, theta_deg: 30}, support: shelf/shelf_1}
"""


@pytest.fixture(scope="module")
def ctx():
    return RearrangementContext(load_world(DIAGRAMS_DIR / "push_grasp_clutter.yaml"))


@pytest.fixture(scope="module")
def shelf():
    return RearrangementContext(build_world(loads_scenario(SHELF)))


def _covering(ctx: RearrangementContext, supports) -> Volume:
    """An NGR filling the space above the named supports (their whole region, 0.3 m up)."""
    occ = np.zeros(ctx.grid.shape, dtype=bool)
    c = ctx.grid.centres(np.ones(ctx.grid.shape, dtype=bool)).reshape(*ctx.grid.shape, 3)
    for name in supports:
        s = ctx.world.supports[name]
        x0, y0, x1, y1 = s.region_W.bounds
        occ |= ((c[..., 0] > x0 - 0.02) & (c[..., 0] < x1 + 0.02) & (c[..., 1] > y0 - 0.02)
                & (c[..., 1] < y1 + 0.02) & (c[..., 2] > s.z - 0.02) & (c[..., 2] < s.z + 0.3))
    return Volume(ctx.grid, occ)


def _check(ctx, obj, placements: list[Placement], blocked: list[Volume]):
    t = ctx.world.object(obj).type
    for p in placements:
        s = ctx.world.supports[p.support]
        assert p.z == s.z
        assert s.region_W.buffer(-SUPPORT_MARGIN + 1e-6).contains(place(t.section(), p.pose))
        vol = object_volume(t, p.pose, p.z, ctx.grid)
        assert vol.outside == 0
        for b in blocked:
            assert not vol.intersects(b)
        for box in ctx.world.boxes:  # the furniture: touching the board below is fine
            lo, hi = box.z_range
            if hi > p.z + 1e-3 and lo < p.z + t.height:
                assert place(t.section(), p.pose).intersection(box.footprint_W).area < 1e-6


def test_placements_on_the_table_miss_the_ngr_and_the_other_objects(ctx):
    ngr = ctx.object_volume("target", ctx.samples["target"]).union(ctx.volumes["can"])
    stable_placements(ctx, "can", AwayGoal(ngr), ["bottle"])  # warm the per-shape cache
    t0 = time.perf_counter()
    pl = stable_placements(ctx, "can", AwayGoal(ngr), ["bottle"], n=64)
    dt = time.perf_counter() - t0
    assert len(pl) == 64
    assert dt < 0.1  # a few ms on a quiet machine
    others = [v for n, v in ctx.volumes.items() if n != "can"]
    _check(ctx, "can", pl, [ngr, *others])
    costs = [p.cost for p in pl]
    assert costs == sorted(costs)
    # near the can first: the best is within 15 cm of where it stands
    assert np.hypot(*(pl[0].pose[:2] - ctx.world.objects["can"].pose[:2])) < 0.15
    # deterministic
    again = stable_placements(ctx, "can", AwayGoal(ngr), ["bottle"], n=64)
    assert all(np.array_equal(a.pose, b.pose) for a, b in zip(pl, again, strict=True))


def test_a_non_round_object_keeps_its_yaw_relative_to_the_robot(ctx):
    pl = stable_placements(ctx, "poptarts", AwayGoal(ctx.volumes["poptarts"]), [], n=16)
    assert pl
    o = ctx.world.objects["poptarts"]
    for p in pl:
        b = np.arctan2(p.pose[1], p.pose[0]) - np.arctan2(o.pose[1], o.pose[0])
        assert abs(p.pose[2] - (o.pose[2] + b)) < 1e-9
    others = [v for n, v in ctx.volumes.items() if n != "poptarts"]
    _check(ctx, "poptarts", pl, [ctx.volumes["poptarts"], *others])


def test_an_ngr_covering_every_support_leaves_no_placement(ctx):
    assert stable_placements(ctx, "can", AwayGoal(_covering(ctx, ctx.world.supports)), []) == []


def test_the_other_board_when_one_is_covered(shelf):
    ngr = _covering(shelf, ["shelf/shelf_1"])
    pl = stable_placements(shelf, "can", AwayGoal(ngr), [], n=32)
    assert pl and {p.support for p in pl} <= {"shelf/shelf_0", "shelf/shelf_2"}
    _check(shelf, "can", pl, [ngr, shelf.volumes["box"]])
    # uncovered, the can's own board comes first (nearest)
    free = stable_placements(shelf, "can", AwayGoal(shelf.grid.empty()), [], n=8)
    assert free[0].support == "shelf/shelf_1"
    # the bookshelf's sides and back are never crossed
    assert all(abs(p.pose[1] - 0.0) < 0.43 and p.pose[0] < 0.85 + 0.175 for p in pl)


def test_pose_goal_candidates_lie_in_the_goal_region(ctx):
    goal = PoseGoal((0.86, 0.0, 0.0), "table/top", tol_xy=0.04)
    pl = stable_placements(ctx, "can", goal, [], n=16)
    assert pl and all(p.support == "table/top" for p in pl)
    assert np.allclose(pl[0].pose[:2], goal.pose[:2])  # the goal pose itself first (it is free)
    assert all(goal.contains(p.pose) for p in pl)
    # a goal on the target's spot: no candidate (the target's volume is in the way)
    assert stable_placements(ctx, "can", PoseGoal((0.72, 0.0, 0.0), "table/top", tol_xy=0.02), []) == []


def test_bad_input(ctx):
    with pytest.raises(InputError):
        stable_placements(ctx, "can", InHand(), [])
    with pytest.raises(InputError):
        stable_placements(ctx, "can", PoseGoal((0.8, 0.0, 0.0), "nowhere/top"), [])
    with pytest.raises(InputError):
        stable_placements(ctx, "nothing", AwayGoal(ctx.grid.empty()), [])


def test_outline_is_inside_the_region_even_at_its_corners(ctx):
    """A box object yawed at the table's corner: the test uses the outline, not the centre."""
    pl = stable_placements(ctx, "poptarts", AwayGoal(ctx.grid.empty()), [], n=64)
    region = ctx.world.supports["table/top"].region_W
    t = ctx.world.objects["poptarts"].type
    assert all(region.buffer(-SUPPORT_MARGIN + 1e-6).contains(place(t.section(), p.pose)) for p in pl)
    assert shapely.area(region) > 0
