"""Signed distances between an object outline and convex polygons, against shapely."""

import numpy as np
import pytest
import shapely
from shapely import affinity

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.estimation.geometry import ObjectOutline, PolygonSet, signed_distances

POLYGONS = [np.array([[0.0, 0.0], [0.04, 0.0], [0.04, 0.02], [0.0, 0.02]]),
            np.array([[0.06, -0.02], [0.09, -0.01], [0.07, 0.03]]),
            np.array([[-0.05, 0.03], [-0.02, 0.03], [-0.01, 0.05], [-0.03, 0.07], [-0.05, 0.05]])]


def _placed(outline: ObjectOutline, X) -> shapely.Geometry:
    g = outline.geometry if not outline.is_disk else shapely.Point(0, 0).buffer(outline.radius, 256)
    return affinity.translate(affinity.rotate(g, X[2], origin=(0, 0), use_radians=True), X[0], X[1])


@pytest.mark.parametrize("outline", [ObjectOutline(vertices=[[-0.02, -0.01], [0.02, -0.01], [0.02, 0.01],
                                                             [-0.02, 0.01]]),
                                     ObjectOutline(radius=0.015)], ids=["box", "disk"])
def test_matches_shapely(outline):
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-0.08, 0.12, 400), rng.uniform(-0.06, 0.1, 400),
                         rng.uniform(-np.pi, np.pi, 400)])
    cutoff = 0.01
    d = signed_distances(outline, X, PolygonSet.from_polygons(POLYGONS), cutoff)
    tol = 1e-9 if not outline.is_disk else 2e-5  # shapely's disk is a polygon
    for i in range(len(X)):
        obj = _placed(outline, X[i])
        for j, p in enumerate(POLYGONS):
            poly = shapely.Polygon(p)
            if obj.intersects(poly) and obj.intersection(poly).area > 1e-12:
                assert d[i, j] < tol
            else:
                true = obj.distance(poly)
                if true < cutoff:
                    assert d[i, j] == pytest.approx(true, abs=tol)
                else:
                    assert d[i, j] >= cutoff - tol and d[i, j] <= true + tol


def test_penetration_depth_of_a_square_pushed_into_a_face():
    square = ObjectOutline(vertices=[[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]])
    wall = PolygonSet.from_polygons([np.array([[-0.1, -0.1], [0.0, -0.1], [0.0, 0.1], [-0.1, 0.1]])])
    X = np.array([[0.012, 0.0, 0.0], [0.007, 0.0, 0.0], [0.01, 0.0, 0.0]])
    d = signed_distances(square, X, wall, 0.01)[:, 0]
    np.testing.assert_allclose(d, [0.002, -0.003, 0.0], atol=1e-12)


def test_outline_validation():
    with pytest.raises(InputError):
        ObjectOutline()
    with pytest.raises(InputError):
        ObjectOutline(radius=-1.0)
    with pytest.raises(InputError):
        ObjectOutline(vertices=[[0, 0], [1, 1], [2, 2]])


def test_se2_inverse_and_compose_round_trip():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(50, 3))
    B = rng.normal(size=(50, 3))
    np.testing.assert_allclose(se2.compose(A, se2.relative(A, B)), np.column_stack(
        [B[:, :2], se2.wrap(B[:, 2])]), atol=1e-12)
    np.testing.assert_allclose(se2.compose(A, se2.inverse(A)), 0.0, atol=1e-12)
