"""Planners on the thesis' examples, on random problems (hypothesis) and against brute force."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from drake_push import DIAGRAMS_DIR
from drake_push.planning.search.astar import AStarLimits, astar
from drake_push.planning.search.bruteforce import brute_force
from drake_push.planning.search.components import merge_by_utility
from drake_push.planning.search.planners import ALGORITHMS, solve
from drake_push.planning.search.problem import SearchProblem, expected_time

from .strategies import problems

EXAMPLES = {
    "fig5_4": DIAGRAMS_DIR / "search" / "fig5_4_accessibility.json",
    "fig5_5": DIAGRAMS_DIR / "search" / "fig5_5_joint_occlusion.json",
}


def load(key: str) -> SearchProblem:
    return SearchProblem.from_dict(json.loads(EXAMPLES[key].read_text()), source=key)


@pytest.mark.parametrize("key", sorted(EXAMPLES))
def test_greedy_suboptimal_astar_and_cc_optimal_on_thesis_examples(key):
    problem = load(key)
    _, optimum = brute_force(problem)
    plans = {a: solve(problem, a) for a in ALGORITHMS}
    assert plans["greedy"].expected_time > optimum + 0.05
    assert plans["astar"].expected_time == pytest.approx(optimum, abs=1e-12)
    assert plans["cc"].expected_time == pytest.approx(optimum, abs=1e-12)


def test_fig5_4_orders():
    problem = load("fig5_4")
    assert solve(problem, "greedy").order == ("A", "B", "C")
    assert solve(problem, "astar").order == ("B", "C", "A")


def test_greedy_optimal_without_interactions():
    # no accessibility, no joint occlusion: greedy is Smith's rule, optimal (thesis 5.4)
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = 6
        objects = {f"o{i}": (float(rng.uniform(0.5, 4)), []) for i in range(n)}
        volumes = [([f"o{i}"], float(rng.uniform(0, 1))) for i in range(n)]
        problem = SearchProblem.build(objects, volumes)
        assert solve(problem, "greedy").expected_time == pytest.approx(brute_force(problem)[1])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems(max_objects=7))
def test_cc_equals_astar_and_orders_are_accessible(problem):
    plans = {a: solve(problem, a, seed=1) for a in ALGORITHMS}
    for plan in plans.values():
        assert plan.success
        assert problem.order_violation(plan.order) is None
        assert plan.expected_time == pytest.approx(expected_time(problem, plan.order))
    optimum = plans["astar"].expected_time
    assert plans["cc"].expected_time == pytest.approx(optimum, rel=1e-9, abs=1e-12)
    for name in ("random", "greedy"):
        assert plans[name].expected_time >= optimum - 1e-9


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems(max_objects=6))
def test_astar_matches_brute_force(problem):
    _, optimum = brute_force(problem)
    res = astar(problem)
    assert res.cost == pytest.approx(optimum, rel=1e-9, abs=1e-12)
    assert expected_time(problem, res.order) == pytest.approx(optimum, rel=1e-9, abs=1e-12)


def test_astar_heuristic_consistent_on_random_problem():
    # h(S) <= c(S, o) + h(S + o) along every edge, and h(goal) == 0
    from drake_push.planning.search.astar import _Evaluator

    rng = np.random.default_rng(0)
    names = [f"o{i}" for i in range(7)]
    objects = {nm: (float(rng.uniform(0.5, 3)), []) for nm in names}
    volumes = [(list(rng.choice(names, size=rng.integers(1, 4), replace=False)),
                float(rng.uniform(0, 1))) for _ in range(10)]
    problem = SearchProblem.build(objects, volumes)
    states = np.arange(2 ** problem.n, dtype=np.int64)
    p_rem, h, done = _Evaluator(problem)(states)
    assert np.all(h[done] <= 1e-12)
    for o in range(problem.n):
        s = states[(states >> o & 1) == 0]
        assert np.all(h[s] <= problem.times[o] * p_rem[s] + h[s | 1 << o] + 1e-12)


def test_scalar_and_numpy_evaluators_agree():
    from drake_push.planning.search.astar import _Evaluator, _ScalarEvaluator

    rng = np.random.default_rng(4)
    names = [f"o{i}" for i in range(8)]
    objects = {nm: (float(rng.uniform(0.5, 3)), []) for nm in names}
    volumes = [(list(rng.choice(names, size=rng.integers(1, 4), replace=False)),
                float(rng.uniform(0, 1))) for _ in range(12)]
    problem = SearchProblem.build(objects, volumes)
    states = list(range(2 ** problem.n))
    vec = _Evaluator(problem).many(states)
    scalar = _ScalarEvaluator(problem).many(states)
    np.testing.assert_allclose(np.array(vec, dtype=float), np.array(scalar, dtype=float),
                               rtol=1e-12, atol=1e-14)


def test_astar_limits_fail_cleanly():
    rng = np.random.default_rng(1)
    n = 14
    names = [f"o{i}" for i in range(n)]
    objects = {nm: (float(rng.uniform(0.5, 3)), []) for nm in names}
    volumes = [(list(rng.choice(names, size=3, replace=False)), float(rng.uniform(0, 1)))
               for _ in range(30)]
    problem = SearchProblem.build(objects, volumes)
    too_many = solve(problem, "astar", limits=AStarLimits(max_objects=10))
    assert not too_many.success and too_many.order is None and "max_objects=10" in too_many.reason
    memory = solve(problem, "astar", limits=AStarLimits(max_states=50))
    assert not memory.success and "max_states=50" in memory.reason
    slow = solve(problem, "astar", limits=AStarLimits(max_seconds=1e-9))
    assert not slow.success and "max_seconds" in slow.reason
    cc = solve(problem, "cc", limits=AStarLimits(max_objects=10))
    assert not cc.success and cc.reason.startswith("component {")
    assert solve(problem, "greedy").success  # greedy has no limits


def test_cc_splits_independent_components_and_scales():
    # 40 objects in pairs; each pair's blocker hides nothing, the other hides volume
    rng = np.random.default_rng(2)
    objects, volumes = {}, []
    for k in range(20):
        objects[f"f{k}"] = (float(rng.uniform(1, 3)), [])
        objects[f"b{k}"] = (float(rng.uniform(1, 3)), [f"f{k}"])
        volumes.append(([f"b{k}"], float(rng.uniform(0.1, 1))))
        volumes.append(([f"f{k}", f"b{k}"], float(rng.uniform(0.1, 1))))
    problem = SearchProblem.build(objects, volumes)
    cc = solve(problem, "cc")
    assert cc.success and cc.stats["component_sizes"] == [2] * 20
    assert problem.order_violation(cc.order) is None
    assert cc.planning_s < 1.0
    assert not solve(problem, "astar").success  # 40 objects: past A*'s limit
    assert cc.expected_time <= solve(problem, "greedy").expected_time + 1e-12


def test_merge_takes_max_utility_prefix_and_longest_tie():
    seqs = [
        (np.array([0, 1]), np.array([0.0, 3.0]), np.array([1.0, 1.0])),  # prefix [0,1]: 1.5
        (np.array([2]), np.array([1.0]), np.array([1.0])),  # 1.0
    ]
    assert merge_by_utility(seqs) == [0, 1, 2]
    # equal utility 1.0 for prefixes of length 1 and 2: take both
    seqs = [(np.array([0, 1]), np.array([1.0, 1.0]), np.array([1.0, 1.0])),
            (np.array([2]), np.array([0.5]), np.array([1.0]))]
    assert merge_by_utility(seqs) == [0, 1, 2]


def test_random_is_seeded_and_accessible():
    problem = load("fig5_4")
    a = solve(problem, "random", seed=7).order
    assert a == solve(problem, "random", seed=7).order
    assert problem.order_violation(a) is None
    orders = {solve(problem, "random", seed=s).order for s in range(30)}
    assert all(o.index("B") < o.index("C") for o in orders)
    assert len(orders) > 1
    assert math.isfinite(solve(problem, "random", seed=1).expected_time)
