import math

import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.core.footprint import Circle, Ellipse, Polygon, Rectangle
from drake_push.mechanics.limit_surface import (
    limit_surface,
    pressure_samples,
    twist_from_wrench,
    wrench_from_twist,
)


def _square_mean_distance(a: float) -> float:
    # Mean distance of a uniform square of side a from its centre (closed form).
    return a * (math.sqrt(2) + math.log(1 + math.sqrt(2))) / 6


def test_uniform_disk_and_ring():
    assert limit_surface(Circle(0.1)).c == pytest.approx(2 * 0.1 / 3, rel=1e-9)
    assert limit_surface(Circle(0.1), "rim").c == pytest.approx(0.1, rel=1e-9)
    # Linear decay to the rim: c = R * (1/3 - 1/4) / (1/2 - 1/3) = R / 2.
    assert limit_surface(Circle(0.1), "centre").c == pytest.approx(0.05, rel=0.02)


def test_uniform_square_and_rectangle_by_numeric_integration():
    assert limit_surface(Rectangle(0.2, 0.2)).c == pytest.approx(_square_mean_distance(0.2), rel=1e-4)
    sq = Polygon([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    assert limit_surface(sq).c == pytest.approx(_square_mean_distance(0.2), rel=2e-3)
    # A rectangle: brute-force midpoint integration on a fine grid.
    a, b = 0.3, 0.1
    x = (np.arange(1500) + 0.5) / 1500 * a - a / 2
    y = (np.arange(500) + 0.5) / 500 * b - b / 2
    X, Y = np.meshgrid(x, y)
    assert limit_surface(Rectangle(a, b)).c == pytest.approx(np.hypot(X, Y).mean(), rel=1e-4)


def test_c_about_the_pressure_centroid_of_an_offset_polygon():
    # The same square shifted: c must not change, the centre of friction moves.
    sq = Polygon([[0.3, 0.1], [0.5, 0.1], [0.5, 0.3], [0.3, 0.3]])
    ls = limit_surface(sq)
    assert ls.p_OC == pytest.approx([0.4, 0.2], abs=1e-9)
    assert ls.c == pytest.approx(_square_mean_distance(0.2), rel=2e-3)


def test_ordering_of_pressure_distributions_and_weights():
    e = Ellipse(0.08, 0.04)
    cs = [limit_surface(e, p).c for p in ("centre", "uniform", "rim")]
    assert cs[0] < cs[1] < cs[2]
    p, w = e.area_quadrature(500)
    given = limit_surface(e, (p, w))
    assert given.c == pytest.approx(cs[1], rel=1e-3)
    callable_c = limit_surface(e, lambda q: np.ones(len(q)))
    assert callable_c.c == pytest.approx(cs[1], rel=1e-3)
    pts, wts = pressure_samples(e, "rim")
    assert wts.sum() == pytest.approx(1.0)
    assert np.allclose((pts[:, 0] / 0.08) ** 2 + (pts[:, 1] / 0.04) ** 2, 1, atol=1e-3)


def test_invariance_to_support_friction_and_weight():
    a = limit_surface(Rectangle(0.1, 0.05), f_max=1.0)
    b = limit_surface(Rectangle(0.1, 0.05), f_max=37.0)
    assert a.c == b.c
    assert b.m_max == pytest.approx(37.0 * a.m_max)


def test_twist_is_the_ellipsoid_normal():
    c = 0.04
    w = wrench_from_twist(np.array([0.3, -0.2, 5.0]), c, f_max=2.0)
    assert (w[0] / 2) ** 2 + (w[1] / 2) ** 2 + (w[2] / (2 * c)) ** 2 == pytest.approx(1.0)
    V = twist_from_wrench(w, c)
    assert V / np.linalg.norm(V) == pytest.approx(np.array([0.3, -0.2, 5.0]) / np.linalg.norm(
        [0.3, -0.2, 5.0]))
    assert np.all(np.isfinite(wrench_from_twist(np.zeros(3), c)))


@pytest.mark.parametrize("bad", ["nope", (np.zeros((3, 2)), -np.ones(3)), (np.zeros((3, 2)), np.zeros(3))])
def test_bad_pressure(bad):
    with pytest.raises(InputError):
        limit_surface(Circle(0.1), bad)
