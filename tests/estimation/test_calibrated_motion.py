"""The MPF's motion model of a calibrated object: c, mu_c and the centre of friction drawn
inside the calibrated intervals (the capture regions' corner centres), each particle pushed
about its own centre; an uncalibrated model draws and pushes as before."""

import dataclasses as dc
import math

import numpy as np
import pytest
import yaml

from drake_push.capture.region import push_models
from drake_push.core.objects import object_type
from drake_push.estimation.trial import (
    EstimationConfig,
    TrialConfig,
    build_models,
    motion_parameters,
    run_trial,
)
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.simulate import simulate_push
from tests.core.test_calibrated import calibration_doc
from tests.estimation.conftest import COARSE


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    """The Pop-Tart box calibrated (4, -3) +- 0.5 mm off its centre, c 13.6 +- 0.5 mm, mu_c 0.35 +- 0.02."""
    path = tmp_path_factory.mktemp("cal") / "poptart_box.yaml"
    path.write_text(yaml.safe_dump(calibration_doc()))
    return path


@pytest.fixture(scope="module")
def calibrated(models, calibration):
    """The session's coarse models' motion model for the calibrated box."""
    c_range, mu_range, centres = motion_parameters(object_type("poptart_box").with_calibration(calibration))
    return dc.replace(models.motion, c_range=c_range, mu_range=mu_range, centres=centres)


def test_uncalibrated_parameters_are_the_types(models):
    box = object_type("poptart_box")
    cs = [limit_surface(box.footprint(), k).c for k in box.pressure]
    assert motion_parameters(box) == ((min(cs), max(cs)), tuple(box.mu_c), None)
    assert models.motion.centres is None
    rng = np.random.default_rng(3)
    assert models.motion.draw_centres(5, rng) is None  # and no draw: the stream is unchanged
    assert rng.uniform() == np.random.default_rng(3).uniform()


def test_calibrated_draws_lie_in_the_calibrated_intervals(calibrated, calibration):
    otype = object_type("poptart_box").with_calibration(calibration)
    cal = otype.calibrated()
    assert calibrated.c_range == cal.c_range and calibrated.mu_range == cal.mu_range
    assert calibrated.mu_range != tuple(otype.mu_c)
    corners = {tuple(m[1]) for m in push_models(otype, "grid", cal)}
    assert set(calibrated.centres) == corners and len(corners) == 4
    rng = np.random.default_rng(0)
    c, mu = calibrated.draw_parameters(2000, rng)
    centre = calibrated.draw_centres(2000, rng)
    assert (cal.c_range[0] <= c).all() and (c <= cal.c_range[1]).all()
    assert (cal.mu_range[0] <= mu).all() and (mu <= cal.mu_range[1]).all()
    assert {tuple(p) for p in centre} == corners  # every corner drawn, nothing else
    # the box's centre interval, mirrored through the centroid (the box looks the same half-turned)
    g = np.asarray(otype.footprint().centroid)
    reach = np.abs([[x, y] for x in cal.centre_x for y in cal.centre_y] - g).max(axis=0)
    assert (np.abs(centre - g) <= reach + 1e-12).all()
    np.testing.assert_allclose(np.abs(centre - g), np.broadcast_to(reach, centre.shape))


def test_each_particle_is_pushed_about_its_own_centre(models, calibrated):
    """predict == the simulator run with each particle's drawn c, mu_c and centre, and differs
    from the uncalibrated model's prediction of the same particles."""
    X = np.column_stack([np.full(40, 0.05), np.linspace(-0.02, 0.02, 40), np.linspace(-0.3, 0.3, 40)])
    X_WH0, X_WH1 = np.zeros(3), np.array([0.06, 0.0, 0.0])
    X[:, 0] = 0.03  # touching the palm's front or just ahead of it: pushed for most of the 6 cm
    got = calibrated.predict(X, X_WH0, X_WH1, np.random.default_rng(1))
    rng = np.random.default_rng(1)
    c, mu = calibrated.draw_parameters(len(X), rng)
    centre = calibrated.draw_centres(len(X), rng)
    path = np.vstack([X_WH0, X_WH1])
    for i in range(len(X)):
        want = simulate_push(calibrated.footprint, calibrated.pusher, path, X[i], mu_c=mu[i], c=c[i],
                             centre=centre[i], max_step=calibrated.max_step,
                             max_sweeps=calibrated.max_sweeps).final_poses[0]
        want[2] = math.remainder(want[2], 2 * math.pi)
        np.testing.assert_allclose(got[i], want, atol=1e-9)
    moved = np.hypot(*(got[:, :2] - X[:, :2]).T) > 0.01
    assert moved.sum() > 20
    plain = models.motion.predict(X, X_WH0, X_WH1, np.random.default_rng(1))
    assert np.abs(plain - got)[moved].max() > 1e-3


def test_a_calibrated_config_builds_a_calibrated_filter(calibration):
    config = EstimationConfig(patches=3, **COARSE, calibration=str(calibration))
    models = build_models(config)
    cal = object_type("poptart_box").with_calibration(calibration).calibrated()
    assert models.motion.mu_range == cal.mu_range and len(models.motion.centres) == 4
    r = run_trial(models, TrialConfig(n_particles=60, distance=0.02), seed=0, filters=("mpf",))
    assert np.isfinite(r.error["mpf"]).all() and np.hypot(*(r.truth[-1, :2] - r.truth[0, :2])) > 0.005
