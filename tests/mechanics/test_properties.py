"""Property tests of the pushing mechanics (hypothesis)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_push.core.errors import InputError
from drake_push.core.footprint import Circle, Ellipse, Polygon, Rectangle
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path

FAST = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
R = 0.04
HAND = Pusher.two_finger_hand(palm_width=0.14, finger_length=0.08, finger_width=0.02,
                              aperture=0.12)
L_SHAPE = np.array([[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.08], [0, 0.08]]) - 0.03


def capture_distance(y0: float, mu: np.ndarray, c: np.ndarray, step: float = 2e-3) -> np.ndarray:
    """Push distance after which a cylinder starting at (0.15, y0) rests on the palm
    between the fingers (inf if it never gets there in 0.4 m)."""
    X0 = np.column_stack([np.full(len(mu), 0.15), np.full(len(mu), y0), np.zeros(len(mu))])
    path = straight_path(np.zeros(3), 0.4, step)
    r = simulate_push(Circle(R), HAND, path, X0, mu_c=mu, c=c, max_step=step)
    rel_x = r.poses[..., 0] - path[None, :, 0]
    inside = (rel_x - R < 1e-3) & (np.abs(r.poses[..., 1]) < 0.06 - R + 1e-3)
    return np.where(inside.any(1), path[np.argmax(inside, 1), 0], np.inf)


@FAST
@given(y0=st.floats(0.0, 0.065), mu=st.lists(st.floats(0.0, 1.2), min_size=2, max_size=4))
def test_appendix_a_lower_mu_never_needs_a_longer_push(y0, mu):
    mu = np.sort(np.array(mu))
    d = capture_distance(y0, mu, np.full(len(mu), 2 * R / 3))
    finite = np.isfinite(d)
    assert np.all(np.diff(d[finite]) >= -2e-3)
    # Once a higher mu_c captures, every lower one does too.
    assert not np.any(~finite[:-1] & finite[1:])


@FAST
@given(y0=st.floats(0.0, 0.065), c=st.lists(st.floats(0.002, R), min_size=2, max_size=4))
def test_appendix_a_pressure_towards_the_centre_never_needs_a_longer_push(y0, c):
    c = np.sort(np.array(c))  # smaller c = pressure nearer the centre
    d = capture_distance(y0, np.full(len(c), 0.5), c)
    finite = np.isfinite(d)
    assert np.all(np.diff(d[finite]) >= -2e-3)
    # Once a larger c captures, every smaller one does too.
    assert not np.any(~finite[:-1] & finite[1:])


def _mirror_poses(X: np.ndarray) -> np.ndarray:
    return X * np.array([1.0, -1.0, -1.0])


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), pusher=st.sampled_from(["probe", "hand"]))
def test_mirror_symmetry(seed, pusher):
    rng = np.random.default_rng(seed)
    # Clear of the fingertips at the start (overlapping starts are degenerate).
    X0 = np.column_stack([rng.uniform(0.17, 0.2, 4), rng.uniform(-0.06, 0.06, 4),
                          rng.uniform(-np.pi, np.pi, 4)])
    p = Pusher.probe(0.005) if pusher == "probe" else HAND
    obj = Polygon(L_SHAPE)
    mirrored = Polygon(L_SHAPE * np.array([1.0, -1.0]))
    path = straight_path(np.zeros(3), 0.2, 2e-3)
    a = simulate_push(obj, p, path, X0, mu_c=0.4)
    b = simulate_push(mirrored, p.mirrored(), path, _mirror_poses(X0), mu_c=0.4)
    d = _mirror_poses(b.poses) - a.poses
    d[..., 2] = (d[..., 2] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(d).max() < 1e-6
    assert np.array_equal(a.first_contact, b.first_contact)


@FAST
@given(scale=st.floats(1e-3, 1e3), f_max=st.floats(0.01, 100.0))
def test_invariance_to_mass_and_support_friction(scale, f_max):
    # Heavier object = proportionally more pressure everywhere; support friction
    # scales f_max and m_max alike. Neither changes c, the centre of friction or motion.
    fp = Ellipse(0.05, 0.03)
    p, w = fp.area_quadrature(600)
    a, b = limit_surface(fp, (p, w)), limit_surface(fp, (p, scale * w), f_max=f_max)
    assert b.c == pytest.approx(a.c, rel=1e-12)
    assert b.p_OC == pytest.approx(a.p_OC, abs=1e-15)
    path = straight_path(np.zeros(3), 0.08, 2e-3)
    X0 = np.array([[0.06, 0.02, 0.3]])
    ra = simulate_push(fp, Pusher.probe(0.005), path, X0, pressure=(p, w))
    rb = simulate_push(fp, Pusher.probe(0.005), path, X0, pressure=(p, scale * w))
    assert np.abs(ra.poses - rb.poses).max() < 1e-12


@FAST
@given(corner=st.integers(0, 3), mu=st.floats(0.0, 2.0), start_gap=st.sampled_from([0.0, 1e-4]))
def test_no_nan_at_vertices_and_touching_starts(corner, mu, start_gap):
    # A probe aimed exactly at a box corner, starting in contact or just clear of it.
    box = Rectangle(0.08, 0.06)
    v = box.rings()[0][corner]
    d = -v / np.linalg.norm(v)
    start = v - d * (0.005 + start_gap)
    ang = np.arctan2(d[1], d[0])
    path = straight_path(np.array([start[0], start[1], ang]), 0.05, 1e-3)
    r = simulate_push(box, Pusher.probe(0.005), path, np.zeros(3), mu_c=mu)
    assert np.isfinite(r.poses).all()
    assert r.max_penetration[0] < 5e-4
    zero = simulate_push(box, HAND, path[:1], np.zeros(3), mu_c=mu)
    assert zero.poses.shape == (1, 1, 3) and np.isfinite(zero.poses).all()


@FAST
@given(bad=st.floats(max_value=0.0) | st.just(float("nan")))
def test_clear_errors_for_invalid_inputs(bad):
    for make in (lambda: Circle(bad), lambda: Rectangle(0.1, bad), lambda: Pusher.probe(bad)):
        with pytest.raises(InputError):
            make()
    with pytest.raises(InputError):
        Polygon(np.zeros((0, 2)))
    if not np.isnan(bad) and bad < 0:
        with pytest.raises(InputError, match="mu"):
            simulate_push(Circle(0.04), Pusher.probe(0.005), straight_path(np.zeros(3), 0.01),
                          np.zeros(3), mu_c=bad)
