"""Pose distributions over SE(2): seeded sampling, moments, truncation, mixtures, the thesis levels."""

import numpy as np
import pytest

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.uncertainty import (
    SIGMA_LEVELS,
    Gaussian,
    Mixture,
    UniformBox,
    object_samples,
    sigma_level,
)


def test_thesis_levels():
    assert [(lv.sigma_xy, lv.sigma_theta, lv.samples) for lv in SIGMA_LEVELS.values()] == [
        (0.0, 0.0, 1), (0.005, 0.034, 30), (0.02, 0.175, 50), (0.06, 0.785, 50)]
    with pytest.raises(InputError):
        sigma_level(5)


def test_gaussian_seeded_and_moments():
    g = Gaussian((0.5, -0.2, 0.3), 0.02, 0.1)
    a, b = g.sample(20000, 7), g.sample(20000, 7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, g.sample(20000, 8))
    np.testing.assert_allclose(a.mean(0), [0.5, -0.2, 0.3], atol=1e-3 * 3)
    np.testing.assert_allclose(a.std(0), [0.02, 0.02, 0.1], rtol=0.03)


def test_gaussian_truncation_and_mean_first():
    g = Gaussian((0.0, 0.0, 0.0), 0.06, 0.785, truncate=2.0, include_mean=True)
    s = g.sample(5000, 1)
    np.testing.assert_array_equal(s[0], [0, 0, 0])
    assert np.all(np.abs(s[:, :2]) <= 0.12 + 1e-12) and np.all(np.abs(s[:, 2]) <= 1.57 + 1e-12)
    assert g.contains(s, 2.0).all()
    assert not g.contains(np.array([[0.2, 0, 0]]), 2.0).any()


def test_zero_sigma_is_the_mean_and_angles_wrap():
    s = Gaussian((1.0, 2.0, 3.1), 0.0, 0.0).sample(3, 0)
    np.testing.assert_allclose(s, [[1.0, 2.0, 3.1]] * 3)
    th = Gaussian((0, 0, np.pi), 0, 1.0).sample(1000, 0)[:, 2]
    assert th.min() >= -np.pi and th.max() < np.pi
    assert se2.wrap(3 * np.pi) == pytest.approx(-np.pi)


def test_uniform_box_bounds():
    s = UniformBox((0, 0, 0), (0.1, 0.02, 0.5)).sample(4000, 3)
    assert np.all(np.abs(s) <= [0.1, 0.02, 0.5])
    assert np.abs(s[:, 0]).max() > 0.09  # fills the box


def test_mixture_weights():
    m = Mixture((Gaussian((-1, 0, 0), 0.01, 0.0), Gaussian((1, 0, 0), 0.01, 0.0)), (1.0, 3.0))
    s = m.sample(8000, 5)
    frac = np.mean(s[:, 0] > 0)
    assert frac == pytest.approx(0.75, abs=0.02)
    np.testing.assert_array_equal(s, m.sample(8000, 5))


@pytest.mark.parametrize("bad", [
    lambda: Gaussian((0, 0), 0.1, 0.1),
    lambda: Gaussian((0, 0, 0), -0.1, 0.1),
    lambda: Gaussian((0, 0, float("nan")), 0.1, 0.1),
    lambda: Gaussian((0, 0, 0), 0.1, 0.1).sample(0),
    lambda: UniformBox((0, 0, 0), (0.1, -1, 0)),
    lambda: Mixture((), ()),
])
def test_bad_input_is_input_error(bad):
    with pytest.raises(InputError):
        bad()


def test_object_samples_from_world():
    from drake_push import DIAGRAMS_DIR
    from drake_push.scenario.resolve import load_world

    world = load_world(DIAGRAMS_DIR / "table_push.yaml")
    target = world.object("target")
    s = object_samples(target, seed=0)
    assert s.shape == (target.samples, 3)
    np.testing.assert_allclose(s[0], target.pose)
    assert object_samples(world.object("can")).shape == (1, 3)
