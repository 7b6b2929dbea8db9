"""The Sweep action: nu covers the simulated object, the goal and support hold, avoided objects and
the furniture are respected, failures say why."""

import math

import numpy as np
import pytest
import shapely

from drake_push import DIAGRAMS_DIR
from drake_push.capture.region import parameter_cases
from drake_push.core import se2
from drake_push.core.world import place_many
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.planning.rearrangement import sweep as sw
from drake_push.planning.rearrangement.action import AwayGoal, InHand
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.grasp import plan_push_grasp_action
from drake_push.planning.volumes import densify_path
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def ctx():
    return RearrangementContext(load_world(DIAGRAMS_DIR / "rearrange_fig4_7.yaml"))


@pytest.fixture(scope="module")
def ngr(ctx):
    """The NGR the planner gives the box: the volume of the can's push-grasp behind it."""
    grasp = plan_push_grasp_action(ctx, "can", [])
    assert grasp.success and "box" in grasp.penetrated
    return grasp.full_volume()


@pytest.fixture(scope="module")
def swept(ctx, ngr):
    a = sw.plan_sweep(ctx, "box", AwayGoal(ngr), ["can"])
    assert a.success, a.reason
    return a


def test_the_box_leaves_the_ngr_and_stays_on_the_shelf(ctx, ngr, swept):
    assert [s.label for s in swept.segments] == ["approach", "sweep", "retreat"]
    assert swept.segments[1].pushed == "box"
    assert "can" not in swept.penetrated
    final = swept.final_samples
    assert not ngr.hits(ctx.object_cover("box", final))
    region = ctx.world.objects["box"].support.region_W
    outlines = place_many(ctx.world.objects["box"].type.section(), final)
    assert all(region.buffer(sw.MODEL_MARGIN + 1e-6).covers(g) for g in outlines)
    assert ctx.hits_fixed("box", swept.nu.reshape(-1, 3)) == []  # not into the cabinet's walls


def test_nu_covers_every_sample_under_every_parameter_case(ctx, swept):
    """Independently re-simulate the sweep the plan describes: every final pose lies in nu[-1]'s
    region (the simulated poses and their margin copies)."""
    otype = ctx.world.objects["box"].type
    X_Ws0, side, distance = swept.info["X_Ws0"], swept.info["side"], swept.info["distance"]
    polys = sw._sweep_polygons(otype, side)
    path = straight_path(np.zeros(3), distance, sw.SIM_STEP)
    X_sO = se2.relative(X_Ws0, ctx.samples["box"])
    cover = shapely.union_all(place_many(otype.section(), swept.final_samples)).buffer(1e-4)
    for pressure, mu in parameter_cases(otype, "grid"):
        r = simulate_push(otype.footprint(), Pusher(polygons=polys), path, X_sO, mu_c=mu, pressure=pressure,
                          max_step=sw.SIM_STEP)
        final = se2.compose(X_Ws0, r.poses[:, -1])
        for g in place_many(otype.section(), final):
            assert cover.covers(g), (pressure, mu)


def test_the_volume_covers_the_hand_along_the_arm_path(ctx, swept):
    model = ctx.model(sw.SWEEP_PRESHAPE)
    qs = densify_path(ctx.goto.model, swept.joint_path)
    palms = np.array([model.hand_pose(q).translation() for q in qs[::4]])
    inside = ctx.grid.origin[2] + 0.01 < palms[:, 2]
    assert swept.full_volume().contains(palms[inside]).all()


def test_an_ngr_on_both_sides_of_the_box_leaves_no_sweep(ctx, ngr):
    blocked = ngr.union(ctx.object_volume("box", [[0.755, 0.25, 0.0], [0.755, -0.25, 0.0]]))
    b = sw.plan_sweep(ctx, "box", AwayGoal(blocked), ["can"])
    assert not b.success and "failed candidates by stage" in b.reason


def test_a_sweep_cannot_grasp_and_an_ngr_over_everything_fails_with_a_reason(ctx):
    assert "cannot grasp" in sw.plan_sweep(ctx, "box", InHand(), []).reason
    everything = ctx.grid.empty()
    everything.occupancy[...] = True
    a = sw.plan_sweep(ctx, "box", AwayGoal(everything), [])
    assert not a.success and "failed candidates by stage" in a.reason


def test_directions_lateral_first_and_the_palm_away_from_the_robot():
    d = sw.sweep_directions(np.zeros(2), np.array([1.0, 0.0]), 12)
    assert {round(math.degrees(x)) % 360 for x in d[:2]} == {90, 270}
    for phi in d:
        side = sw.palm_side(np.zeros(2), np.array([1.0, 0.0]), float(phi))
        palm = phi - side * math.pi / 2
        assert math.cos(palm) >= -1e-9  # facing away from the robot (or sideways)
