"""Perfect sensors (zero error rates): a deterministic likelihood, and the filters on it."""

import numpy as np
import pytest

from drake_push.estimation import kernels
from drake_push.estimation.filters import Belief, ParticleFilter, silverman_bandwidth
from drake_push.estimation.geometry import ObjectOutline
from drake_push.estimation.observation import ContactObservationModel, SensorNoise
from drake_push.estimation.trial import touching_pose


@pytest.fixture(scope="module")
def perfect(models):
    o = models.observation
    return ContactObservationModel(o.layout, o.outline, o.hand, o.contact_distance, SensorNoise(0.0, 0.0),
                                   o.penetration_tol)


def _poses(models, rng, n=300):
    near = models.manifold.poses[rng.choice(len(models.manifold), n)]
    return near + rng.normal(size=near.shape) * [3e-4, 3e-4, 0.01]


@pytest.mark.parametrize("outline", ["box", "disk"])  # the rectangle kernel and the generic one
@pytest.mark.parametrize("compiled", [True, False])
def test_a_state_explains_a_reading_or_has_probability_zero(models, perfect, monkeypatch, compiled, outline):
    if compiled and not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(kernels, "ENABLED", compiled)
    rng = np.random.default_rng(0)
    if outline == "box":
        X = _poses(models, rng)
    else:
        o = perfect
        perfect = ContactObservationModel(o.layout, ObjectOutline(radius=0.03), o.hand, o.contact_distance,
                                          o.noise, o.penetration_tol)
        # Scans along x_h at a few offsets: some poses touch, some penetrate, most are clear.
        xs = np.arange(0.0, 0.1, 1e-4)
        X = np.vstack([np.column_stack([xs, np.full_like(xs, y), np.full_like(xs, 0.3)])
                       for y in (-0.03, 0.0, 0.02, 0.05)])
    c = perfect.contacts(X)
    feasible = perfect.patch_distances(X).min(axis=1) >= -perfect.penetration_tol
    touching = np.flatnonzero(c.any(axis=1) & feasible)
    X = np.vstack([X[touching[:1]], X])
    c = perfect.contacts(X)
    z = c[0]
    ll = perfect.log_likelihood(z, X)
    assert not np.isnan(ll).any()
    explains = (c == z).all(axis=1)
    feasible = perfect.patch_distances(X).min(axis=1) >= -perfect.penetration_tol
    # A feasible state that explains z has likelihood 1; every other one 0.
    assert np.array_equal(np.isfinite(ll), explains & feasible)
    assert np.allclose(ll[explains & feasible], 0.0, atol=1e-9)
    assert explains[0] and (explains & feasible).sum() >= 1 and (~explains & feasible).sum() > 100
    # The contact-pattern form agrees.
    lc = perfect.log_likelihood_of_contacts(z, c)
    assert np.array_equal(np.isfinite(lc), explains)


def test_manifold_patterns_agree_with_the_contact_form(models, perfect):
    m = models.manifold
    z = m.patterns[m.pattern_index[5]]
    a = m.pattern_log_likelihoods(z, perfect)
    b = perfect.log_likelihood_of_contacts(z, m.patterns)
    assert np.array_equal(np.isfinite(a), np.isfinite(b)) and np.isfinite(a).sum() >= 1
    assert np.allclose(a[np.isfinite(a)], b[np.isfinite(b)])
    # A reading no single contact makes (every patch at once) is impossible on the manifold.
    assert m.sample(np.ones(perfect.size, dtype=bool), 10, perfect, np.random.default_rng(0)) is None


def test_starved_pf_keeps_its_propagated_belief(models, perfect):
    """No particle explains the reading: with perfect sensors the conventional filter has nothing
    to weight by, so it keeps the propagated particles (this is particle starvation)."""
    pf = ParticleFilter(models.motion, perfect, 200)
    rng = np.random.default_rng(1)
    X_WH = np.zeros(3)
    X0 = touching_pose(models, 0.0, 0.0, 0.0)
    # Particles well clear of the hand: none reads contact; the reading says palm contact.
    belief = Belief(X0 + np.array([0.02, 0.0, 0.0]) + rng.normal(size=(200, 3)) * [1e-3, 5e-3, 0.02],
                    np.full(200, 1 / 200))
    z = perfect.contacts(X0[None])[0]
    assert z.any()
    out, info = pf.update(belief, X_WH, X_WH, z, rng)
    assert info.starved and info.ess == pytest.approx(200, rel=1e-9)
    # No motion, no noise: resampling the unchanged weights returns each particle once (up to
    # the angle wrap's rounding).
    assert np.allclose(np.unique(out.particles, axis=0), np.unique(belief.particles, axis=0),
                       rtol=0, atol=1e-12)


def test_mpf_recovers_where_the_pf_starves(models, perfect):
    """The same starved situation: the MPF draws its particles from the contact manifold."""
    from drake_push.estimation.filters import ManifoldParticleFilter

    mpf = ManifoldParticleFilter(models.motion, perfect, models.manifold, 200)
    rng = np.random.default_rng(2)
    X0 = touching_pose(models, 0.005, 0.05, 0.0)
    belief = Belief(X0 + np.array([0.01, 0.0, 0.0]) + rng.normal(size=(200, 3)) * [2e-3, 1e-2, 0.05],
                    np.full(200, 1 / 200))
    z = perfect.contacts(X0[None])[0]
    out, info = mpf.update(belief, np.zeros(3), np.zeros(3), z, rng)
    assert info.dual and info.n_dual == 200
    ll = perfect.log_likelihood(z, out.particles)
    assert np.isfinite(ll).mean() > 0.9  # on the manifold that explains the reading


def test_silverman_bandwidth():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(4000, 3)) * [0.01, 0.02, 0.1]
    h = silverman_bandwidth(X, np.full(4000, 1.0))
    assert np.allclose(h / [0.01, 0.02, 0.1], (4 / (5 * 4000)) ** (1 / 7), rtol=0.05)
    # Weights need not be normalised; half the particles with zero weight: half the samples.
    Y = X[:200]
    assert np.allclose(silverman_bandwidth(Y, np.full(200, 3.0)), silverman_bandwidth(Y, np.ones(200)))
    assert np.allclose(silverman_bandwidth(np.vstack([Y, Y + 1.0]), np.r_[np.ones(200), np.zeros(200)]),
                       silverman_bandwidth(Y, np.ones(200)))
    # Angles are spread about their circular mean, across the seam.
    Z = X[:500].copy()
    Z[:, 2] = np.pi + X[:500, 2]
    h_seam, h = silverman_bandwidth(Z, np.ones(500)), silverman_bandwidth(X[:500], np.ones(500))
    assert h_seam[2] == pytest.approx(h[2])
