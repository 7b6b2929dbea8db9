"""PushGrasp and the static grasp as rearrangement actions."""

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.grasp import (
    N_DIRECTIONS,
    corridor_hits,
    plan_push_grasp_action,
    plan_static_grasp_action,
    ranked_directions,
)
from drake_push.planning.volumes import densify_path
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def ctx():
    return RearrangementContext(load_world(DIAGRAMS_DIR / "push_grasp_clutter.yaml"))


def test_push_grasp_action_holds_the_object_and_covers_its_motion(ctx):
    a = plan_push_grasp_action(ctx, "target", [])
    assert a.success, a.reason
    assert [s.label for s in a.segments] == ["approach", "push", "close"]
    assert a.segments[1].pushed == "target" and a.segments[2].held == "target"
    assert a.in_hand and a.X_HO is not None
    np.testing.assert_allclose(a.nu[0][:, :2], ctx.samples["target"][:, :2], atol=1e-9)
    dtheta = np.angle(np.exp(1j * (a.nu[0][:, 2] - ctx.samples["target"][:, 2])))
    np.testing.assert_allclose(dtheta, 0.0, atol=1e-6)
    # every configuration the checker visits lies in the volume (the hand's palm centre, sampled)
    qs = densify_path(ctx.goto.model, np.vstack([s.q for s in a.segments[:2]]))
    model = ctx.model(a.info["preshape"])
    palms = np.array([model.hand_pose(q).translation() for q in qs[::5]])
    assert a.full_volume().contains(palms).all()
    # the object's predicted poses are in it too
    z = ctx.world.objects["target"].z + 0.05
    centres = np.column_stack([a.nu.reshape(-1, 3)[:, :2], np.full(a.nu.size // 3, z)])
    assert a.full_volume().contains(centres).all()
    assert "target" not in a.penetrated


def test_avoided_objects_are_never_penetrated(ctx):
    free = plan_push_grasp_action(ctx, "target", [])
    assert free.success
    avoid = list(free.penetrated) or ["can"]
    a = plan_push_grasp_action(ctx, "target", avoid)
    if not a.success:
        assert a.reason
        return
    assert not set(avoid) & set(a.penetrated)
    # independently: Drake's collision query with every object at its mean pose finds the robot
    # touching none of the avoided objects anywhere along the action's path
    model = RobotPlanningModel(ctx.world, a.info["preshape"])
    qs = densify_path(model, a.joint_path[:-1])
    for q in qs[::3]:
        touched = {b for pair in model.colliding_bodies(q) for b in pair}
        assert not touched & set(avoid), (q, touched)


def test_directions_ranked_by_objects_in_the_corridor(ctx):
    preferred = np.linspace(0, 2 * np.pi, N_DIRECTIONS, endpoint=False)
    ranked = ranked_directions(ctx, "target", [], preferred)
    assert sorted(ranked.tolist()) == sorted(preferred.tolist())
    hits = [corridor_hits(ctx, "target", [], d) for d in ranked]
    assert hits == sorted(hits) and hits[-1] > hits[0]
    # avoided objects do not count (they are obstacles of the planar sweeps instead)
    assert all(corridor_hits(ctx, "target", list(ctx.movable), d) == 0 for d in preferred)


def test_static_grasp_fails_under_large_uncertainty_and_names_why(ctx):
    a = plan_static_grasp_action(ctx, "target", [])  # 1.5 cm / 0.1 rad: no static grasp encloses it
    assert not a.success and "grasp zone" in a.reason


def test_ungraspable_object_fails_with_reason(ctx):
    a = plan_push_grasp_action(ctx, "big_box", [])
    assert not a.success and "not graspable" in a.reason


def test_the_approach_starts_where_the_gotos_hand_clears_the_object(ctx):
    """The GoTo brings the hand to the approach's top with the GoTo's preshape: there it must be
    clear of every place the object's samples put it, and above the support's tallest object."""
    from drake_push.planning.rearrangement.action import HAND_BELOW_PALM
    from drake_push.planning.rearrangement.context import GOTO_PRESHAPE

    a = plan_push_grasp_action(ctx, "target", [])
    assert a.success, a.reason
    q_top = a.segments[0].q[0]
    assert ctx.goto.config_free(q_top, {"target": ctx.samples["target"]})
    o = ctx.world.objects["target"]
    tallest = max(m.type.height for m in ctx.world.objects.values() if m.support.name == o.support.name)
    z_top = ctx.model(GOTO_PRESHAPE).hand_pose(q_top).translation()[2]
    assert z_top - HAND_BELOW_PALM >= o.z + tallest  # the whole lift on a table (1.5 m clearance)
    lifts = ctx.approach_lifts("target")
    assert lifts[0] > lifts[-1] and len(lifts) == 2


def test_under_a_shelf_the_approach_lift_fits_the_clearance():
    from drake_push.planning.rearrangement.action import HAND_BELOW_PALM, RETREAT_CLEARANCE
    from drake_push.planning.rearrangement.context import PUSH_HEIGHT

    shelf = RearrangementContext(load_world(DIAGRAMS_DIR / "rearrange_fig4_7.yaml"))
    o = shelf.world.objects["can"]
    top = PUSH_HEIGHT + shelf.approach_lifts("can")[0] + HAND_BELOW_PALM + RETREAT_CLEARANCE
    assert top <= o.support.clearance + 1e-9
    a = plan_push_grasp_action(shelf, "can", [])  # through the box (it is moved first)
    assert a.success, a.reason
    assert "box" in a.penetrated
    assert shelf.goto.config_free(a.segments[0].q[0], {"can": shelf.samples["can"]})


def test_the_closing_fingers_sweep_what_neither_end_covers():
    """From the open preshape (fingers in the palm plane) to the closed one the fingertips pass
    through space that neither end's footprint holds; finger_sweep holds it."""
    import shapely

    from drake_push.core.robot_facts import Preshape
    from drake_push.planning.rearrangement.grasp import finger_sweep
    from drake_push.plant.hand import hand_footprint

    band = (-0.06, 0.3)
    a, b = Preshape(0.0, 0.2), Preshape(0.0, 2.0)

    def union(polys):
        return shapely.union_all([shapely.Polygon(P) for P in polys])

    ends = union([*hand_footprint(a, band).polygons, *hand_footprint(b, band).polygons])
    middle = union(hand_footprint(Preshape(0.0, 1.0), band).polygons)
    missed = middle.difference(ends.buffer(0.005))
    assert missed.area > 1e-4  # the half-closed fingers reach where neither end does
    sweep = union(finger_sweep(a, b, band))
    assert sweep.covers(ends.buffer(-1e-6))
    # the steps (FINGER_SWEEP_STEP) are under a finger's width apart: what they leave of the
    # half-closed footprint is slivers
    assert sweep.intersection(missed).area >= 0.95 * missed.area
    assert union(finger_sweep(b, a, band)).symmetric_difference(sweep).area < 1e-9  # opening: the same


def test_a_static_grasp_whose_closing_fingers_sweep_a_neighbour_disturbs_it():
    """Table 4.1 scene 27 (``validate rearrangement``): battery_pack_3 stands 2 mm beyond the open
    fingers (proximal 0.2) of battery_pack_5's static grasp and inside their closing sweep; the
    closing shoved it 24 mm in Drake. That grasp reports it disturbed, and the action takes the
    same direction's narrower preshape, whose fingers leave it alone."""
    from drake_push.validation.rearrangement_scenes import random_rearrangement_world

    world = random_rearrangement_world(27)
    wide = plan_static_grasp_action(RearrangementContext(world, grasp_proximals=(0.2,)), "battery_pack_5", [])
    assert wide.success, wide.reason
    assert "battery_pack_3" in wide.penetrated
    a = plan_static_grasp_action(RearrangementContext(world), "battery_pack_5", [])
    assert a.success, a.reason
    assert a.info["preshape"].proximal > 0.2 and "battery_pack_3" not in a.penetrated
    assert np.isclose(a.info["direction"], wide.info["direction"])


def test_face_misalignment_is_the_angle_to_the_nearest_face_normal():
    import math

    from drake_push.core.objects import object_types
    from drake_push.planning.rearrangement.grasp import face_misalignment

    types = object_types()
    box = types["poptart_box"]
    for deg, want in ((0, 0), (10, 10), (46, 44), (80, 10), (90, 0), (-30, 30), (180, 0)):
        assert math.degrees(face_misalignment(box, np.radians([deg]))) == pytest.approx(want, abs=1e-6)
    assert math.degrees(face_misalignment(box, np.radians([0, 46]))) == pytest.approx(44)  # the worst sample
    assert face_misalignment(types["soda_can"], np.radians([46])) == 0.0  # round: its yaw does not matter


def test_a_pickup_grasp_holds_a_box_square_to_its_faces():
    """Fig. 4.6 (``validate rearrangement``): the pop-tart box's grasp of no push distance closed
    46 deg from square and the box turned 44 deg in the hand; the grasp now holds every final
    sample within MAX_FACE_MISALIGNMENT of square."""
    import math

    from drake_push.planning.rearrangement import grasp as gr

    world = load_world(DIAGRAMS_DIR / "rearrange_fig4_6.yaml")
    otype = world.object("poptarts").type

    def turn(a):  # at the push's end (nu[-2]): the close then draws the box in (nu[-1])
        return gr.face_misalignment(otype, a.nu[-2][:, 2] - a.info["X_Wh_end"][2])

    c = RearrangementContext(world)
    a = plan_push_grasp_action(c, "poptarts", [], square=True)  # PickUp's
    assert a.success, a.reason
    assert turn(a) <= gr.MAX_FACE_MISALIGNMENT
    loose = plan_push_grasp_action(c, "poptarts", [])  # a goal's grasp: holding is enough
    assert loose.success, loose.reason
    assert turn(loose) > math.radians(20.0)
