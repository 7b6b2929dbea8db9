"""planning.feedback: the push-grasp's stop / replan decisions on its capture region, and the
capture fraction P of the push-grasp planner."""

import math

import numpy as np
import pytest

from drake_push.capture.region import PUSH_HEIGHT, capture_region, grasp_region_spec
from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.objects import object_type
from drake_push.core.robot_facts import Preshape
from drake_push.planning import feedback
from drake_push.planning.feedback import FeedbackPush, captured_fraction, moved_beyond


@pytest.fixture(scope="module")
def region():
    return capture_region(grasp_region_spec(object_type("soda_can"), Preshape(0.0, 0.5), PUSH_HEIGHT, 1.0))


X_WH0 = np.array([0.5, 0.1, math.radians(30)])


def _ahead(x: float, y: float = 0.0, n: int = 20, spread: float = 0.0, seed: int = 0) -> np.ndarray:
    """n world poses around (x, y) in the hand's start frame."""
    rng = np.random.default_rng(seed)
    X_hO = np.column_stack([x + spread * rng.normal(size=n), y + spread * rng.normal(size=n), np.zeros(n)])
    return se2.compose(X_WH0, X_hO)


def test_a_captured_belief_shortens_the_push_and_stops_at_its_end(region):
    push = FeedbackPush(region, X_WH0, 0.4)
    particles = _ahead(0.2, spread=0.003)
    d = push.needed(0.0, particles)
    assert np.all(np.isfinite(d))
    check, push = push.check(0.0, particles)
    assert check.action == feedback.PUSH and check.captured == pytest.approx(1.0)
    # The end moves in to the push the farthest particle needs (Fig. 6.1's d' < d).
    assert check.end == pytest.approx(d.max()) and check.end < 0.4
    # A later, wider belief does not push the end out again.
    wide = np.vstack([particles, _ahead(0.35, n=1)])
    later, push2 = push.check(0.05, wide)
    assert later.end <= check.end + 1e-12
    # At the end, the push stops.
    stop, _ = push2.check(check.end, particles)
    assert stop.action == feedback.STOP


def test_a_belief_beside_the_hand_makes_it_replan(region):
    push = FeedbackPush(region, X_WH0, 0.3, replan_fraction=0.5)
    check, _ = push.check(0.05, _ahead(0.2, y=0.3))
    assert check.action == feedback.REPLAN and check.captured == 0.0 and math.isnan(check.needed)
    # weights count: 30% of the weight captured is below the replan fraction
    particles = np.vstack([_ahead(0.2, n=3), _ahead(0.2, y=0.3, n=7)])
    weights = np.full(10, 0.1)
    check, _ = push.check(0.0, particles, weights)
    assert check.captured == pytest.approx(0.3) and check.action == feedback.REPLAN
    assert captured_fraction(region, X_WH0, 0.3, particles, weights) == pytest.approx(0.3)
    # with most of the weight captured it goes on, its end unchanged (not every sample is captured)
    check, _ = push.check(0.0, particles, np.array([0.3] * 3 + [0.1 / 7] * 7))
    assert check.action == feedback.PUSH and check.end == pytest.approx(0.3)


def test_fractions_are_checked(region):
    with pytest.raises(InputError, match="replan_fraction"):
        FeedbackPush(region, X_WH0, 0.3, stop_fraction=0.5, replan_fraction=0.6)


def test_push_distance_of_a_fraction_is_its_quantile_not_the_longest_capturable():
    from drake_push.planning.push_grasp import push_distance

    d = np.array([[0.1, 0.4, np.inf, 0.2], [0.3, 0.1, 0.2, 0.05]])
    D, inside = push_distance(d, 1.0)  # Algorithm 1: every sample, the longest push
    np.testing.assert_allclose(D, [np.inf, 0.3])
    np.testing.assert_array_equal(inside, np.isfinite(d))
    D, inside = push_distance(d, 0.5)  # 2 of 4: the second shortest
    np.testing.assert_allclose(D, [0.2, 0.1])
    np.testing.assert_array_equal(inside, [[True, False, False, True], [False, True, False, True]])
    D, _ = push_distance(d, 0.75)
    np.testing.assert_allclose(D, [0.4, 0.2])
    D, _ = push_distance(np.array([[np.inf, np.inf, 0.1]]), 0.5)  # 1 of 3 captured: not 2
    assert not np.isfinite(D[0])


def test_tolerance_keeps_a_push_whose_particles_need_a_little_more(region):
    """Particles a few mm farther than the plan assumed need a few mm more push than is left:
    without tolerance the push is abandoned at its end; with the regions' margin it stops there."""
    from drake_push.capture.region import PUSH_MARGIN

    exact = FeedbackPush(region, X_WH0, 0.0).needed(0.0, _ahead(0.2, n=1))[0]
    particles = _ahead(0.203, n=10, spread=0.001)
    strict = FeedbackPush(region, X_WH0, float(exact))
    check, _ = strict.check(float(exact), particles)
    assert check.action == feedback.REPLAN and check.captured < 0.5
    tolerant = FeedbackPush(region, X_WH0, float(exact), tolerance=PUSH_MARGIN)
    check, _ = tolerant.check(0.0, particles)
    assert check.action == feedback.PUSH and check.captured == pytest.approx(1.0)
    assert check.end == pytest.approx(exact)  # never beyond the planned end
    check, _ = tolerant.check(float(exact), particles)
    assert check.action == feedback.STOP


def test_moved_beyond():
    X = np.array([0.7, 0.0, 0.1])
    assert not moved_beyond(X, X + np.array([0.005, 0.005, 0.05]), 0.01, 0.1)
    assert moved_beyond(X, X + np.array([0.02, 0.0, 0.0]), 0.01, 0.1)
    assert moved_beyond(X, X + np.array([0.0, 0.0, 0.2]), 0.01, 0.1)
    assert not moved_beyond(np.array([0, 0, math.pi - 0.01]), np.array([0, 0, -math.pi + 0.01]), 0.01, 0.1)


def test_capture_fraction_accepts_a_push_for_part_of_the_samples():
    from drake_push.bench.push_grasp import scene_dict
    from drake_push.planning.grasp_scene import make_scene
    from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp
    from drake_push.scenario.resolve import build_world
    from drake_push.scenario.schema import dumps_scenario, loads_scenario

    world = build_world(loads_scenario(dumps_scenario(scene_dict("none", 0))))
    planner = GraspPlanner(world, "target", with_arm=False, proximals=(0.5,))
    pose = world.object("target").pose
    # 12 samples at the pose, 4 at 0.3 m along x, 4 along y: no straight push captures them all
    goal = np.vstack([np.repeat(pose[None], 12, axis=0), np.repeat(pose[None] + [0.3, 0.0, 0.0], 4, axis=0),
                      np.repeat(pose[None] + [0.0, 0.3, 0.0], 4, axis=0)])
    scene = make_scene(world, "target", goal_samples=goal)
    strict = plan_push_grasp(planner, scene)
    assert not strict.success and "outside the capture region" in strict.reason
    relaxed = plan_push_grasp(planner, scene, capture_fraction=0.6)
    assert relaxed.success, relaxed.reason
    d = planner.regions[relaxed.preshape].min_push_distance(se2.relative(relaxed.X_Wh_start, goal))
    # the push is the shortest that captures 0.6 of the 20 samples (those at the pose), not the
    # longest any capturable sample needs
    assert np.sum(d <= relaxed.push_distance + 1e-9) >= 12
    assert relaxed.push_distance == pytest.approx(np.sort(d)[11])
    with pytest.raises(InputError, match="capture fraction"):
        plan_push_grasp(planner, scene, capture_fraction=0.0)
    # 12 samples at the pose and 8 farther along the preferred (radial) direction. 8 cm farther:
    # the longest push, every sample captured, is free, and P = 0.6 takes it as Algorithm 1 does.
    # 35 cm farther: that push ends beyond the arm's reach (P = 1 finds no plan), and P = 0.6
    # plans the shorter push the near ones need, leaving the far ones to the feedback.
    u = pose[:2] / np.linalg.norm(pose[:2])
    line = GraspPlanner(world, "target", with_arm=False, proximals=(0.5,), offsets=(0.0,))
    radial = np.array([math.atan2(u[1], u[0])])  # the one line through both clusters
    for far, reach in ((0.08, True), (0.35, False)):
        goal = np.vstack([np.repeat(pose[None], 12, axis=0),
                          np.repeat(pose[None] + [*(far * u), 0.0], 8, axis=0)])
        scene = make_scene(world, "target", goal_samples=goal)
        strict = plan_push_grasp(line, scene, directions=radial)
        relaxed = plan_push_grasp(line, scene, directions=radial, capture_fraction=0.6)
        assert relaxed.success and strict.success == reach, (strict.reason, relaxed.reason)
        d = line.regions[relaxed.preshape].min_push_distance(se2.relative(relaxed.X_Wh_start, goal))
        assert np.all(np.isfinite(d))
        if reach:
            assert relaxed.push_distance == pytest.approx(strict.push_distance)
            assert np.all(d <= relaxed.push_distance + 1e-9)
        else:
            assert "reach" in strict.reason
            assert relaxed.push_distance == pytest.approx(np.sort(d)[11])
            assert np.sum(d <= relaxed.push_distance + 1e-9) == 12


def test_relaxed_planning_takes_the_largest_fraction_that_finds_a_plan():
    """plan_relaxed: the conservative plan where there is one (identical to Algorithm 1's), else
    the first of the relaxed fractions that plans; the floor itself is always tried."""
    from drake_push.bench.push_grasp import scene_dict
    from drake_push.planning.grasp_scene import make_scene
    from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp, plan_relaxed, relaxed_fractions
    from drake_push.scenario.resolve import build_world
    from drake_push.scenario.schema import dumps_scenario, loads_scenario

    assert relaxed_fractions(1.0) == (1.0,)
    assert relaxed_fractions(0.6) == (1.0, 0.85, 0.7, 0.6)
    assert relaxed_fractions(0.3) == (1.0, 0.85, 0.7, 0.5, 0.3)
    with pytest.raises(InputError, match="capture fraction"):
        relaxed_fractions(0.0)
    world = build_world(loads_scenario(dumps_scenario(scene_dict("none", 0))))
    planner = GraspPlanner(world, "target", with_arm=False, proximals=(0.5,))
    pose = world.object("target").pose
    near = make_scene(world, "target", goal_samples=np.repeat(pose[None], 5, axis=0))
    strict, relaxed = plan_push_grasp(planner, near), plan_relaxed(planner, near, capture_fraction=0.3)
    assert strict.success and relaxed.success and relaxed.capture_fraction == 1.0
    assert relaxed.push_distance == strict.push_distance and relaxed.direction == strict.direction
    # 12 of 20 samples at the pose and 4 + 4 at 0.3 m along x and y: no push captures them all
    # nor 0.85 of them; one captures 0.7 (the near ones and one far cluster)
    goal = np.vstack([np.repeat(pose[None], 12, axis=0), np.repeat(pose[None] + [0.3, 0.0, 0.0], 4, axis=0),
                      np.repeat(pose[None] + [0.0, 0.3, 0.0], 4, axis=0)])
    scene = make_scene(world, "target", goal_samples=goal)
    relaxed = plan_relaxed(planner, scene, capture_fraction=0.6)
    assert relaxed.success and relaxed.capture_fraction == 0.7
    for fraction in relaxed_fractions(0.6):
        plan = plan_push_grasp(planner, scene, capture_fraction=fraction)
        if fraction > relaxed.capture_fraction:
            assert not plan.success
        elif fraction == relaxed.capture_fraction:
            assert plan.success and plan.push_distance == relaxed.push_distance
    assert not plan_relaxed(planner, scene, capture_fraction=1.0).success
