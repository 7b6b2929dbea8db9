"""Trajectory database: linearity (shorter pushes and later first contact read from the long push,
checked against direct simulation), lookups, grasp distances, the cache."""

import math

import numpy as np
import pytest

from drake_push.capture.geometry import START_GAP
from drake_push.capture.trajectory_db import (
    TrajectorySpec,
    build_trajectory_db,
    hand_polygons,
    trajectory_db,
)
from drake_push.core.errors import InputError
from drake_push.core.objects import object_type
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path

CAN = TrajectorySpec("soda_can", length=0.2, dy=0.01, chunk=0.05)
BOX = TrajectorySpec("battery_pack", length=0.15, dy=0.02, dtheta=math.radians(30), chunk=0.05,
                     pressures=("rim",))


@pytest.fixture(scope="module")
def can_db():
    return build_trajectory_db(CAN)


@pytest.fixture(scope="module")
def box_db():
    return build_trajectory_db(BOX)


def _direct(spec, X0, distance, pressure):
    """The object pushed by the hand from the origin of h, simulated directly (no database)."""
    otype = object_type(spec.object_name)
    path = straight_path(np.zeros(3), distance, spec.step)
    r = simulate_push(otype.footprint(), Pusher(polygons=tuple(hand_polygons(spec))), path,
                      np.atleast_2d(X0), mu_c=spec.mu_c, pressure=pressure, max_step=spec.step)
    return r.final_poses


@pytest.mark.parametrize("which", ["can", "box"])
def test_later_first_contact_and_shorter_push_match_direct_simulation(which, can_db, box_db):
    db, spec = (can_db, CAN) if which == "can" else (box_db, BOX)
    touched = np.argwhere(db.row >= 0)
    rng = np.random.default_rng(1)
    picks = touched[rng.choice(len(touched), size=4, replace=False)]
    for i, j in picks:
        gap = 0.03  # the object starts 3 cm further away than tabulated: later first contact
        X0 = np.array([db.x_contact[i, j] + START_GAP + gap, db.y[i], db.theta[j]])
        for distance in (0.05, 0.12):  # shorter pushes than the tabulated one
            pred, beyond = db.predict(X0, [distance])
            assert not beyond.any()
            for p, pressure in enumerate(spec.pressures):
                direct = _direct(spec, X0, distance, pressure)[0]
                err = pred[p, 0, 0] - direct
                assert np.hypot(*err[:2]) < 1.5e-3, (which, i, j, distance, pressure, err)
                assert abs(err[2]) < math.radians(2.0)


def test_untouched_and_before_contact_poses_stay_put(can_db):
    far_side = np.array([[0.2, 0.5, 0.0]])  # beside the hand: never touched
    pred, _ = can_db.predict(far_side, [0.0, 0.1, 0.2])
    np.testing.assert_allclose(pred[0, 0], np.repeat(far_side, 3, axis=0))
    i = len(can_db.y) // 2
    X0 = np.array([can_db.x_contact[i, 0] + 0.1, can_db.y[i], 0.0])
    pred, _ = can_db.predict(X0, [0.05, 0.099])  # the hand has not reached it yet
    np.testing.assert_allclose(pred[:, 0], np.broadcast_to(X0, (2, 2, 3)), atol=1e-12)


def test_push_past_the_table_is_flagged(can_db):
    i = len(can_db.y) // 2
    X0 = np.array([can_db.x_contact[i, 0] + START_GAP, can_db.y[i], 0.0])
    _, beyond = can_db.predict(X0, [CAN.length + 0.05])
    assert beyond.all()


def test_centre_push_of_a_can_is_grasped_and_grasp_distance_shifts_with_the_gap(can_db):
    i = int(np.argmin(np.abs(can_db.y)))
    X0 = np.array([can_db.x_contact[i, 0] + START_GAP, can_db.y[i], 0.0])
    d0 = can_db.grasp_distance(X0)
    assert np.isfinite(d0).all() and (d0 < CAN.length).all()
    d1 = can_db.grasp_distance(X0 + np.array([0.04, 0.0, 0.0]))
    np.testing.assert_allclose(d1, d0 + 0.04)
    # grasped at that distance: the centre of mass is in the hand's grasp zone
    from drake_push.capture.grasp import GraspZone

    zone = GraspZone.from_hand(hand_polygons(CAN))
    pred, _ = can_db.predict(X0, [float(d0.max()) + 1e-6])
    rel = pred[:, 0, 0] - [float(d0.max()) + 1e-6, 0, 0]
    assert zone.grasped(rel, np.zeros(2)).all()


def test_contact_interval_brackets_overlap(box_db):
    i, j = np.argwhere(box_db.row >= 0)[0]
    X = np.array([[0.5 * (box_db.x_back[i, j] + box_db.x_contact[i, j]), box_db.y[i], box_db.theta[j]]])
    back, front = box_db.contact_interval(X)
    assert back[0] <= X[0, 0] <= front[0]
    assert np.isinf(box_db.contact_interval(np.array([[0.0, 1.0, 0.0]]))[1]).all()


def test_box_grid_covers_the_period(box_db):
    assert box_db.period == pytest.approx(math.pi)
    assert len(box_db.theta) == 6 and box_db.poses.dtype == np.float32
    assert box_db.poses.shape[0] == 1 and box_db.poses.shape[2] == round(BOX.length / BOX.ds) + 1


def test_cache_hit_and_size(tmp_path, monkeypatch):
    monkeypatch.setenv("DRAKE_PUSH_CACHE", str(tmp_path))
    spec = TrajectorySpec("salt_shaker", length=0.05, dy=0.02, chunk=0.05, pressures=("rim",))
    first = trajectory_db(spec)
    assert first.cache_state == "miss" and first.file_bytes > 0
    second = trajectory_db(spec)
    assert second.cache_state == "hit"
    np.testing.assert_array_equal(first.poses, second.poses)
    assert len(list((tmp_path / "trajectories").glob("*.npz"))) == 1


def test_bad_parameters_are_input_errors():
    with pytest.raises(InputError):
        build_trajectory_db(TrajectorySpec("soda_can", ds=0.005, step=0.002))
    with pytest.raises(InputError):
        build_trajectory_db(TrajectorySpec("no_such_object"))
