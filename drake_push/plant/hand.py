"""The BarrettHand's geometry from its model: fingertip positions, aperture of a preshape, and the
planar footprint (palm and finger links cut by the pushing height band) that the mechanics push with.

Planar hand frame h: origin at the palm-face centre, +x_h the push direction (H's +z), +y_h to the
left (H's +x, towards fingers 1 and 2)."""

import dataclasses as dc
import math
import re
from functools import lru_cache

import numpy as np
import trimesh
from pydrake.geometry import Box, Capsule, Cylinder, SceneGraph, Sphere
from pydrake.multibody.plant import MultibodyPlant
from scipy.spatial import ConvexHull, QhullError
from trimesh.intersections import slice_mesh_plane

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import (
    BH_PROXIMAL_LIMITS,
    BH_URL,
    HAND_FRAME_NAME,
    HAND_TIP_FRAME_NAMES,
    Preshape,
    hand_positions,
)
from drake_push.plant.robot import make_parser


@lru_cache(maxsize=1)
def _hand_plant() -> tuple[MultibodyPlant, object]:
    """A plant holding just the hand, its mount face welded at the world origin."""
    plant = MultibodyPlant(0.0)

    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    (hand,) = make_parser(plant).AddModels(url=BH_URL)
    palm = plant.GetBodyByName("bh_palm", hand)
    plant.WeldFrames(plant.world_frame(), palm.body_frame())
    plant.Finalize()
    return plant, scene_graph, hand


def _set_hand_only(plant: MultibodyPlant, context, hand, preshape: Preshape) -> None:
    for name, q in preshape.joint_positions().items():
        plant.GetJointByName(name, hand).set_angle(context, q)


def fingertip_positions_H(preshape: Preshape) -> np.ndarray:
    """p_HTip of fingers 1, 2, 3 (3x3, rows) at a preshape."""
    plant, _, hand = _hand_plant()
    context = plant.CreateDefaultContext()
    _set_hand_only(plant, context, hand, preshape)
    H = plant.GetFrameByName(HAND_FRAME_NAME, hand)
    return np.array([plant.GetFrameByName(n, hand).CalcPose(context, H).translation()
                     for n in HAND_TIP_FRAME_NAMES])


def aperture(preshape: Preshape) -> float:
    """Opening of the hand across H's x axis: finger 3's tip to the fingers 1/2 tips (m)."""
    tips = fingertip_positions_H(preshape)
    return float(0.5 * (tips[0, 0] + tips[1, 0]) - tips[2, 0])


def preshape_for_aperture(width: float, spread: float = 0.0) -> Preshape:
    """The preshape whose :func:`aperture` is ``width`` (bisection on the proximal flex).

    Raises InputError when the hand cannot open (or close) that far. Cached (each bisection
    evaluates the hand's forward kinematics 42 times, ~7 ms; planners ask for the same widths).
    """
    return _preshape_for_aperture(round(float(width), 12), round(float(spread), 12))


@lru_cache(maxsize=4096)
def _preshape_for_aperture(width: float, spread: float) -> Preshape:
    lo, hi = BH_PROXIMAL_LIMITS[0], 1.6  # beyond ~1.6 rad the fingers cross: aperture not monotone
    a_open, a_closed = aperture(Preshape(spread, lo)), aperture(Preshape(spread, hi))
    if not (math.isfinite(width) and a_closed <= width <= a_open):
        raise InputError(f"aperture {width} m is outside the hand's range [{a_closed:.3f}, {a_open:.3f}] m")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if aperture(Preshape(spread, mid)) > width:
            lo = mid
        else:
            hi = mid
    return Preshape(spread, 0.5 * (lo + hi))


@dc.dataclass(frozen=True)
class HandFootprint:
    """The hand's outline in the pushing plane, as convex polygons in frame h.

    ``polygons[i]`` is a (k, 2) counter-clockwise array: the projection onto
    the support plane of the part of collision geometry ``names[i]`` (palm,
    knuckles, proximal and distal links) that lies in the height band.
    """

    polygons: tuple[np.ndarray, ...]
    names: tuple[str, ...]


def _shape_mesh(shape) -> trimesh.Trimesh:
    if isinstance(shape, Box):
        return trimesh.creation.box(extents=[shape.width(), shape.depth(), shape.height()])
    if isinstance(shape, Cylinder):
        return trimesh.creation.cylinder(radius=shape.radius(), height=shape.length(), sections=48)
    if isinstance(shape, Capsule):
        return trimesh.creation.capsule(radius=shape.radius(), height=shape.length(), count=[24, 24])
    if isinstance(shape, Sphere):
        return trimesh.creation.icosphere(subdivisions=3, radius=shape.radius())
    raise InputError(f"hand footprint: unsupported collision shape {type(shape).__name__}")


@lru_cache(maxsize=1)
def _hand_geometries() -> tuple[tuple[object, np.ndarray, trimesh.Trimesh, str], ...]:
    """The hand's collision geometries, built once: (body index, X_BG as 4 x 4, the shape's mesh in
    G, name). Building the meshes was most of a footprint's cost (~9 ms, 18 per closing sweep)."""
    plant, scene_graph, hand = _hand_plant()
    inspector = scene_graph.model_inspector()
    return tuple((body_index, inspector.GetPoseInFrame(g).GetAsMatrix4(), _shape_mesh(inspector.GetShape(g)),
                  inspector.GetName(g))
                 for body_index in plant.GetBodyIndices(hand)
                 for g in plant.GetCollisionGeometriesForBody(plant.get_body(body_index)))


@lru_cache(maxsize=1)
def _hand_context():
    """One context of the hand-only plant, reused (each footprint sets its positions)."""
    plant, _, _ = _hand_plant()
    return plant.CreateDefaultContext()


@lru_cache(maxsize=1024)
def _footprint_cached(spread: float, proximal: float, lo: float, hi: float) -> HandFootprint:
    plant, _, hand = _hand_plant()
    context = _hand_context()
    _set_hand_only(plant, context, hand, Preshape(spread, proximal))
    X_HW = plant.GetFrameByName(HAND_FRAME_NAME, hand).CalcPoseInWorld(context).inverse()
    polygons, names = [], []
    for body_index, X_BG, mesh_G, name in _hand_geometries():
        X_HG = (X_HW @ plant.get_body(body_index).EvalPoseInWorld(context)).GetAsMatrix4() @ X_BG
        vertices = mesh_G.vertices @ X_HG[:3, :3].T + X_HG[:3, 3]
        y_lo, y_hi = vertices[:, 1].min(), vertices[:, 1].max()
        # Keep the part with lo <= y_H <= hi (y_H is up while pushing).
        if y_hi <= lo or y_lo >= hi:
            continue
        if y_lo < lo or y_hi > hi:
            mesh = trimesh.Trimesh(vertices, mesh_G.faces, process=False)
            if y_lo < lo:
                mesh = slice_mesh_plane(mesh, [0, 1, 0], [0, lo, 0])
            if len(mesh.vertices) and mesh.bounds[1, 1] > hi:
                mesh = slice_mesh_plane(mesh, [0, -1, 0], [0, hi, 0])
            vertices = mesh.vertices
        if len(vertices) < 3:
            continue
        hull = _convex_hull(np.asarray(vertices)[:, [2, 0]])  # (z_H, x_H) = (x_h, y_h)
        if hull is not None:
            polygons.append(hull)
            names.append(name)
    return HandFootprint(tuple(polygons), tuple(names))


def _convex_hull(points: np.ndarray) -> np.ndarray | None:
    try:
        hull = ConvexHull(points)
    except QhullError:
        return None  # a sliver: the band only grazes the geometry
    return points[hull.vertices]  # counter-clockwise for 2-D input


def hand_footprint(preshape: Preshape, band: tuple[float, float] | None = None) -> HandFootprint:
    """The hand's planar footprint in frame h while pushing with the palm vertical.

    ``band = (lo, hi)``: heights (m) relative to the palm centre of the slab of
    space that can touch objects (e.g. from the support up to the object's top);
    None takes the whole hand. Derived from the hand model's collision geometry,
    so that the plant and the planners share one description of the hand.
    Cached per preshape and band.
    """
    lo, hi = band if band is not None else (-np.inf, np.inf)
    if not all(math.isfinite(v) for v in (preshape.spread, preshape.proximal)) or math.isnan(lo) \
            or math.isnan(hi) or not lo < hi:
        raise InputError(f"hand footprint: need a finite preshape and a band lo < hi, got {band}")
    hand_positions(preshape.spread, preshape.proximal)  # range checks, one-line errors
    return _footprint_cached(round(preshape.spread, 9), round(preshape.proximal, 9), lo, hi)


#: A finger link's geometry name: the finger, then which link.
_FINGER_LINK = re.compile(r"(bh_finger_\d)_(proximal|distal)")


def rounded_fingers(footprint: HandFootprint) -> HandFootprint:
    """The footprint with each finger's proximal and distal link outlines as one convex polygon
    (their hull), for pushing with the fingers' outer side (a sweep).

    Flexed, the two link boxes meet at the distal joint at an angle and leave a V-notch in the
    finger's outer side (10 mm wide and 17 mm deep at a 1 rad flex), which the real finger does not
    have (its links meet around the rounded joint). The quasi-static pusher holds an object's corner
    in such a notch as in a socket, where Drake's contact lets it slide along the finger: Fig. 4.1's
    dumbbell, swept, ended 55-66 mm from the boxes' prediction in Drake and within the prediction
    of the hulls. The hull also fills the finger's inner angle, so it is not the model for pushing
    with the inside of the hand."""
    pieces: dict[str, list[np.ndarray]] = {}
    for poly, name in zip(footprint.polygons, footprint.names, strict=True):
        m = _FINGER_LINK.search(name)
        finger = m.group(1) if m else name
        pieces.setdefault(finger, []).append(poly)
    polygons, names = [], []
    for finger, parts in pieces.items():
        polygons.append(parts[0] if len(parts) == 1 else _convex_hull(np.vstack(parts)))
        names.append(finger)
    return HandFootprint(tuple(polygons), tuple(names))
