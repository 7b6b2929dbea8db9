"""Resolve a scenario into the world model: supports, boxes, placed objects, validity checks."""

import math
from pathlib import Path

import numpy as np
import shapely
from pydrake.systems.sensors import CameraConfig

from drake_push.core.errors import InputError
from drake_push.core.objects import furniture_type, object_type
from drake_push.core.world import (
    TOUCH_TOL,
    Box,
    Camera,
    Furniture,
    Support,
    WorldModel,
    WorldObject,
    _check_no_interpenetration,
    look_at_transform,
    place,
    pose3_to_transform,
)
from drake_push.scenario.physics import check_physics_step
from drake_push.scenario.schema import Scenario, SceneCamera, load_scenario


def build_world(scenario: Scenario, where: str = "<scenario>", base: Path | None = None) -> WorldModel:
    """Resolve ``scenario`` and check that its start state is physically valid (``base``: the
    folder relative paths, e.g. objects' ``calibration``, are in; default the working folder)."""
    supports: dict[str, Support] = {}
    boxes: list[Box] = []
    furniture: list[Furniture] = []
    for i, f in enumerate(scenario.furniture):
        try:
            ftype = furniture_type(f.type)
        except InputError as exc:
            raise InputError(f"{where}: furniture[{i}].type: {exc}") from None
        yaw = math.radians(f.pose.theta_deg)
        furniture.append(Furniture(f.name, ftype, np.array([f.pose.x, f.pose.y, yaw])))
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s], [s, c]])
        p = np.array([f.pose.x, f.pose.y])
        for b in ftype.boxes:
            xy = R @ np.array(b.center[:2]) + p
            boxes.append(Box(f"{f.name}/{b.name}", np.array(b.size), np.array([*xy, b.center[2]]), yaw))
        for sup in ftype.supports:
            region = place(sup.polygon(), np.array([f.pose.x, f.pose.y, yaw]))
            supports[f"{f.name}/{sup.name}"] = Support(f"{f.name}/{sup.name}", sup.z, region, sup.clearance)
    obstacles = [Box(ob.name, np.array(ob.size), np.array(ob.center), math.radians(ob.yaw_deg))
                 for ob in scenario.obstacles]
    boxes += obstacles

    objects: dict[str, WorldObject] = {}
    for i, o in enumerate(scenario.objects):
        field = f"objects[{i}] ({o.name})"
        try:
            otype = object_type(o.type)
        except InputError as exc:
            raise InputError(f"{where}: objects[{i}].type: {exc}") from None
        if o.calibration is not None:
            path = Path(o.calibration) if base is None else base / o.calibration
            otype = otype.with_calibration(path, f"{where}: objects[{i}].calibration")
        pose = np.array([o.pose.x, o.pose.y, math.radians(o.pose.theta_deg)])
        support = _find_support(o.support, pose, supports, f"{where}: {field}")
        if o.z is not None and abs(o.z - support.z) > TOUCH_TOL:
            raise InputError(
                f"{where}: {field}.z: {o.z} m is not on its support {support.name} (z = {support.z} m):"
                " the object is not resting on a support"
            )
        if otype.height > support.clearance + 1e-9:
            raise InputError(
                f"{where}: {field}: {otype.height} m tall, more than the {support.clearance} m"
                f" clearance above {support.name}"
            )
        u = o.uncertainty
        objects[o.name] = WorldObject(o.name, otype, pose, support, u.sigma_xy, u.sigma_theta,
                                      u.samples, o.movable)
    _check_no_interpenetration(objects, boxes, where)
    q0 = scenario.robot.initial_arm_q
    world = WorldModel(
        scenario, objects, supports, boxes, pose3_to_transform(scenario.robot.base),
        furniture=furniture, obstacles=obstacles,
        initial_arm_q=np.asarray(q0, dtype=float) if q0 is not None else None,
        camera=resolve_camera(scenario.camera) if scenario.camera is not None else None,
    )
    if scenario.simulation.object_mode == "physics":
        check_physics_step(world, where)
    if scenario.task.rearrange is not None:  # the goal pose's geometry needs the world
        from drake_push.scenario.rearrangement import check_rearrange_task  # planning's goal types: only here

        check_rearrange_task(world, where)
    return world


def resolve_camera(camera: SceneCamera) -> Camera:
    """The planners' pinhole camera of the scenario's camera: X_WC of its color image
    (``X_PB`` from the world, aimed at ``look_at`` if given, then ``X_BC``), size and
    vertical field of view."""
    c = camera.config
    X_WB = c.X_PB.GetDeterministicValue()
    if camera.look_at is not None:
        X_WB = look_at_transform(X_WB.translation(), camera.look_at)
    X_BC = c.X_BC.GetDeterministicValue()
    X_WC = X_WB if X_BC.IsExactlyIdentity() else X_WB @ X_BC
    if isinstance(c.focal, CameraConfig.FovDegrees) and c.focal.y is not None:
        fov_y = math.radians(c.focal.y)
    else:
        fov_y = 2.0 * math.atan(c.height / 2.0 / c.focal_y())
    return Camera(X_WC, c.width, c.height, fov_y)


def _find_support(name: str | None, pose: np.ndarray, supports: dict[str, Support], where: str) -> Support:
    point = shapely.Point(pose[0], pose[1])
    if name is not None:
        if name not in supports:
            known = ", ".join(supports) or "none: add furniture"
            raise InputError(f"{where}.support: no support {name!r} (supports: {known})")
        support = supports[name]
        if not support.region_W.covers(point):
            raise InputError(
                f"{where}.pose: ({pose[0]:.3f}, {pose[1]:.3f}) is off its support {name}:"
                " the object is not resting on a support"
            )
        return support
    under = [s for s in supports.values() if s.region_W.covers(point)]
    if not under:
        raise InputError(
            f"{where}.pose: ({pose[0]:.3f}, {pose[1]:.3f}) is above no support surface:"
            " the object is not resting on a support"
        )
    if len(under) > 1:
        names = ", ".join(s.name for s in under)
        raise InputError(f"{where}.support: several supports under the object ({names}): name one")
    return under[0]


def load_world(path) -> WorldModel:
    """Load a scenario file and resolve it (every error is an InputError naming the file)."""
    return build_world(load_scenario(path), Path(path).name, Path(path).parent)
