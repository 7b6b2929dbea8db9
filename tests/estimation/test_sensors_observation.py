"""Sensor layout on the hand footprint and the contact observation model."""

import numpy as np
import pytest
import shapely

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.estimation.observation import SensorNoise
from drake_push.estimation.sensors import REGIONS, make_sensor_layout, region_of
from drake_push.estimation.trial import touching_pose
from drake_push.plant.hand import hand_footprint


def test_layout_tiles_each_region():
    footprint = hand_footprint(PUSH_PRESHAPE)
    layout = make_sensor_layout(footprint, 5)
    assert layout.regions == REGIONS
    assert layout.size == 5 * len(REGIONS)
    for r, region in enumerate(layout.regions):
        members = [shapely.Polygon(p) for p, n in zip(footprint.polygons, footprint.names, strict=True)
                   if (region_of(n) or ("palm" if "knuckle" in n else None)) == region]
        pieces = [shapely.Polygon(p) for p, s in zip(layout.pieces, layout.piece_patch, strict=True)
                  if s // 5 == r]
        # The pieces cover the region's link polygons exactly, without overlaps between patches.
        assert shapely.union_all(pieces).symmetric_difference(shapely.union_all(members)).area < 1e-9
        assert sum(p.area for p in pieces) == pytest.approx(sum(m.area for m in members), rel=1e-6)


def test_patch_of_point_agrees_with_the_pieces():
    layout = make_sensor_layout(hand_footprint(PUSH_PRESHAPE), 4)
    for piece, patch in zip(layout.pieces, layout.piece_patch, strict=True):
        centre = np.asarray(shapely.Polygon(piece).centroid.coords)[0]
        region = layout.regions[patch // 4]
        assert layout.patch_of_point(region, centre) == patch


def test_layout_rejects_bad_resolution():
    with pytest.raises(InputError):
        make_sensor_layout(hand_footprint(PUSH_PRESHAPE), 0)


def test_object_touching_the_palm_reads_the_palm_patches_under_it(models):
    obs = models.observation
    X = touching_pose(models, 0.0, 0.0, 0.2 * obs.contact_distance)
    c = obs.contacts(X[None])[0]
    names = [n for n, v in zip(models.layout.names, c, strict=True) if v]
    assert names and all(n.startswith("palm/") for n in names)
    assert "palm/1" in names  # the middle of three patches: the object is centred
    # Moved away by twice the contact distance: nothing reads.
    X_far = X + np.array([2 * obs.contact_distance, 0, 0])
    assert not obs.contacts(X_far[None]).any()


def test_likelihood_prefers_the_matching_reading_and_rejects_penetration(models):
    obs = models.observation
    X = touching_pose(models, 0.01, 0.1, 0.0)
    z = obs.contacts(X[None])[0]
    wrong = z.copy()
    wrong[-1] = ~wrong[-1]
    X_pen = X - np.array([0.005, 0.0, 0.0])
    ll = obs.log_likelihood(z, np.vstack([X, X_pen]))
    assert np.isfinite(ll[0]) and ll[1] == -np.inf
    assert obs.log_likelihood(wrong, X[None])[0] < ll[0] - 3.0


def test_simulated_readings_flip_at_the_given_rates(models):
    obs = models.observation
    X = touching_pose(models, 0.0, 0.0, 0.0)
    truth = obs.contacts(X[None])[0]
    rng = np.random.default_rng(0)
    noise = SensorNoise(0.1, 0.3)
    reads = np.array([obs.read(X, rng, noise) for _ in range(3000)])
    assert reads[:, truth].mean() == pytest.approx(0.7, abs=0.03)
    assert reads[:, ~truth].mean() == pytest.approx(0.1, abs=0.01)
    with pytest.raises(InputError):
        SensorNoise(0.6, 0.0)
