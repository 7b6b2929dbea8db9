"""The compiled kernels against the numpy code they replace."""

import numpy as np
import pytest

from drake_push.core import se2
from drake_push.estimation import kernels
from drake_push.estimation.filters import ManifoldParticleFilter
from drake_push.estimation.geometry import ObjectOutline
from drake_push.estimation.observation import ContactObservationModel

pytestmark = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="numba is not installed")


@pytest.fixture
def numpy_path(monkeypatch):
    """Run a block with the kernels switched off."""

    class Switch:
        def __enter__(self):
            monkeypatch.setattr(kernels, "ENABLED", False)

        def __exit__(self, *exc):
            monkeypatch.setattr(kernels, "ENABLED", True)

    return Switch()


def _poses(models, rng, n=600):
    """Random poses in front of the hand, and manifold poses nudged by a fraction of a millimetre
    (in contact, near contact, penetrating)."""
    far = np.column_stack([rng.uniform(0.0, 0.15, n), rng.uniform(-0.12, 0.12, n), rng.uniform(-3.2, 3.2, n)])
    near = models.manifold.poses[rng.choice(len(models.manifold), n)]
    near = near + rng.normal(size=near.shape) * [3e-4, 3e-4, 0.01]
    return np.vstack([far, near])


def _observation(models, outline: str):
    """The models' sensors and hand with a box (its own, rectangular), a hexagon or a disk."""
    if outline == "box":
        return models.observation
    if outline == "disk":
        shape = ObjectOutline(radius=0.03)
    else:
        a = np.linspace(0, 2 * np.pi, 7)[:-1]
        shape = ObjectOutline(vertices=np.column_stack([0.03 * np.cos(a), 0.025 * np.sin(a)]))
    o = models.observation
    return ContactObservationModel(o.layout, shape, o.hand, o.contact_distance, o.noise, o.penetration_tol)


@pytest.mark.parametrize("outline", ["box", "hexagon", "disk"])
def test_distances_and_likelihood_match_numpy(models, numpy_path, outline):
    obs = _observation(models, outline)
    rng = np.random.default_rng(3)
    X = _poses(models, rng)
    if outline != "box":  # the manifold is the box's: poses in a band in front of the hand instead
        X[600:] = np.column_stack([rng.uniform(0.0, 0.06, 600), rng.uniform(-0.12, 0.12, 600),
                                   rng.uniform(-3.2, 3.2, 600)])
    z = obs.contacts(X[-1:])[0] | (rng.random(obs.size) < 0.05)
    X_WH = np.array([0.3, -0.1, 0.4])
    X_WO = se2.compose(X_WH, X)
    cut = 2 * obs.contact_distance
    d, ll, hd = obs.patch_distances(X), obs.log_likelihood(z, X), obs.hand_distance(X)
    ll_W = obs.log_likelihood_at(z, X_WH, X_WO)
    with numpy_path:
        d0, ll0, hd0 = obs.patch_distances(X), obs.log_likelihood(z, X), obs.hand_distance(X)
    # Exact below the cutoff, a bound of at least it above.
    np.testing.assert_allclose(np.minimum(d, cut), np.minimum(d0, cut), atol=1e-12)
    np.testing.assert_allclose(np.minimum(hd, 0.01), np.minimum(hd0, 0.01), atol=1e-12)
    assert np.isinf(ll0).any() and np.isfinite(ll0).any()
    assert len(np.unique(ll0[np.isfinite(ll0)])) > 3  # several contact patterns among the poses
    for got in (ll, ll_W):
        np.testing.assert_array_equal(np.isinf(got), np.isinf(ll0))
        np.testing.assert_allclose(got[np.isfinite(got)], ll0[np.isfinite(ll0)], atol=1e-9)


def test_noise_matches_numpy(models, numpy_path):
    obs = models.observation
    rng = np.random.default_rng(4)
    pushed = models.manifold.poses[rng.choice(len(models.manifold), 50)]
    inverse = np.sort(rng.integers(0, 50, 200))
    eps = rng.standard_normal((200, 3))
    std = np.array([1e-3, 1e-3, 0.05])
    z = obs.contacts(pushed[:1])[0]
    X, ll = obs.noisy_log_likelihood_at(z, np.zeros(3), pushed, inverse, eps, std)
    with numpy_path:
        X0, ll0 = obs.noisy_log_likelihood_at(z, np.zeros(3), pushed, inverse, eps, std)
    np.testing.assert_allclose(X, X0, atol=1e-15)
    np.testing.assert_array_equal(np.isinf(ll), np.isinf(ll0))
    np.testing.assert_allclose(ll[np.isfinite(ll)], ll0[np.isfinite(ll0)], atol=1e-9)


def test_systematic_resampling_matches_the_weights():
    from drake_push.estimation.filters import systematic_resample

    rng = np.random.default_rng(0)
    w = rng.random(10)
    w /= w.sum()
    idx = systematic_resample(w, 100000, rng)
    assert np.all(np.diff(idx) >= 0)
    np.testing.assert_allclose(np.bincount(idx, minlength=10) / 1e5, w, atol=2e-5)


def test_dual_draws_follow_the_numpy_weights(models, numpy_path):
    """Both dual samplers draw manifold samples in proportion to the same weights."""
    m, obs = models.manifold, models.observation
    f = ManifoldParticleFilter(models.motion, obs, m, 100)
    rng = np.random.default_rng(5)
    prior = m.poses[rng.choice(len(m), 20)] + rng.normal(size=(20, 3)) * [1e-3, 1e-3, 0.02]
    w = rng.random(20)
    w /= w.sum()
    z = obs.contacts(prior[:1])[0]
    h = np.array([2e-3, 2e-3, 0.05])
    n = 20000
    X = f._dual(z, n, prior, w, h, np.random.default_rng(1))
    with numpy_path:
        X0 = f._dual(z, n, prior, w, h, np.random.default_rng(1))
    assert X is not None and X0 is not None
    keys, counts = np.unique(X, axis=0, return_counts=True)
    keys0, counts0 = np.unique(X0, axis=0, return_counts=True)
    assert len(keys) > 10
    # The same support, and frequencies within sampling noise of each other.
    top = np.argsort(counts0)[-5:]
    for k in top:
        i = np.flatnonzero(np.all(keys == keys0[k], axis=1))
        assert i.size == 1
        assert abs(counts[i[0]] - counts0[k]) < 5 * np.sqrt(counts0[k]) + 5
    assert np.isin(keys.view([("", float)] * 3), m.poses.view([("", float)] * 3)).all()


def test_frames_match_se2():
    from drake_push.estimation.filters import _compose, _relative

    rng = np.random.default_rng(6)
    A, B = rng.normal(size=3) * 2, rng.normal(size=(40, 3)) * 2
    np.testing.assert_allclose(_relative(A, B), se2.relative(A, B), atol=1e-12)
    np.testing.assert_allclose(_compose(A, B), se2.compose(A, B), atol=1e-12)


def test_duplicate_runs_match_numpy(models, numpy_path):
    f = ManifoldParticleFilter(models.motion, models.observation, models.manifold, 60)
    rng = np.random.default_rng(7)
    X = rng.normal(size=(12, 3))[np.sort(rng.integers(0, 12, 60))]
    X[5:8, 2] += 1e-3  # rows equal in x and y only are distinct
    from drake_push.estimation.filters import Belief

    b = Belief(X, rng.random(60) / 60)
    H0, H1 = np.zeros(3), np.array([0.002, 0.0, 0.0])
    out = f._propagate(b, H0, H1, np.random.default_rng(0))
    with numpy_path:
        out0 = f._propagate(b, H0, H1, np.random.default_rng(0))
    for a, a0 in zip(out, out0, strict=True):
        np.testing.assert_allclose(a, a0)
    np.testing.assert_allclose(out[1].sum(), b.weights.sum())


def test_filters_run_without_numba(models, numpy_path):
    """The numpy fallback runs a whole push, and the MPF's error shrinks from the prior's."""
    from drake_push.estimation.trial import TrialConfig, run_trial

    with numpy_path:
        assert kernels.compiled(kernels.systematic_kernel) is None
        r = run_trial(models, TrialConfig(distance=0.02, n_particles=100), 0)
    for f in ("pf", "mpf"):
        assert np.isfinite(r.rmse[f]).all()
    assert r.rmse["mpf"][-1] < 0.7 * r.rmse["mpf"][0]
