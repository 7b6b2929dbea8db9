"""The exact-limit-surface probe push (exact_probe.py) against closed forms and
against the ellipsoidal model where the two must agree or differ in a known way."""

import re

import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.core.footprint import Circle, Ellipse, Rectangle
from drake_push.mechanics import kernels
from drake_push.mechanics.exact_probe import DEFAULT_N_QUAD, probe_push_exact
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push

pytestmark = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="numba not installed")
R, RP = 0.05, 0.005


def _line(start, end, n):
    return np.linspace(start, end, n + 1)


def test_a_central_push_translates_a_disk():
    # Probe 1 mm clear, pushed 20 mm straight at the centre: 19 mm of translation.
    path = _line([-(R + RP + 1e-3), 0.0], [-(R + RP + 1e-3) + 0.02, 0.0], 20)
    poses = probe_push_exact(Circle(R), RP, path, np.zeros(3), mu_c=0.3)
    assert poses[0, -1] == pytest.approx([0.019, 0.0, 0.0], abs=1e-9)


def test_near_translation_a_disk_turns_16_9_times_faster_than_the_ellipsoid():
    # Contact normal through the centre, probe sliding sideways: the force lies on
    # the cone edge, with a moment arm R sin(atan mu) << c. There the ellipsoid's
    # rotation rate is d / c^2 with c^2 = 4 R^2 / 9, the exact surface's d / (R^2 / 4).
    mu = 0.05
    start = np.array([-(R + RP), 0.0])
    path = np.array([start, start + np.array([1e-4, 5e-4])])
    exact = probe_push_exact(Circle(R), RP, path, np.zeros(3), mu_c=mu, n_quad=2000)[0, -1]
    X_WH = np.column_stack([path, np.zeros(2)])
    ell = simulate_push(Circle(R), Pusher.probe(RP), X_WH, np.zeros(3), mu_c=mu).final_poses[0]
    rate = lambda p: p[2] / np.hypot(p[0], p[1])  # noqa: E731
    assert rate(exact) / rate(ell) == pytest.approx(16 / 9, rel=0.02)


def test_mirror_symmetry_and_agreement_in_sign_with_the_ellipsoid():
    box = Rectangle(0.08, 0.05)
    path = _line([-0.046, 0.012], [0.0, 0.012], 46)
    a = probe_push_exact(box, RP, path, np.zeros(3), mu_c=0.4)[0, -1]
    b = probe_push_exact(box, RP, path * [1, -1], np.zeros(3), mu_c=0.4)[0, -1]
    assert b == pytest.approx(a * [1, -1, -1], abs=1e-9)
    X_WH = np.column_stack([path, np.zeros(len(path))])
    ell = simulate_push(box, Pusher.probe(RP), X_WH, np.zeros(3), mu_c=0.4).final_poses[0]
    assert np.sign(a[2]) == np.sign(ell[2]) != 0
    assert a[0] == pytest.approx(ell[0], abs=3e-3)


@pytest.mark.parametrize("kwargs", [dict(mu_c=-0.1), dict(radius=0.0)])
def test_invalid_inputs(kwargs):
    args = dict(radius=RP, mu_c=0.3) | kwargs
    radius = args.pop("radius")
    with pytest.raises(InputError):
        probe_push_exact(Circle(R), radius, np.zeros((2, 2)), np.zeros(3), **args)


def _pushes(footprint, n_quad):
    """Initial and final poses of 40 mm probe pushes at several offsets and
    object angles (mu 0.25, as in MCube)."""
    path = _line([0.0, 0.0], [0.04, 0.0], 40)
    X0 = np.array([[0.06, y, th] for y in (-0.025, -0.012, 0.0, 0.005, 0.02) for th in (0.0, 0.3)])
    return X0, probe_push_exact(footprint, RP, path, X0, mu_c=0.25, n_quad=n_quad)[:, -1]


@pytest.mark.parametrize("footprint", [Rectangle(0.09, 0.06), Ellipse(0.0525, 0.065)])
def test_the_default_quadrature_is_converged_on_probe_pushes(footprint):
    # The default quadrature against a 12x finer one, on pushes that move the
    # objects by up to 30-40 mm and turn them by up to 15-20 deg: within 0.01 mm
    # and 0.01 deg (25 points miss by 0.02 mm or deg, 10 by up to 0.08 mm).
    X0, fine = _pushes(footprint, 1200)
    _, ours = _pushes(footprint, DEFAULT_N_QUAD)
    assert np.degrees(np.abs(fine - X0)[:, 2]).max() > 10
    assert np.hypot(*(fine - X0)[:, :2].T).max() > 0.02
    assert np.hypot(*(ours - fine)[:, :2].T).max() < 1e-5
    assert np.degrees(np.abs(ours - fine)[:, 2]).max() < 0.01


def test_exact_probe_subdivides_long_steps_and_rejects_bad_input():
    fp = Circle(0.05)
    path = np.column_stack([np.linspace(-0.06, 0.0, 61), np.full(61, 0.01)])
    fine = probe_push_exact(fp, 0.005, path, np.zeros(3))
    coarse = probe_push_exact(fp, 0.005, path[::10], np.zeros(3))  # 1 cm segments
    assert coarse.shape == (1, 7, 3)
    np.testing.assert_allclose(coarse[0], fine[0, ::10], atol=1e-12)
    for kwargs, words in [({"X_WO": np.zeros((1, 1, 3))}, "X_WO (N, 3)"),
                          ({"mu_c": np.array([0.5, 0.3])}, "shape (1,)"),
                          ({"mu_c": -1.0}, ">= 0.0, got -1.0"),
                          ({"n_quad": 0}, "positive integer")]:
        X = kwargs.pop("X_WO", np.zeros(3))
        with pytest.raises(InputError, match=re.escape(words)):
            probe_push_exact(fp, 0.005, path, X, **kwargs)
