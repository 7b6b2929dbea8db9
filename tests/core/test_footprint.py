import math

import numpy as np
import pytest
import trimesh

from drake_push.core.errors import InputError
from drake_push.core.footprint import Circle, Ellipse, MeshSection, Polygon, Rectangle

L_SHAPE = [[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.08], [0, 0.08]]


@pytest.mark.parametrize(
    ("fp", "area"),
    [
        (Circle(0.05), math.pi * 0.05**2),
        (Ellipse(0.07, 0.03), math.pi * 0.07 * 0.03),
        (Rectangle(0.2, 0.1), 0.02),
        (Polygon(L_SHAPE), 0.1 * 0.03 + 0.03 * 0.05),
    ],
)
def test_area_and_quadrature_weights(fp, area):
    assert fp.area == pytest.approx(area, rel=1e-12)
    p, w = fp.area_quadrature(300)
    assert w.sum() == pytest.approx(area, rel=1e-9)
    assert fp.contains(p).all()
    # First moment: the quadrature reproduces the centroid.
    assert (w @ p) / w.sum() == pytest.approx(fp.centroid, abs=1e-9)


def test_rim_quadrature_is_on_the_boundary_and_sums_to_perimeter():
    fp = Polygon(L_SHAPE)
    p, w = fp.rim_quadrature(200)
    assert w.sum() == pytest.approx(fp.polygon.length)
    assert np.allclose(fp.polygon.boundary.distance(__import__("shapely").points(p)), 0, atol=1e-12)
    c = Circle(0.1)
    pc, wc = c.rim_quadrature(64)
    assert np.allclose(np.linalg.norm(pc, axis=1), 0.1)
    assert wc.sum() == pytest.approx(2 * math.pi * 0.1)


def test_bounding_radius():
    assert Rectangle(0.3, 0.4).bounding_radius == pytest.approx(0.25)
    assert Ellipse(0.02, 0.05).bounding_radius == 0.05
    assert Polygon(L_SHAPE).bounding_radius == pytest.approx(math.hypot(0.1, 0.03))


def test_polygon_orientation_is_normalised_to_ccw():
    cw = Polygon(L_SHAPE[::-1])
    v = cw.vertices
    signed = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert signed > 0
    assert not cw.is_convex and Polygon([[0, 0], [1, 0], [0, 1]]).is_convex


def test_mesh_section_of_a_cylinder_and_a_ring():
    cyl = trimesh.creation.cylinder(radius=0.04, height=0.2, sections=64)
    s = MeshSection.from_trimesh(cyl, 0.05)
    assert s.area == pytest.approx(Circle(0.04).area, rel=0.01)
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.1, sections=64)
    r = MeshSection.from_trimesh(ring, 0.05)
    assert r.area == pytest.approx(math.pi * (0.04**2 - 0.02**2), rel=0.01)
    assert not r.contains(np.zeros(2))
    assert len(r.rings()) == 2


@pytest.mark.parametrize(
    "make",
    [
        lambda: Circle(-1.0),
        lambda: Circle(0.0),
        lambda: Circle(float("nan")),
        lambda: Ellipse(0.1, float("inf")),
        lambda: Rectangle(0.1, -0.2),
        lambda: Polygon(np.zeros((0, 2))),
        lambda: Polygon([[0, 0], [1, 0]]),
        lambda: Polygon([[0, 0], [1, 0], [2, 0]]),
        lambda: Polygon([[0, 0], [1, 1], [1, 0], [0, 1]]),
        lambda: Polygon([[0, 0], [1, float("nan")], [0, 1]]),
        lambda: MeshSection.from_trimesh(trimesh.creation.box([0.1, 0.1, 0.1]), 0.5),
    ],
)
def test_invalid_input_raises_input_error(make):
    with pytest.raises(InputError):
        make()
