"""The world model: a scenario resolved into placed objects, supports and obstacles.

This is what planners read. Objects stand on named support surfaces; their
poses are planar (x, y, theta) with the height taken from the support. The
geometric validity checks of a scenario live here: every object rests on a
support, nothing interpenetrates at the start, everything fits under the
clearance of its support.
"""

import dataclasses as dc
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import shapely
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from shapely import affinity
from shapely.geometry.base import BaseGeometry

from drake_push.core.errors import InputError
from drake_push.core.objects import FurnitureType, ObjectType


@dc.dataclass
class Pose3:
    """A 3-D pose: position in metres, roll-pitch-yaw in degrees (Drake's RollPitchYaw)."""

    xyz: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy_deg: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])


def pose3_to_transform(pose: Pose3) -> RigidTransform:
    """The RigidTransform of a scenario pose (roll-pitch-yaw in degrees)."""
    rpy = RollPitchYaw(*np.radians(pose.rpy_deg))
    return RigidTransform(rpy, np.asarray(pose.xyz, dtype=float))


@dc.dataclass(frozen=True)
class Camera:
    """The pinhole camera the planners see through (resolved from the scenario's camera).

    Its frame C follows Drake's convention: +z out of the lens, +x right, +y down.
    """

    X_WC: RigidTransform
    width: int = 640  # pixels
    height: int = 480  # pixels
    fov_y: float = math.radians(45.0)  # vertical field of view (rad)


def look_at_transform(p_WC: Sequence[float], p_WT: Sequence[float]) -> RigidTransform:
    """X_WC of a camera at p_WC aimed at p_WT with image rows horizontal (image up = world up)."""
    p_WC = np.asarray(p_WC, dtype=float)
    z = np.asarray(p_WT, dtype=float) - p_WC
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-9:
        raise InputError("camera: cannot look straight up or down with image rows horizontal")
    x /= np.linalg.norm(x)
    return RigidTransform(RotationMatrix(np.column_stack([x, np.cross(z, x), z])), p_WC)


if TYPE_CHECKING:  # the world keeps the scenario it was resolved from; nothing here reads it
    from drake_push.scenario.schema import Scenario


#: Overlap (m^2) of two footprints above which objects count as interpenetrating.
OVERLAP_AREA_TOL = 1e-6

#: Vertical overlap (m) below which two shapes merely touch.
TOUCH_TOL = 1e-3


@dc.dataclass(frozen=True)
class Support:
    """A support surface placed in the world."""

    name: str  # "FURNITURE/SUPPORT"
    z: float  # height of the surface in W (m)
    region_W: BaseGeometry  # the surface's rectangle in the world plane
    clearance: float  # free height above it (m)


@dc.dataclass(frozen=True)
class Box:
    """An immovable box in the world (a furniture board or an obstacle), yawed about z."""

    name: str
    size: np.ndarray  # (3,)
    center_W: np.ndarray  # (3,)
    yaw: float  # rad

    @property
    def footprint_W(self) -> BaseGeometry:
        sx, sy, _ = self.size
        rect = shapely.box(-sx / 2, -sy / 2, sx / 2, sy / 2)
        rect = affinity.rotate(rect, self.yaw, origin=(0, 0), use_radians=True)
        return affinity.translate(rect, *self.center_W[:2])

    @property
    def z_range(self) -> tuple[float, float]:
        return (self.center_W[2] - self.size[2] / 2, self.center_W[2] + self.size[2] / 2)


@dc.dataclass(frozen=True)
class Furniture:
    """A piece of furniture placed in the world (welded to it)."""

    name: str
    type: FurnitureType
    planar_pose: np.ndarray  # (x, y, theta): the planar pose of F in W (m, m, rad)


@dc.dataclass
class WorldObject:
    """A movable object placed on a support."""

    name: str
    type: ObjectType
    pose: np.ndarray  # (x, y, theta): the planar pose of O in W (m, m, rad)
    support: Support
    sigma_xy: float = 0.0
    sigma_theta: float = 0.0
    samples: int = 1
    movable: bool = True

    @property
    def z(self) -> float:
        return self.support.z

    def footprint_W(self, z: float | None = None) -> BaseGeometry:
        """Outline in the world plane (cut at height ``z`` above the support if given)."""
        return place(self.type.section(z), self.pose)

    @property
    def z_range(self) -> tuple[float, float]:
        return (self.z, self.z + self.type.height)


@dc.dataclass
class WorldModel:
    """A scenario resolved: what the planners and the plant read.

    ``scenario`` is the file it came from, for the station and the demos (their
    simulation and task settings); nothing below them reads it.
    """

    scenario: "Scenario"
    objects: dict[str, WorldObject]
    supports: dict[str, Support]
    boxes: list[Box]  # furniture boards and obstacles: everything immovable
    #: Pose of the WAM's base mounting face in the world.
    #: (Required, no default: a world that forgot its robot base would put the arm at the origin.)
    X_WB: RigidTransform
    furniture: list[Furniture]
    #: The scenario's immovable boxes (also in ``boxes``), welded to the world.
    obstacles: list[Box]
    #: The arm's 7 joint angles at the start (rad); None: the robot's home pose.
    initial_arm_q: np.ndarray | None = None
    camera: Camera | None = None

    def object(self, name: str) -> WorldObject:
        if name not in self.objects:
            raise InputError(f"no object named {name!r} (objects: {', '.join(self.objects)})")
        return self.objects[name]


def place(geometry: BaseGeometry, pose: np.ndarray) -> BaseGeometry:
    """``geometry`` (in O) moved to the planar pose X_WO = (x, y, theta)."""
    g = affinity.rotate(geometry, pose[2], origin=(0, 0), use_radians=True)
    return affinity.translate(g, pose[0], pose[1])


def place_many(geometry: BaseGeometry, poses: np.ndarray) -> np.ndarray:
    """``geometry`` (a polygon in O; other geometries by their convex hull, which contains them)
    at every planar pose (n, 3): an array of n shapely polygons, built in one vectorised call."""
    ring = geometry if geometry.geom_type == "Polygon" and not geometry.interiors else geometry.convex_hull
    v = np.asarray(ring.exterior.coords)[:-1]
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = c * v[:, 0] - s * v[:, 1] + poses[:, :1]
    y = s * v[:, 0] + c * v[:, 1] + poses[:, 1:2]
    return shapely.polygons(np.stack([x, y], axis=-1))


def _overlap(a: BaseGeometry, za: tuple, b: BaseGeometry, zb: tuple) -> bool:
    if min(za[1], zb[1]) - max(za[0], zb[0]) <= TOUCH_TOL:
        return False
    return a.intersection(b).area > OVERLAP_AREA_TOL


def _check_no_interpenetration(objects: dict[str, WorldObject], boxes: list[Box], where: str) -> None:
    items = list(objects.values())
    prints = {o.name: o.footprint_W() for o in items}
    tree = shapely.STRtree([b.footprint_W for b in boxes]) if boxes else None
    for i, a in enumerate(items):
        for b in items[i + 1:]:
            if _overlap(prints[a.name], a.z_range, prints[b.name], b.z_range):
                raise InputError(f"{where}: objects {a.name!r} and {b.name!r} interpenetrate at the start")
        if tree is None:
            continue
        for j in tree.query(prints[a.name]):
            box = boxes[int(j)]
            if _overlap(prints[a.name], a.z_range, box.footprint_W, box.z_range):
                raise InputError(f"{where}: object {a.name!r} interpenetrates {box.name!r} at the start")


#: The default replay camera's direction from what it looks at (behind the robot, to its right, above).
VIEW_DIRECTION = np.array([-1.2, -1.6, 0.95]) / np.linalg.norm([-1.2, -1.6, 0.95])


def scene_view(world: WorldModel, pad: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """A camera pose that frames the scene's objects: (p_WC camera position, p_WT target), metres.

    The target is the centre of the objects' bounding box (padded by ``pad`` m); the camera looks
    at it along :data:`VIEW_DIRECTION` from a distance that grows with the box's size, so a
    single box fills the view as well as a shelf of clutter. With no objects, the supports."""
    if world.objects:
        xy = shapely.unary_union([o.footprint_W() for o in world.objects.values()]).bounds
        zs = [z for o in world.objects.values() for z in o.z_range]
    elif world.supports:
        xy = shapely.unary_union([s.region_W for s in world.supports.values()]).bounds
        zs = [s.z for s in world.supports.values()]
    else:
        return np.array([-0.5, -1.6, 1.7]), np.array([0.7, 0.0, 0.75])
    lo, hi = np.array([*xy[:2], min(zs)]) - pad, np.array([*xy[2:], max(zs)]) + pad
    p_WT = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo)) / 2
    distance = float(np.clip(1.3 * radius + 0.3, 0.6, 3.0))
    return p_WT + distance * VIEW_DIRECTION, p_WT
