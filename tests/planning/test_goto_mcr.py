"""Minimum-constraint-removal GoTo: the search over object sets, and paths through the fewest objects."""

import itertools

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.planning.goto import GoToPlanner
from drake_push.planning.goto_mcr import MinConstraintGoTo, _min_cover_search
from drake_push.scenario.resolve import load_world

HOME = np.array(WAM_HOME)
AT_CAN = np.array([0.136, 1.28, 0.411, 1.792, 0.24, -1.569, 1.163])  # table_push: the hand at the can
#: clutter_shelf: the hand at the juice bottle at the back of the shelf, behind the can and pop-tarts.
AT_SHELF_TARGET = np.array([-0.09, 1.512, 0.617, 0.547, -0.111, -0.435, 1.051])


def _collided(mcr, path):
    mask = 0
    for a, b in itertools.pairwise(path):
        mask |= mcr.edge_label(a, b)
    return set(mcr.names_of(mask))


def test_search_prefers_fewer_objects_to_a_shorter_path():
    # 0 = start, 1 = goal; 0-2-1 short through objects a and b; 0-3-4-1 long through a only
    Q = np.array([[0, 0], [4, 0], [2, 0.1], [0, 3], [4, 3]], float)
    labels = [0, 0, 0b01, 0b01, 0]
    edge_labels = {(0, 2): 0b11, (1, 2): 0b11, (0, 3): 0b01, (3, 4): 0b01, (1, 4): 0}
    adjacency = {i: [] for i in range(len(Q))}
    for a, b in edge_labels:
        length = float(np.linalg.norm(Q[a] - Q[b]))
        adjacency[a].append((b, length))
        adjacency[b].append((a, length))

    def search():
        both = {**edge_labels, **{(b, a): v for (a, b), v in edge_labels.items()}}
        return _min_cover_search(adjacency, labels, both)

    assert search() == ([0, 3, 4, 1], 0b01)
    edge_labels[(3, 4)] = None  # blocked: only the path through both is left
    assert search() == ([0, 2, 1], 0b11)
    edge_labels[(0, 2)] = None
    assert search() == (None, 0)
    edge_labels.update({(0, 2): 0b11, (3, 4): 0b01})  # equal covers: the shorter wins
    labels[2] = 0
    edge_labels.update({(0, 2): 0b01, (1, 2): 0b01})
    assert search() == ([0, 2, 1], 0b01)


@pytest.fixture(scope="module")
def table():
    goto = GoToPlanner(load_world(DIAGRAMS_DIR / "table_push.yaml"))
    return goto, MinConstraintGoTo(goto)


def test_goal_at_an_object_goes_through_that_object_only(table):
    goto, mcr = table
    assert mcr.names_of(mcr.label(AT_CAN)) == ["can"]
    result = mcr.plan(HOME, AT_CAN, seed=0)
    assert result.success, result.reason
    assert result.planner == "goto_mcr" and result.through_movable
    assert result.collided == ["can"]
    assert _collided(mcr, result.path) == {"can"}
    assert "can" in result.penetrated
    np.testing.assert_array_equal(result.path[[0, -1]], [HOME, AT_CAN])
    assert goto.path_free(result.path, ignored=goto.world.objects)  # the immovable world is respected


def test_a_free_path_when_there_is_one(table):
    goto, mcr = table
    q = np.array([0.7, 1.711, -1.228, 2.258, 0.324, -1.6, 2.971])
    result = mcr.plan(HOME, q, seed=0, compute_volume=False)
    assert result.success and not result.through_movable and result.collided == []
    assert goto.path_free(result.path)


def test_avoid_and_bad_input(table):
    _, mcr = table
    result = mcr.plan(HOME, AT_CAN, seed=0, avoid=["can"], samples=30)
    assert not result.success and "collides with the immovable world" in result.reason
    with pytest.raises(InputError):
        mcr.plan(HOME, AT_CAN, avoid=["nothing"])
    with pytest.raises(InputError):
        mcr.plan(HOME[:3], AT_CAN)


def test_never_more_objects_than_go_through_anything_in_the_shelf():
    goto = GoToPlanner(load_world(DIAGRAMS_DIR / "clutter_shelf.yaml"))
    mcr = MinConstraintGoTo(goto)
    for seed in (1,):
        anything = goto.plan(HOME, AT_SHELF_TARGET, seed=seed, penetrate="always", compute_volume=False)
        fewest = mcr.plan(HOME, AT_SHELF_TARGET, seed=seed, compute_volume=False)
        assert anything.success and fewest.success, (anything.reason, fewest.reason)
        assert "target" in fewest.collided
        assert _collided(mcr, fewest.path) == set(fewest.collided)
        assert len(fewest.collided) <= len(_collided(mcr, anything.path))
