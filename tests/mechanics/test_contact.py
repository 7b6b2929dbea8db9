import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.mechanics.contact import (
    SEPARATE,
    SLIDE_LEFT,
    SLIDE_RIGHT,
    STICK,
    friction_cone,
    motion_cone,
    point_velocity,
    push_twist,
    voting_theorem,
)


def lynch(xc, yc, v, mu, c):
    """Closed-form ellipsoidal pushing (Lynch, Maekawa, Tanie 1992): normal +x, COF at 0."""
    d = c * c + xc * xc + yc * yc
    gt = (mu * c * c - xc * yc + mu * xc * xc) / (c * c + yc * yc - mu * xc * yc)
    gb = (-mu * c * c - xc * yc - mu * xc * xc) / (c * c + yc * yc + mu * xc * yc)
    slope = v[1] / v[0]
    if gb <= slope <= gt:
        vx = ((c * c + xc * xc) * v[0] + xc * yc * v[1]) / d
        vy = (xc * yc * v[0] + (c * c + yc * yc) * v[1]) / d
        mode = STICK
    else:
        g = gt if slope > gt else gb
        vx = ((c * c + xc * xc) + xc * yc * g) * v[0] / d
        vy = (xc * yc + (c * c + yc * yc) * g) * v[0] / d
        mode = SLIDE_LEFT if slope > gt else SLIDE_RIGHT
    return np.array([vx, vy, (xc * vy - yc * vx) / (c * c)]), mode


@pytest.mark.parametrize("seed", range(5))
def test_push_twist_matches_closed_form(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        c = rng.uniform(0.01, 0.1)
        xc, yc = -rng.uniform(0.0, 0.1), rng.uniform(-0.1, 0.1)
        v = np.array([1.0, rng.uniform(-2, 2)])
        mu = rng.uniform(0.0, 1.0)
        if min(c * c + yc * yc - mu * xc * yc, c * c + yc * yc + mu * xc * yc) <= 0:
            continue  # the slope form of the closed solution needs cone edges with vx > 0
        V, mode, f = push_twist([xc, yc], [1.0, 0.0], v, mu, c)
        V_ref, mode_ref = lynch(xc, yc, v, mu, c)
        assert pytest.approx(V_ref, rel=1e-9, abs=1e-12) == V
        assert mode == mode_ref
        # Force in the friction cone; the normal velocities agree.
        assert abs(f[1]) <= mu * f[0] + 1e-12
        assert point_velocity([xc, yc], V)[0] == pytest.approx(v[0])


def test_push_twist_is_frame_invariant_and_vectorised():
    rng = np.random.default_rng(1)
    r = rng.uniform(-0.05, 0.05, (50, 2))
    n = rng.normal(size=(50, 2))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = n * 0.8 + rng.normal(size=(50, 2)) * 0.3
    V, mode, _ = push_twist(r, n, v, 0.4, 0.03)
    a = 0.7
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    V2, mode2, _ = push_twist(r @ R.T, n @ R.T, v @ R.T, 0.4, 0.03)
    assert np.array_equal(mode, mode2)
    assert V2[:, :2] == pytest.approx(V[:, :2] @ R.T)
    assert V2[:, 2] == pytest.approx(V[:, 2])


def test_separation_and_central_push():
    V, mode, f = push_twist([-0.05, 0.0], [1.0, 0.0], [-1.0, 0.2], 0.3, 0.03)
    assert mode == SEPARATE and np.all(V == 0) and np.all(f == 0)
    V, mode, _ = push_twist([-0.05, 0.0], [1.0, 0.0], [1.0, 0.0], 0.3, 0.03)
    assert mode == STICK
    assert pytest.approx([1.0, 0.0, 0.0]) == V


def test_frictionless_contact_always_slides_along_normal_force():
    _, mode, f = push_twist([-0.05, 0.02], [1.0, 0.0], [1.0, 0.1], 0.0, 0.03)
    assert mode in (SLIDE_LEFT, SLIDE_RIGHT) and f[1] == 0.0


def test_cones():
    fl, fr = friction_cone(np.array([1.0, 0.0]), 1.0)
    assert fl == pytest.approx([np.sqrt(0.5), np.sqrt(0.5)])
    assert fr == pytest.approx([np.sqrt(0.5), -np.sqrt(0.5)])
    vl, vr = motion_cone(np.array([-0.05, 0.0]), np.array([1.0, 0.0]), 0.5, 0.05)
    assert vl[1] > 0 > vr[1] and vl[1] == pytest.approx(-vr[1])
    with pytest.raises(InputError):
        friction_cone(np.array([1.0, 0.0]), -0.1)


def test_voting_theorem_agrees_with_the_twist():
    rng = np.random.default_rng(3)
    r = np.column_stack([-rng.uniform(0.0, 0.06, 500), rng.uniform(-0.06, 0.06, 500)])
    v = np.column_stack([np.ones(500), rng.uniform(-1.5, 1.5, 500)])
    mu = rng.uniform(0, 1, 500)
    n = np.tile([1.0, 0.0], (500, 1))
    V, _, _ = push_twist(r, n, v, mu, 0.04)
    sense = voting_theorem(r, n, v, mu)
    strong = np.abs(V[:, 2]) > 1e-9
    assert np.array_equal(sense[strong], np.sign(V[strong, 2]).astype(int))
    assert voting_theorem([-0.05, 0.0], [1.0, 0.0], [1.0, 0.0], 0.2) == 0
