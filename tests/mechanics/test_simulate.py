import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.core.footprint import Circle, Ellipse, Polygon, Rectangle
from drake_push.mechanics.contact import push_twist
from drake_push.mechanics.limit_surface import limit_surface
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import line_path, simulate_push, straight_path

HAND = Pusher.two_finger_hand(palm_width=0.12, finger_length=0.08, finger_width=0.02,
                              aperture=0.10)
PUSHERS = [Pusher.probe(0.005), Pusher.palm(0.12), HAND]


def test_central_palm_push_translates_a_disk():
    r = simulate_push(Circle(0.04), Pusher.palm(0.1), straight_path([0, 0, 0], 0.2),
                      np.array([0.0505, 0.0, 0.3]), mu_c=0.5)
    x, y, th = r.final_poses[0]
    assert x == pytest.approx(0.04 + 0.2, abs=1e-6)  # touches after 10.5 mm
    assert y == pytest.approx(0.0, abs=1e-9) and th == pytest.approx(0.3, abs=1e-9)
    assert r.first_contact[0] == 10  # the step from 10 to 11 mm
    assert not r.jammed[0] and r.max_penetration[0] < 1e-6


def test_one_small_step_matches_the_closed_form_point_contact():
    # A probe already touching a disk off-centre; one 0.1 mm step.
    R, rp, mu = 0.05, 0.005, 0.3
    ang = np.deg2rad(160.0)
    contact = R * np.array([np.cos(ang), np.sin(ang)])
    start = contact * (R + rp) / R
    d = 1e-4 * np.array([1.0, 0.2])
    path = np.array([[*start, 0.0], [*(start + d), 0.0]])
    res = simulate_push(Circle(R), Pusher.probe(rp), path, np.zeros(3), mu_c=mu)
    c = limit_surface(Circle(R)).c
    V, _, _ = push_twist(contact, -contact / R, d, mu, c)
    assert res.final_poses[0] == pytest.approx(V, rel=2e-2, abs=1e-9)


@pytest.mark.parametrize("pusher", PUSHERS, ids=lambda p: p.name)
@pytest.mark.parametrize("footprint", [Circle(0.04), Rectangle(0.07, 0.045), Ellipse(0.05, 0.03)],
                         ids=["disk", "box", "ellipse"])
def test_penetration_stays_below_half_a_millimetre_over_half_a_metre(pusher, footprint):
    rng = np.random.default_rng(7)
    n = 12
    X0 = np.column_stack([rng.uniform(0.09, 0.2, n), rng.uniform(-0.1, 0.1, n),
                          rng.uniform(-np.pi, np.pi, n)])
    r = simulate_push(footprint, pusher, straight_path([0, 0, 0], 0.5), X0, mu_c=0.6)
    start_clear = r.first_contact > 0
    assert start_clear.sum() >= n / 3
    assert r.max_penetration[start_clear].max() < 5e-4
    assert not r.jammed[start_clear].any()
    assert np.isfinite(r.poses).all()


def test_batch_equals_individual_runs_and_per_sample_parameters():
    rng = np.random.default_rng(3)
    X0 = np.column_stack([rng.uniform(0.08, 0.12, 6), rng.uniform(-0.06, 0.06, 6),
                          rng.uniform(-3, 3, 6)])
    mu = rng.uniform(0.1, 0.9, 6)
    c = rng.uniform(0.01, 0.04, 6)
    path = straight_path([0, 0, 0], 0.1, step=2e-3)
    fp = Rectangle(0.06, 0.04)
    batch = simulate_push(fp, HAND, path, X0, mu_c=mu, c=c)
    for i in range(6):
        one = simulate_push(fp, HAND, path, X0[i], mu_c=mu[i], c=c[i])
        assert one.poses[0] == pytest.approx(batch.poses[i], abs=1e-6)
    assert batch.poses.shape == (6, len(path), 3)
    assert batch.n_contacts.shape == (6, len(path) - 1)


def test_untouched_samples_do_not_move_and_zero_length_push():
    X0 = np.array([[1.0, 1.0, 0.2], [0.06, 0.0, 0.0]])
    r = simulate_push(Circle(0.04), Pusher.probe(0.005), straight_path([0, 0, 0], 0.05), X0)
    assert np.array_equal(r.poses[0], np.tile(X0[0], (len(r.X_WH), 1)))
    assert r.first_contact[0] == -1 and r.touched[1]
    z = simulate_push(Circle(0.04), Pusher.probe(0.005), straight_path([0, 0, 0], 0.0), X0)
    assert z.poses.shape == (2, 1, 3) and np.array_equal(z.final_poses, X0)


def test_curved_and_rotating_paths_and_nonconvex_objects():
    L = Polygon([[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.08], [0, 0.08]])
    path = line_path([-0.1, 0.02], [0.2, 0.02])
    theta = np.linspace(0, 0.3, len(path))
    path[:, 2] = theta
    r = simulate_push(L, HAND, path, np.array([[0.02, -0.02, 0.0], [0.03, 0.0, 1.0]]))
    assert np.isfinite(r.poses).all()
    assert r.touched.all()
    assert r.max_penetration.max() < 5e-4


def test_overlap_from_both_sides_is_reported_as_jamming():
    # A box swallowing palm edge and both fingers: no motion removes the overlap.
    r = simulate_push(Rectangle(0.1, 0.16), HAND, straight_path([0, 0, 0], 0.05),
                      np.array([0.04, 0.0, 0.0]))
    assert r.jammed[0] and r.jam_step[0] >= 0
    assert np.isfinite(r.poses).all()


@pytest.mark.parametrize(
    "kwargs",
    [dict(mu_c=-0.1), dict(c=-1.0), dict(mu_c=np.ones(3)), dict(max_step=0.0)],
)
def test_invalid_arguments(kwargs):
    with pytest.raises(InputError):
        simulate_push(Circle(0.04), Pusher.probe(0.005), straight_path([0, 0, 0], 0.05),
                      np.zeros((2, 3)), **kwargs)


def test_invalid_pushers():
    with pytest.raises(InputError):
        Pusher.probe(-0.01)
    with pytest.raises(InputError):
        Pusher.from_parts(polygons=[np.array([[0, 0], [1, 1], [1, 0], [0, 1]])])
    with pytest.raises(InputError):
        Pusher.from_parts()


def test_barrett_hand_footprint_pushes_without_penetration():
    hand = Pusher.barrett_hand()
    assert hand.polygons and hand.bounding_radius < 0.3
    rng = np.random.default_rng(11)
    X0 = np.column_stack([rng.uniform(0.14, 0.2, 8), rng.uniform(-0.1, 0.1, 8), np.zeros(8)])
    r = simulate_push(Circle(0.04), hand, straight_path(np.zeros(3), 0.2, 2e-3), X0)
    clear = r.first_contact > 0
    assert clear.any() and r.max_penetration[clear].max() < 5e-4 and not r.jammed.any()


def test_path_angles_crossing_pi_turn_the_short_way():
    X0 = np.array([[0.06, 0.0, 0.0]])
    a = simulate_push(Circle(0.04), HAND, np.array([[0, 0, np.pi - 0.01], [0, 0, -np.pi + 0.01]]),
                      X0)
    b = simulate_push(Circle(0.04), HAND, np.array([[0, 0, np.pi - 0.01], [0, 0, np.pi + 0.01]]),
                      X0)
    assert a.final_poses == pytest.approx(b.final_poses, abs=1e-12)
