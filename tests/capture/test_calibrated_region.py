"""Calibrated objects in the capture regions and trajectory databases: their parameter cases,
conservative over the calibrated intervals (checked by direct simulation inside them), and
cache keys that change with the calibration's values."""

import dataclasses as dc
import math

import numpy as np
import pytest

from drake_push.capture import cache
from drake_push.capture.geometry import START_GAP, object_convex_parts, x_contact
from drake_push.capture.grasp import GraspZone
from drake_push.capture.region import (
    RegionSpec,
    _grasp_criterion,
    _hand,
    build_capture_region,
    cache_key,
    capture_region,
    grasp_region_spec,
    region_area,
    simulate_captures,
)
from drake_push.capture.trajectory_db import TrajectorySpec, build_trajectory_db, hand_polygons
from drake_push.capture.trajectory_db import cache_key as db_key
from drake_push.core.calibrated import CalibratedParameters
from drake_push.core.objects import object_type
from drake_push.core.robot_facts import Preshape
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path

BAND = (-0.06, 0.06)
#: A soda can (radius 33 mm) calibrated 2 mm off its axis, c and mu_c each within a small interval.
CAL = CalibratedParameters(centre=(0.002, 0.0), c=0.02, mu_c=0.4, centre_x=(0.0015, 0.0025),
                           centre_y=(-0.0005, 0.0005), c_range=(0.019, 0.021), mu_range=(0.38, 0.42))
SPEC = RegionSpec("soda_can", 0.0, 0.5, BAND, d_max=0.2, dy=0.01, chunk=0.1, calibration=CAL)


@pytest.fixture(scope="module")
def region():
    return build_capture_region(SPEC)


def test_cases_are_the_calibrated_corners(region):
    assert len(region.params) == 32 and {p for p, _ in region.params} == {"calibrated"}
    assert set(np.round(region.case_c, 9)) == {0.019, 0.021}
    assert {m for _, m in region.params} == {0.38, 0.42}
    r = np.hypot(*region.case_centre.T)
    np.testing.assert_allclose(r, math.hypot(0.0025, 0.0005))
    model = region.case_model(3)
    assert set(model) == {"mu_c", "pressure", "c", "centre"}
    assert region_area(region, 0.1) > 0


def test_region_is_conservative_inside_the_intervals(region):
    """Poses the region captures with a push of D are captured, in direct simulation, for
    parameters drawn inside the calibrated intervals (not only at their corners)."""
    can = object_type("soda_can")
    hand = _hand(SPEC)
    D = 0.15
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(0.05, 0.2, 400), rng.uniform(-0.12, 0.12, 400), np.zeros(400)])
    X = X[region.min_push_distance(X) <= D][:40]
    assert len(X) >= 20
    parts = object_convex_parts(can)
    xc = np.array([x_contact(hand, parts, [y], 0.0)[0] for y in X[:, 1]])
    X0 = np.column_stack([xc + START_GAP, X[:, 1:]])
    free = X[:, 0] - X0[:, 0]
    zone = GraspZone.from_hand(hand, SPEC.margin)
    for _ in range(3):
        angle = rng.uniform(0, 2 * np.pi)  # a round object: its offset may point anywhere
        radius = rng.uniform(0, math.hypot(0.0025, 0.0005))
        centre = radius * np.array([math.cos(angle), math.sin(angle)])
        c = np.full(len(X0), rng.uniform(*CAL.c_range))
        mu = np.full(len(X0), rng.uniform(*CAL.mu_range))
        s_star, _, _ = simulate_captures(can.footprint(), Pusher(polygons=hand), X0, mu, "uniform",
                                         _grasp_criterion(zone, can), dc.replace(SPEC, d_max=D), 0.033,
                                         True, c=c, centre=centre)
        assert np.all(s_star <= D - free + 1e-9), (centre, c[0], mu[0])


def test_cache_key_holds_the_calibration_values(tmp_path, monkeypatch):
    can = object_type("soda_can")
    hand = _hand(SPEC)
    plain = dc.replace(SPEC, calibration=None)
    assert "calibration" not in cache_key(plain, can, hand)["spec"]  # uncalibrated keys as before
    other = dc.replace(SPEC, calibration=dc.replace(CAL, mu_range=(0.38, 0.43)))
    hashes = {cache.key_hash(cache_key(s, can, hand)) for s in (plain, SPEC, other)}
    assert len(hashes) == 3
    assert cache.key_hash(cache_key(dc.replace(SPEC, calibration=dc.replace(CAL)), can, hand)) in hashes
    # a new calibration rebuilds; the same one is read back
    monkeypatch.setenv("DRAKE_PUSH_CACHE", str(tmp_path))
    point = CalibratedParameters((0.0, 0.0), 0.02, 0.4, (0.0, 0.0), (0.0, 0.0), (0.02, 0.02), (0.4, 0.4))
    small = dc.replace(SPEC, d_max=0.05, dy=0.02, chunk=0.05, calibration=point)
    assert capture_region(small).cache_state == "miss"
    assert capture_region(small).cache_state == "hit"
    moved = dc.replace(small, calibration=dc.replace(point, mu_c=0.5, mu_range=(0.5, 0.5)))
    assert capture_region(moved).cache_state == "miss"
    assert capture_region(small).cache_state == "hit"


def test_planners_take_the_object_types_calibration(tmp_path):
    import yaml

    from tests.core.test_calibrated import calibration_doc

    path = tmp_path / "can.yaml"
    path.write_text(yaml.safe_dump(calibration_doc("soda_can", offset=(1.0, 0.0), c_mm=20.0)))
    can = object_type("soda_can").with_calibration(path)
    spec = grasp_region_spec(can, Preshape(0.0, 0.5))
    assert spec.calibration == can.calibrated() and spec.calibration.mu_c == 0.35
    assert grasp_region_spec("soda_can", Preshape(0.0, 0.5)).calibration is None


def test_trajectory_db_variants_are_the_calibrated_spread():
    spec = TrajectorySpec("soda_can", length=0.05, dy=0.02, chunk=0.05, calibration=CAL)
    db = build_trajectory_db(spec)
    assert len(db.pressures) == 2 and db.poses.shape[0] == 2
    can = object_type("soda_can")
    i = int(np.flatnonzero(db.row[:, 0] >= 0)[len(db.y) // 4])
    X0 = np.array([[db.x_contact[i, 0] + START_GAP, db.y[i], 0.0]])
    path = straight_path(np.zeros(3), 0.05, spec.step)
    for p, c in enumerate((CAL.c_range[1], CAL.c_range[0])):
        # a round object's table has one theta: the centre of friction stays on the axis
        direct = simulate_push(can.footprint(), Pusher(polygons=tuple(hand_polygons(spec))), path, X0,
                               mu_c=CAL.mu_range[1], c=c, centre=np.zeros(2), max_step=spec.step)
        np.testing.assert_allclose(db.poses[p, db.row[i, 0], -1], direct.final_poses[0], atol=1e-4)
    # an outline without symmetry keeps the calibrated centre
    general = TrajectorySpec("dumbbell", calibration=dc.replace(CAL, centre=(0.11, 0.004)))
    assert general.variants()[0][1]["centre"] == pytest.approx([0.11, 0.004])
    keys = {cache.key_hash(db_key(s, can, hand_polygons(s)))
            for s in (spec, dc.replace(spec, calibration=None),
                      dc.replace(spec, calibration=dc.replace(CAL, c=0.0201)))}
    assert len(keys) == 3
