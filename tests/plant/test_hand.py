"""The hand's geometry from its model: aperture, preshape for an aperture, planar footprint."""

import math

import numpy as np
import pytest
import shapely

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import BH_PALM_RADIUS, OPEN_HAND, Preshape
from drake_push.plant.hand import (
    aperture,
    fingertip_positions_H,
    hand_footprint,
    preshape_for_aperture,
    rounded_fingers,
)


@pytest.mark.parametrize(("proximal", "span"), [(0.0, 0.32), (0.5, 0.24), (1.0, 0.13)])
def test_aperture_matches_published_finger_spans(proximal, span):
    # Barrett: 0.32 m fully open, 0.24 m at 0.5 rad and 0.13 m at 1.0 rad of proximal flex.
    assert aperture(Preshape(0.0, proximal)) == pytest.approx(span, abs=0.01)


def test_preshape_for_aperture_inverts_aperture():
    for width in (0.08, 0.15, 0.22, 0.30):
        assert aperture(preshape_for_aperture(width)) == pytest.approx(width, abs=1e-4)
    with pytest.raises(InputError, match="outside the hand's range"):
        preshape_for_aperture(0.5)


def test_footprint_comes_from_the_hand_geometry():
    fp = hand_footprint(OPEN_HAND)
    assert len(fp.polygons) == len(fp.names) >= 7
    palm = fp.polygons[next(i for i, n in enumerate(fp.names) if "palm" in n)]
    # The palm cylinder projects to a rectangle as wide as the palm, behind the palm face.
    assert np.ptp(palm[:, 1]) == pytest.approx(2 * BH_PALM_RADIUS, abs=1e-3)
    assert palm[:, 0].max() == pytest.approx(0.0, abs=1e-6)
    for poly in fp.polygons:  # convex, counter-clockwise
        assert shapely.Polygon(poly).is_valid
        assert shapely.Polygon(poly).exterior.is_ccw
    # Each fingertip (FK of the model's tip frames) lies on its distal link's outline.
    tips_H = fingertip_positions_H(OPEN_HAND)
    union = shapely.union_all([shapely.Polygon(p) for p in fp.polygons])
    for p_H in tips_H:
        assert union.buffer(1e-3).covers(shapely.Point(p_H[2], p_H[0]))  # (x_h, y_h) = (z_H, x_H)


def test_footprint_follows_the_preshape_and_the_band():
    open_print = shapely.union_all([shapely.Polygon(p) for p in hand_footprint(OPEN_HAND).polygons])
    closed = shapely.union_all([shapely.Polygon(p) for p in hand_footprint(Preshape(0, 1.0)).polygons])
    width = [np.ptp(np.asarray(g.exterior.coords)[:, 1]) for g in (open_print, closed)]
    assert width[0] > width[1]
    # Fingers 1 and 2 sit 25 mm above and below the palm centre: a thin band between them misses them.
    thin = hand_footprint(OPEN_HAND, band=(-0.005, 0.005))
    assert not any("finger_1" in n or "finger_2" in n for n in thin.names)
    assert any("finger_3" in n for n in thin.names)
    with pytest.raises(InputError):
        hand_footprint(Preshape(0.0, math.nan))
    with pytest.raises(InputError):
        hand_footprint(Preshape(0.0, 3.0))


def test_rounded_fingers_fill_the_notch_of_a_flexed_finger():
    """Flexed, a finger's two link boxes leave a notch in its outer side; rounded_fingers makes each
    finger one convex piece that covers both links, and leaves the palm and knuckles as they are."""
    fp = hand_footprint(Preshape(0.0, 1.0), band=(-0.06, 0.05))
    rounded = rounded_fingers(fp)
    fingers = [n for n in rounded.names if n.startswith("bh_finger_")]
    assert sorted(fingers) == ["bh_finger_1", "bh_finger_2", "bh_finger_3"]
    assert len(rounded.polygons) == len(fp.polygons) - 3
    for name, poly in zip(rounded.names, rounded.polygons, strict=True):
        piece = shapely.Polygon(poly)
        assert piece.is_valid and piece.exterior.is_ccw
        links = [shapely.Polygon(p) for p, n in zip(fp.polygons, fp.names, strict=True)
                 if f"{name}_proximal" in n or f"{name}_distal" in n]
        if name in fingers:
            assert len(links) == 2
            union = shapely.union_all(links)
            assert piece.buffer(1e-9).covers(union)
            assert piece.area > union.area + 1e-5  # the notch (and the inner angle) filled
        else:
            assert not links and any(np.array_equal(poly, p) for p in fp.polygons)
