"""Connected-components search over many independent components (issue 16): the merge is a heap
of per-component blocks (about n log n), and it gives the order of the former quadratic merge."""

import time

import numpy as np
import pytest

from drake_push.planning.search.components import TIE_RTOL, _topological, components_plan, merge_by_utility
from drake_push.planning.search.problem import SearchProblem, complete_order, expected_time


def _quadratic_merge(sequences):
    """The former merge: every step scans every sequence for its best prefix."""
    heads = [0] * len(sequences)
    total = sum(len(s[0]) for s in sequences)
    order = []
    while len(order) < total:
        best_c, best_len, best_u = -1, 0, -np.inf
        for c, (objs, gains, times) in enumerate(sequences):
            h = heads[c]
            if h == len(objs):
                continue
            utility = np.cumsum(gains[h:]) / np.cumsum(times[h:])
            u_max = utility.max()
            length = int(np.flatnonzero(utility >= u_max - TIE_RTOL * abs(u_max))[-1]) + 1
            if u_max > best_u + TIE_RTOL * abs(best_u) or best_c < 0:
                best_c, best_len, best_u = c, length, u_max
        objs = sequences[best_c][0]
        order.extend(int(o) for o in objs[heads[best_c]:heads[best_c] + best_len])
        heads[best_c] += best_len
    return order


@pytest.mark.parametrize("seed", range(20))
def test_heap_merge_matches_the_quadratic_merge(seed):
    rng = np.random.default_rng(seed)
    sequences, start = [], 0
    for _ in range(rng.integers(1, 12)):
        n = int(rng.integers(1, 7))
        # Small integers make exact ties (equal utilities across and within sequences) common.
        gains = rng.integers(0, 4, n).astype(float)
        times = rng.integers(1, 4, n).astype(float)
        sequences.append((np.arange(start, start + n), gains, times))
        start += n
    assert merge_by_utility(sequences) == _quadratic_merge(sequences)


def _independent(n: int, seed: int = 0) -> SearchProblem:
    rng = np.random.default_rng(seed)
    t, v = rng.uniform(1, 10, n), rng.uniform(0.1, 5, n)
    return SearchProblem.build({f"o{i}": (float(t[i]), []) for i in range(n)},
                               [([f"o{i}"], float(v[i])) for i in range(n)])


def test_many_independent_objects_in_near_linear_time():
    # The former merge took ~5 s at n = 1000 and grew as n^2 (22 s at 2000); now ~0.1 s per 1000.
    p = _independent(3000)
    start = time.perf_counter()
    result = components_plan(p)
    elapsed = time.perf_counter() - start
    assert result.component_sizes == [1] * 3000
    ratio = p.volumes / p.times  # one volume per object, in object order
    smith = np.argsort(-ratio, kind="stable")  # optimal for independent objects (Smith's rule)
    assert np.isclose(expected_time(p, result.order), expected_time(p, smith), rtol=1e-12)
    assert elapsed < 10.0, elapsed


def test_subproblem_with_known_rows_equals_the_searched_one():
    p = SearchProblem.build({"a": (1.0, []), "b": (2.0, ["a"]), "c": (1.5, []), "d": (1.0, ["c"])},
                            [(["a", "b"], 1.0), (["c"], 2.0), (["d"], 0.5), (["b"], 0.25)])
    comp = [0, 1]
    rows = np.flatnonzero(p.occluders[:, comp].any(axis=1))
    a, b = p.subproblem(comp), p.subproblem(comp, rows)
    assert a.names == b.names and a.blocked_by == b.blocked_by
    np.testing.assert_array_equal(a.occluders, b.occluders)
    np.testing.assert_array_equal(a.volumes, b.volumes)


@pytest.mark.parametrize("seed", range(10))
def test_topological_order_matches_complete_order(seed):
    rng = np.random.default_rng(seed)
    n = 12
    objects = {}
    for i in range(n):
        blockers = [f"o{j}" for j in range(i) if rng.random() < 0.25]  # acyclic: only earlier ones
        objects[f"o{i}"] = (1.0, blockers)
    names = [f"o{i}" for i in rng.permutation(n)]  # indices in a shuffled order
    p = SearchProblem.build({k: objects[k] for k in names}, [([names[0]], 1.0)])
    comp = list(range(n))
    expected = complete_order(p, [])
    assert _topological(p, comp) == expected
