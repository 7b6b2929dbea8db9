"""The Sweep action: nu covers the simulated object, the goal and support hold, avoided objects and
the furniture are respected, failures say why."""

import math

import numpy as np
import pytest
import shapely
import yaml

from drake_push import DIAGRAMS_DIR
from drake_push.capture.region import parameter_cases, push_models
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
from tests.core.test_calibrated import calibration_doc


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


@pytest.fixture(scope="module")
def calibrated_box(tmp_path_factory):
    """The large box calibrated (3, -2) +- 1 mm off its centre, c 60 +- 3 mm, mu_c 0.45 +- 0.03."""
    path = tmp_path_factory.mktemp("cal") / "large_box.yaml"
    path.write_text(yaml.safe_dump(calibration_doc("large_box", offset=(3.0, -2.0), c_mm=60.0, mu=0.45,
                                                   spread=1.0, c_spread=3.0, mu_spread=0.03)))
    return path


def test_a_calibrated_object_is_swept_under_its_calibrated_cases(ctx, calibrated_box):
    otype = ctx.world.objects["box"].type
    plain = push_models(otype, "grid")
    cal = otype.with_calibration(calibrated_box).calibrated()
    cases = push_models(otype, "grid", cal)
    assert [(p, m) for p, _, _, m in plain] == parameter_cases(otype, "grid")
    assert {m for *_, m in plain} == {0.3, 0.6} and {round(m, 9) for *_, m in cases} == {0.42, 0.48}
    assert len(cases) == 16 and {p for p, *_ in cases} == {"uniform"}
    assert {round(c, 6) for _, _, c, _ in cases} == {0.057, 0.063}
    # a centred box: the centre's box mirrored through the centroid (the capture regions' cases)
    assert {tuple(np.round(np.abs(x), 6)) for _, x, _, _ in cases} == {(0.004, 0.003)}


def test_a_calibrated_sweep_differs_and_covers_its_cases(ctx, ngr, swept, calibrated_box, monkeypatch):
    """The same context (its memo already holding the uncalibrated sweep's simulations) plans
    the calibrated box: its own cases are simulated, and nu[-1] covers every sample under each."""
    box = ctx.world.objects["box"]
    monkeypatch.setattr(box, "type", box.type.with_calibration(calibrated_box))
    a = sw.plan_sweep(ctx, "box", AwayGoal(ngr), ["can"])
    assert a.success, a.reason
    assert a.info["cases"] == 16 and swept.info["cases"] == 6
    n = len(ctx.samples["box"])
    final, plain = a.info["final_simulated"], swept.info["final_simulated"]
    assert final.shape == (16 * n, 3) and plain.shape == (6 * n, 3)
    gap = np.abs(final[:, None] - plain[None]).max(axis=-1).min(axis=1)  # to the nearest plain end
    assert gap.max() > 1e-3  # the calibrated ends are not the uncalibrated ones
    otype = box.type
    X_Ws0, distance = a.info["X_Ws0"], a.info["distance"]
    path = straight_path(np.zeros(3), distance, sw.SIM_STEP)
    pusher = Pusher(polygons=sw._sweep_polygons(otype, a.info["side"]))
    X_sO = se2.relative(X_Ws0, ctx.samples["box"])
    cover = shapely.union_all(place_many(otype.section(), a.final_samples)).buffer(1e-4)
    for pressure, centre, c, mu in push_models(otype, "grid", otype.calibrated()):
        r = simulate_push(otype.footprint(), pusher, path, X_sO, mu_c=mu, c=c, centre=np.asarray(centre),
                          pressure=pressure, max_step=sw.SIM_STEP)
        for g in place_many(otype.section(), se2.compose(X_Ws0, r.poses[:, -1])):
            assert cover.covers(g), (centre, c, mu)


def test_thin_tall_objects_are_not_swept_across_their_thin_side():
    """Pushed at the fingers' height (6 cm), a pop-tart box (4 x 6 cm base, 15 cm tall, mu 0.4) tips
    over when swept across its 4 cm side (0.4 x 6 > 0.8 x 2 cm) and slides along its 6 cm side
    (0.4 x 6 = 0.8 x 3 cm); the large box and the dumbbell slide either way."""
    from drake_push.core.objects import object_types

    types = object_types()
    box = types["poptart_box"]
    assert sw.tips(box, [0.0]) and not sw.tips(box, [math.pi / 2]) and sw.tips(box, [0.0, math.pi / 2])
    assert not sw.tips(types["large_box"], np.linspace(0, np.pi, 7))
    assert not sw.tips(types["dumbbell"], np.linspace(0, np.pi, 7))
