"""Capture regions: exact first-contact geometry, linearity, the appendix-A shortcut,
conservative queries checked by direct simulation, symmetry, the sweep region."""

import math

import numpy as np
import pytest
import shapely

from drake_push.capture.geometry import START_GAP, object_convex_parts, x_contact
from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import (
    CAPTURED,
    RegionSpec,
    build_capture_region,
)
from drake_push.core.objects import object_type
from drake_push.core.robot_facts import Preshape
from drake_push.core.world import place
from drake_push.plant.hand import hand_footprint

BAND = (-0.06, 0.06)
HAND = hand_footprint(Preshape(0.0, 0.5), BAND)


@pytest.fixture(scope="module")
def can_regions():
    common = dict(object_name="soda_can", spread=0.0, proximal=0.5, band=BAND, d_max=0.3, dy=0.01, chunk=0.1)
    return (build_capture_region(RegionSpec(**common, params="appendix_a")),
            build_capture_region(RegionSpec(**common, params="grid")))


def test_x_contact_is_where_the_outlines_first_touch():
    box = object_type("poptart_box")
    parts = object_convex_parts(box)
    hand = shapely.union_all([shapely.Polygon(p) for p in HAND.polygons])
    ys = np.linspace(-0.15, 0.15, 13)
    for theta in (0.0, 0.4, 1.2):
        xc = x_contact(HAND.polygons, parts, ys, theta)
        for y, x in zip(ys, xc, strict=True):
            if not np.isfinite(x):
                far = place(box.section(), np.array([0.0, y, theta]))
                shifts = np.linspace(-0.5, 0.5, 200)
                swept = shapely.union_all([shapely.affinity.translate(far, t, 0) for t in shifts])
                assert swept.distance(hand) > 0
                continue
            at = place(box.section(), np.array([x, y, theta]))
            assert at.distance(hand) < 1e-6  # touching
            assert place(box.section(), np.array([x + 1e-4, y, theta])).distance(hand) > 0  # clear just ahead
            assert place(box.section(), np.array([x - 1e-3, y, theta])).intersection(hand).area > 0


def test_linearity_free_travel_does_not_change_the_outcome():
    from drake_push.mechanics.pusher import Pusher
    from drake_push.mechanics.simulate import simulate_push, straight_path

    can = object_type("soda_can")
    pusher = Pusher(polygons=HAND.polygons)
    ys = np.array([-0.09, -0.03, 0.05, 0.1])
    xc = x_contact(HAND.polygons, object_convex_parts(can), ys, 0.0)
    near = np.column_stack([xc + START_GAP, ys, np.zeros(4)])
    far = near + np.array([0.1, 0, 0])
    a = simulate_push(can.footprint(), pusher, straight_path(np.zeros(3), 0.15, 2e-3), near, mu_c=0.5,
                      pressure="rim", max_step=2e-3)
    b = simulate_push(can.footprint(), pusher, straight_path(np.zeros(3), 0.25, 2e-3), far, mu_c=0.5,
                      pressure="rim", max_step=2e-3)
    rel_a = a.final_poses - [0.15, 0, 0]
    rel_b = b.final_poses - [0.25, 0, 0]
    np.testing.assert_allclose(rel_a[:, :2], rel_b[:, :2], atol=2e-3)


def test_appendix_a_region_is_inside_the_parameter_grid_intersection(can_regions):
    a, g = can_regions
    assert len(g.params) == 6 and a.params == [("rim", 0.5)]
    # region(A) subset of the intersection <=> A needs at least as long a push everywhere
    assert np.all(a.s_star >= g.s_star - 1e-9)
    captured = np.isfinite(g.s_star)
    assert captured.sum() >= 10
    # and it is not needlessly smaller: rim + high mu_c is the worst case of the grid
    np.testing.assert_allclose(np.where(captured, a.s_star, 0), np.where(captured, g.s_star, 0), atol=1e-9)


def test_region_shape_and_queries(can_regions):
    a, _ = can_regions
    assert a.round and a.s_star.shape == (len(a.y), 1)
    # centred in front of the palm: captured at once on contact; far aside: never
    d = a.min_push_distance(np.array([[0.2, 0.0, 0.0], [0.2, 0.0, 2.0], [0.2, 0.25, 0.0], [0.02, 0.0, 0.0]]))
    assert d[0] == pytest.approx(d[1]) and d[0] < 0.2
    assert np.isinf(d[2])  # beside the hand
    assert np.isinf(d[3])  # overlapping the palm
    # symmetric in y
    np.testing.assert_allclose(a.s_star[:, 0], a.s_star[::-1, 0])
    assert a.contains(np.array([[0.2, 0.0, 0.0]]), distance=0.25)[0]
    assert not a.contains(np.array([[0.2, 0.0, 0.0]]), distance=0.05)[0]


def test_predicted_captures_are_grasps_in_direct_simulation(can_regions):
    """Conservative: every pose the region says a push captures ends grasped (worst parameters)."""
    from drake_push.mechanics.pusher import Pusher
    from drake_push.mechanics.simulate import simulate_push, straight_path

    a, _ = can_regions
    can = object_type("soda_can")
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(0.05, 0.2, 300), rng.uniform(-0.14, 0.14, 300), np.zeros(300)])
    d = a.min_push_distance(X)
    inside = np.isfinite(d) & (d < 0.25)
    assert 20 < inside.sum() < 300
    D = 0.25
    r = simulate_push(can.footprint(), Pusher(polygons=HAND.polygons), straight_path(np.zeros(3), D, 2e-3),
                      X[inside], mu_c=0.5, pressure="rim", max_step=2e-3)
    zone = GraspZone.from_hand(HAND.polygons)
    grasped = zone.grasped(r.final_poses - [D, 0, 0], can.center_of_mass)
    assert grasped.all()


def test_box_region_is_3d_and_pi_periodic():
    spec = RegionSpec("poptart_box", 0.0, 0.5, (-0.06, 0.09), d_max=0.2, dy=0.02, dtheta=math.radians(45),
                      params=(("uniform", 0.6),), chunk=0.1)
    r = build_capture_region(spec)
    assert r.period == pytest.approx(math.pi) and len(r.theta) == 4
    assert (r.outcome == CAPTURED).any() and (r.outcome != CAPTURED).any()
    X = np.array([[0.15, 0.0, 0.3], [0.15, 0.0, 0.3 + math.pi], [0.15, 0.0, 0.3 - math.pi]])
    d = r.min_push_distance(X)
    assert d[0] == pytest.approx(d[1]) == pytest.approx(d[2])
    assert r.build_s > 0


def test_grasp_zone_criterion():
    zone = GraspZone.from_hand(HAND.polygons, margin=0.01)
    tips_x = max(p[:, 0].max() for p in HAND.polygons)
    assert zone.contains(np.array([0.03, 0.0]))
    assert not zone.contains(np.array([-0.01, 0.0]))  # behind the palm face
    assert not zone.contains(np.array([tips_x - 0.005, 0.0]))  # not past the fingertip line by the margin
    assert not zone.contains(np.array([0.03, 0.2]))  # outside the fingers
    open_hand = hand_footprint(Preshape(0.0, 0.0), BAND)
    # a flat open hand holds nothing as big as a can
    assert not GraspZone.from_hand(open_hand.polygons).contains(np.array([0.04, 0.0]))


def test_sweep_region_carries_objects_in_front_of_the_side():
    spec = RegionSpec("soda_can", 0.0, 0.5, BAND, kind="sweep", d_max=0.2, dy=0.01, params="appendix_a",
                      chunk=0.1)
    r = build_capture_region(spec)
    # in frame h the sweep goes along +y_h: a can 10 cm to the left, level with the fingers, is carried
    d = r.min_push_distance(np.array([[0.04, 0.25, 0.0], [0.04, -0.25, 0.0], [0.5, 0.25, 0.0]]))
    assert np.isfinite(d[0]) and 0.05 < d[0] < 0.2
    assert np.isinf(d[1]) and np.isinf(d[2])


def test_exact_contact_of_round_objects_matches_the_geometry(can_regions):
    """Round objects: per-pose first contact and zone reach, exactly (no grid-cell rounding);
    the distance query then uses the exact free gap (it can only shrink the cell's worst case)."""
    region = can_regions[0]
    can = object_type("soda_can")
    y = np.linspace(-0.2, 0.2, 4001)
    X = np.column_stack([np.full_like(y, 0.2), y, np.zeros_like(y)])
    xc, xz = region.exact_contact(X)
    ref = x_contact(HAND.polygons, object_convex_parts(can), y, 0.0)
    np.testing.assert_array_equal(np.isfinite(xc), np.isfinite(ref))
    np.testing.assert_allclose(xc[np.isfinite(ref)], ref[np.isfinite(ref)], atol=1e-12)
    zone = GraspZone.from_hand(HAND.polygons, region.spec.margin)
    inside = np.isfinite(xz)
    # just behind the reach the centre of mass is in the zone, just beyond it it is not
    assert zone.contains(np.column_stack([xz[inside] - 1e-6, y[inside]])).all()
    assert not zone.contains(np.column_stack([xz[inside] + 1e-6, y[inside]])).any()
    # the push distance: the exact free gap plus the cell's worst s_star and the margins
    from drake_push.capture.region import PUSH_MARGIN

    ss = region.s_star[:, 0]
    k = int(np.flatnonzero((ss[:-1] > 0) & np.isfinite(ss[:-1]) & (ss[1:] > 0) & np.isfinite(ss[1:]))[0])
    pose = np.array([[0.25, region.y[k] + 0.3 * region.spec.dy, 0.0]])
    s_cell = max(region.s_star[k, 0], region.s_star[k + 1, 0])
    gap = pose[0, 0] - region.exact_contact(pose)[0][0]
    assert 0 < s_cell < np.inf
    assert region.min_push_distance(pose)[0] == pytest.approx(gap + s_cell - START_GAP + PUSH_MARGIN)


def test_exact_contact_is_none_for_boxes():
    spec = RegionSpec("poptart_box", 0.0, 0.5, BAND, d_max=0.05, dy=0.02, dtheta=math.radians(30), chunk=0.05,
                      params=(("uniform", 0.3),))
    assert build_capture_region(spec).exact_contact(np.zeros((1, 3))) is None
