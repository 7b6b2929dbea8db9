"""Typed scenario description, loaded from YAML with Drake's typed loader.

A scenario says what is in the world (robot base, furniture, objects with
their planar poses and pose uncertainty, immovable obstacles, a camera) and
what to do there (the ``task`` block, filled in by the planners' issues).
:func:`load_scenario` checks the file's structure first, so that every error
names the file and the field (``scene.yaml: objects[2].pose.x: ...``), then
builds the dataclasses with ``pydrake.common.yaml.yaml_load_typed``. The
geometric checks (interpenetration, resting on a support) live in
:mod:`drake_push.world`, which turns a scenario into the world model.
"""

import dataclasses as dc
import math
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_push.core.errors import InputError
from drake_push.core.world import CameraConfig, Pose3
from drake_push.planning.straight_push import PushTask


@dc.dataclass
class PlanarPose:
    """Pose in the plane of the support: x, y in metres (world), theta in degrees."""

    x: float = 0.0
    y: float = 0.0
    theta_deg: float = 0.0


@dc.dataclass
class Uncertainty:
    """Pose uncertainty of an object: a Gaussian over SE(2) around its pose."""

    sigma_xy: float = 0.0  # m
    sigma_theta: float = 0.0  # rad
    samples: int = 1


@dc.dataclass
class RobotConfig:
    base: Pose3 = dc.field(default_factory=Pose3)  # X_WB of the WAM's mounting face
    initial_arm_q: list[float] | None = None  # 7 joint angles (rad); None = the home pose
    spread: float = 0.0  # BarrettHand spread (rad)
    proximal: float = 0.0  # BarrettHand proximal flex (rad), all three fingers


@dc.dataclass
class FurnitureConfig:
    name: str = ""
    type: str = ""
    pose: PlanarPose = dc.field(default_factory=PlanarPose)


@dc.dataclass
class ObjectConfig:
    name: str = ""
    type: str = ""
    pose: PlanarPose = dc.field(default_factory=PlanarPose)
    #: "FURNITURE/SUPPORT" (e.g. "table/top"); may be left out where unambiguous.
    support: str | None = None
    #: Height of the object's base; if given it must match the support's height.
    z: float | None = None
    uncertainty: Uncertainty = dc.field(default_factory=Uncertainty)
    movable: bool = True


@dc.dataclass
class ObstacleConfig:
    """An immovable box (a wall, a heavy appliance), yawed about z."""

    name: str = ""
    size: list[float] = dc.field(default_factory=lambda: [0.1, 0.1, 0.1])
    center: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    yaw_deg: float = 0.0


@dc.dataclass
class RegionConfig:
    """A rectangle [x_min, x_max, y_min, y_max] in the world plane."""

    bounds: list[float] = dc.field(default_factory=list)


@dc.dataclass
class TaskConfig:
    #: Which demo ``drake-push demo`` runs (see drake_push.demo.DEMOS); None: inferred
    #: from the task (grasp_target -> push_grasp, push -> straight_push).
    demo: str | None = None
    push: PushTask | None = None
    grasp_target: str | None = None
    search_target: str | None = None
    rearrange_goal: RegionConfig | None = None
    negative_goal: list[RegionConfig] = dc.field(default_factory=list)


@dc.dataclass
class SimulationConfig:
    time_step: float = 1e-3  # s, discrete MultibodyPlant step
    #: "kinematic": poses come from planner-side systems; "physics": objects are free bodies.
    object_mode: str = "kinematic"
    publish_period: float = 1 / 30  # s, Meshcat recording rate


@dc.dataclass
class Scenario:
    name: str = ""
    description: str = ""
    robot: RobotConfig = dc.field(default_factory=RobotConfig)
    furniture: list[FurnitureConfig] = dc.field(default_factory=list)
    objects: list[ObjectConfig] = dc.field(default_factory=list)
    obstacles: list[ObstacleConfig] = dc.field(default_factory=list)
    camera: CameraConfig | None = None
    task: TaskConfig = dc.field(default_factory=TaskConfig)
    simulation: SimulationConfig = dc.field(default_factory=SimulationConfig)


def load_scenario(path: str | Path) -> Scenario:
    """Read, structurally check and construct a :class:`Scenario` (InputError on any problem)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"{path}: cannot read scenario ({exc.strerror or exc})") from exc
    return loads_scenario(text, where=path.name)


def loads_scenario(text: str, where: str = "<scenario>") -> Scenario:
    """Like :func:`load_scenario`, from a YAML string."""
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark else ""
        raise InputError(f"{where}: not valid YAML{at}: {getattr(exc, 'problem', exc)}") from exc
    if raw is None:
        raw = {}
    try:
        check_structure(raw, Scenario, "")
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    scenario = yaml_load_typed(schema=Scenario, data=text, allow_yaml_with_no_schema=False)
    check_values(scenario, where)
    return scenario


def check_structure(value: typing.Any, schema: typing.Any, path: str) -> None:
    """Check raw YAML data against a dataclass schema; errors name the field path."""
    origin = typing.get_origin(schema)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(schema)
        if value is None and type(None) in options:
            return
        schema = next(t for t in options if t is not type(None))
        origin = typing.get_origin(schema)
    if dc.is_dataclass(schema):
        if not isinstance(value, dict):
            raise InputError(f"{path or 'scenario'}: expected a mapping of {_fields(schema)}, got {value!r}")
        hints = typing.get_type_hints(schema)
        for key, item in value.items():
            if key not in hints:
                where = f"{path}: unknown field" if path else "unknown field"
                raise InputError(f"{where} {key!r} (fields: {_fields(schema)})")
            check_structure(item, hints[key], f"{path}.{key}" if path else key)
    elif origin is list:
        if not isinstance(value, list):
            raise InputError(f"{path}: expected a list, got {value!r}")
        (item_type,) = typing.get_args(schema)
        for i, item in enumerate(value):
            check_structure(item, item_type, f"{path}[{i}]")
    elif origin is dict:
        if not isinstance(value, dict):
            raise InputError(f"{path}: expected a mapping, got {value!r}")
        _, item_type = typing.get_args(schema)
        for key, item in value.items():
            check_structure(item, item_type, f"{path}.{key}")
    elif schema is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{path}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise InputError(f"{path}: not finite ({value})")
    elif schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{path}: expected an integer, got {value!r}")
    elif schema is bool:
        if not isinstance(value, bool):
            raise InputError(f"{path}: expected true or false, got {value!r}")
    elif schema is str and not isinstance(value, str):
        raise InputError(f"{path}: expected a string, got {value!r}")


def _fields(schema) -> str:
    return ", ".join(f.name for f in dc.fields(schema))


def check_values(s: Scenario, where: str) -> None:
    """Checks on single values that need no geometry: sizes, counts, names, enums."""
    def positive(value: float, field: str) -> None:
        if not value > 0:
            raise InputError(f"{where}: {field}: must be > 0, got {value}")

    def length(values: list, n: int, field: str) -> None:
        if len(values) != n:
            raise InputError(f"{where}: {field}: expected {n} numbers, got {len(values)}")

    length(s.robot.base.xyz, 3, "robot.base.xyz")
    length(s.robot.base.rpy_deg, 3, "robot.base.rpy_deg")
    if s.robot.initial_arm_q is not None:
        length(s.robot.initial_arm_q, 7, "robot.initial_arm_q")
    names: dict[str, str] = {}
    for group, items in (("furniture", s.furniture), ("objects", s.objects), ("obstacles", s.obstacles)):
        for i, item in enumerate(items):
            field = f"{group}[{i}].name"
            if not item.name or not item.name.replace("_", "").isalnum():
                raise InputError(f"{where}: {field}: names must be non-empty [A-Za-z0-9_], got {item.name!r}")
            if item.name in names:
                raise InputError(f"{where}: {field}: {item.name!r} already names {names[item.name]}")
            names[item.name] = field
    for i, o in enumerate(s.objects):
        u = o.uncertainty
        if u.sigma_xy < 0 or u.sigma_theta < 0:
            raise InputError(f"{where}: objects[{i}].uncertainty: sigmas must be >= 0")
        positive(u.samples, f"objects[{i}].uncertainty.samples")
    for i, ob in enumerate(s.obstacles):
        length(ob.size, 3, f"obstacles[{i}].size")
        length(ob.center, 3, f"obstacles[{i}].center")
        for v in ob.size:
            positive(v, f"obstacles[{i}].size")
    if s.camera is not None:
        length(s.camera.pose.xyz, 3, "camera.pose.xyz")
        if s.camera.look_at is not None:
            length(s.camera.look_at, 3, "camera.look_at")
            d = [a - b for a, b in zip(s.camera.look_at, s.camera.pose.xyz, strict=True)]
            if math.hypot(d[0], d[1]) < 1e-6:
                raise InputError(f"{where}: camera.look_at: must not be straight above or below the camera")
        positive(s.camera.width, "camera.width")
        positive(s.camera.height, "camera.height")
        if not 0 < s.camera.fov_y_deg < 180:
            raise InputError(f"{where}: camera.fov_y_deg: must be in (0, 180), got {s.camera.fov_y_deg}")
    t = s.task
    if t.push is not None:
        positive(t.push.distance, "task.push.distance")
        positive(t.push.speed, "task.push.speed")
        positive(t.push.height, "task.push.height")
        if t.push.standoff < 0:
            raise InputError(f"{where}: task.push.standoff: must be >= 0, got {t.push.standoff}")
    object_names = {o.name for o in s.objects}
    for field, target in (("task.push.target", t.push.target if t.push else None),
                          ("task.grasp_target", t.grasp_target),
                          ("task.search_target", t.search_target)):
        if target is not None and target not in object_names:
            raise InputError(f"{where}: {field}: no object named {target!r}")
    for field, region in [("task.rearrange_goal", t.rearrange_goal)] + [
        (f"task.negative_goal[{i}]", r) for i, r in enumerate(t.negative_goal)
    ]:
        if region is not None:
            length(region.bounds, 4, f"{field}.bounds")
            x0, x1, y0, y1 = region.bounds
            if not (x1 > x0 and y1 > y0):
                raise InputError(f"{where}: {field}.bounds: empty rectangle {region.bounds}")
    positive(s.simulation.time_step, "simulation.time_step")
    positive(s.simulation.publish_period, "simulation.publish_period")
    if s.simulation.object_mode not in ("kinematic", "physics"):
        raise InputError(
            f"{where}: simulation.object_mode: must be kinematic or physics, got {s.simulation.object_mode!r}"
        )
