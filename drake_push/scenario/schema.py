"""Typed scenario description, loaded from YAML with Drake's typed loader.

A scenario says what is in the world (robot base, furniture, objects with
their planar poses and pose uncertainty, immovable obstacles, a camera) and
what to do there (the ``task`` block), and how to simulate it. Where Drake has
a config type it is used as is, as in Drake's hardware_sim example: the camera
is a :class:`pydrake.systems.sensors.CameraConfig` (``camera.config``; our
``camera.look_at`` aims it) and physics mode's plant a
:class:`pydrake.multibody.plant.MultibodyPlantConfig` (``simulation.plant``).
:func:`load_scenario` checks the file's structure first, walking our dataclasses
and Drake's config types (their ``__fields__``, ``!Tag`` variants), so that every
error names the file and the field (``scene.yaml: objects[2].pose.x: ...``), then
builds the scenario with ``pydrake.common.yaml.yaml_load_typed``. The geometric
checks (interpenetration, resting on a support) are in
:mod:`drake_push.scenario.resolve`, which turns a scenario into the world model.
"""

import dataclasses as dc
import math
import types
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import RenderEngineVtkParams
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig

from drake_push.core.errors import InputError
from drake_push.core.world import Pose3
from drake_push.planning.push_task import PushTask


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
class TaskConfig:
    #: Which demo ``drake-push demo`` runs (see drake_push.demos.DEMOS); None: inferred
    #: from the task (grasp_target -> push_grasp, push -> straight_push).
    demo: str | None = None
    push: PushTask | None = None
    grasp_target: str | None = None
    search_target: str | None = None


def _default_camera() -> CameraConfig:
    """Drake's camera defaults, but clipping and depth range 0.05-10 m for a room-sized scene."""
    return CameraConfig(clipping_near=0.05, clipping_far=10.0, z_near=0.05, z_far=10.0)


@dc.dataclass
class SceneCamera:
    """The scene's camera: Drake's :class:`CameraConfig` (size, focal, ``X_PB`` from the
    world, renderer, ranges) and a point to aim it at."""

    config: CameraConfig = dc.field(default_factory=_default_camera)
    #: A point (m, world) to aim at; when given it sets the orientation of ``config.X_PB``
    #: (image up = world up), of which only the translation is then used.
    look_at: list[float] | None = None


def _default_plant() -> MultibodyPlantConfig:
    """Drake's plant defaults, with a 1 ms step and the SAP contact solver (physics mode)."""
    return MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap")


@dc.dataclass
class SimulationConfig:
    #: "kinematic": poses come from planner-side systems; "physics": objects are free bodies.
    object_mode: str = "kinematic"
    #: The discrete MultibodyPlant of physics mode (Drake's config; ``AddMultibodyPlant``).
    plant: MultibodyPlantConfig = dc.field(default_factory=_default_plant)
    publish_period: float = 1 / 30  # s, Meshcat recording rate


@dc.dataclass
class Scenario:
    name: str = ""
    description: str = ""
    robot: RobotConfig = dc.field(default_factory=RobotConfig)
    furniture: list[FurnitureConfig] = dc.field(default_factory=list)
    objects: list[ObjectConfig] = dc.field(default_factory=list)
    obstacles: list[ObstacleConfig] = dc.field(default_factory=list)
    camera: SceneCamera | None = None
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
        raw = yaml.load(text, Loader=_TaggedLoader)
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
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text, allow_yaml_with_no_schema=False)
    except (RuntimeError, TypeError, ValueError) as exc:  # what the structure check let through
        raise InputError(f"{where}: {str(exc).splitlines()[0]}") from None
    check_values(scenario, where)
    return scenario


@dc.dataclass(frozen=True)
class _Tagged:
    """A YAML node with a tag (``!FovDegrees {y: 45}``): Drake's way to pick a variant."""

    tag: str
    value: typing.Any


class _TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, keeping ``!Tag`` nodes as :class:`_Tagged` values."""


def _construct_tagged(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> _Tagged:
    if isinstance(node, yaml.MappingNode):
        value = loader.construct_mapping(node, deep=True)
    elif isinstance(node, yaml.SequenceNode):
        value = loader.construct_sequence(node, deep=True)
    else:
        value = loader.construct_scalar(node)
    return _Tagged(suffix, value)


_TaggedLoader.add_multi_constructor("!", _construct_tagged)


def _schema_fields(schema: typing.Any) -> dict[str, typing.Any] | None:
    """Field name -> type of a dataclass or of a Drake config type (its ``__fields__``), else None."""
    if dc.is_dataclass(schema):
        return typing.get_type_hints(schema)
    fields = getattr(schema, "__fields__", None)
    if isinstance(schema, type) and isinstance(fields, tuple):
        return {f.name: f.type for f in fields}
    return None


def check_structure(value: typing.Any, schema: typing.Any, path: str) -> None:
    """Check raw YAML data against a schema (our dataclasses and Drake's config types);
    errors name the field path."""
    origin = typing.get_origin(schema)
    if origin in (typing.Union, types.UnionType):
        options = [t for t in typing.get_args(schema) if t is not type(None)]
        if value is None and len(options) < len(typing.get_args(schema)):
            return
        if isinstance(value, _Tagged):
            chosen = [t for t in options if getattr(t, "__name__", "") == value.tag]
            if not chosen:
                names = ", ".join(f"!{getattr(t, '__name__', t)}" for t in options
                                  if _schema_fields(t) is not None)
                raise InputError(f"{path}: unknown tag !{value.tag} (choose from {names})")
            check_structure(value.value, chosen[0], path)
            return
        # untagged: Drake takes the first alternative; a plain value may also match a primitive one
        plain = [t for t in options if t in (float, int, str, bool, np.ndarray)]
        schema = options[0]
        if not isinstance(value, dict) and plain:
            schema = plain[0]
        origin = typing.get_origin(schema)
    if isinstance(value, _Tagged):
        raise InputError(f"{path}: unexpected tag !{value.tag}")
    fields = _schema_fields(schema)
    if fields is not None:
        if not isinstance(value, dict):
            raise InputError(f"{path or 'scenario'}: expected a mapping of {_fields(fields)}, got {value!r}")
        for key, item in value.items():
            if key not in fields:
                where = f"{path}: unknown field" if path else "unknown field"
                raise InputError(f"{where} {key!r} (fields: {_fields(fields)})")
            check_structure(item, fields[key], f"{path}.{key}" if path else key)
    elif origin is list or schema is np.ndarray:
        if not isinstance(value, list):
            raise InputError(f"{path}: expected a list, got {value!r}")
        item_type = typing.get_args(schema)[0] if origin is list else float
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


def _fields(fields: dict[str, typing.Any]) -> str:
    return ", ".join(fields)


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
        _check_camera(s.camera, where)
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
    plant = s.simulation.plant
    positive(plant.time_step, "simulation.plant.time_step")
    for field, value, choices in (
        ("discrete_contact_approximation", plant.discrete_contact_approximation, DISCRETE_APPROXIMATIONS),
        ("contact_model", plant.contact_model, CONTACT_MODELS),
    ):
        if value not in choices:
            raise InputError(f"{where}: simulation.plant.{field}: must be one of {', '.join(choices)},"
                             f" got {value!r}")
    positive(s.simulation.publish_period, "simulation.publish_period")
    if s.simulation.object_mode not in ("kinematic", "physics"):
        raise InputError(
            f"{where}: simulation.object_mode: must be kinematic or physics, got {s.simulation.object_mode!r}"
        )


#: MultibodyPlantConfig values Drake accepts ("" for the approximation: Drake's default solver).
DISCRETE_APPROXIMATIONS = ("", "tamsi", "sap", "similar", "lagged")


CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")


def _check_camera(camera: SceneCamera, where: str) -> None:
    """One-line errors for the camera values the station and the planners rely on."""
    c = camera.config
    field = f"{where}: camera.config"
    for name, value in (("width", c.width), ("height", c.height)):
        if not value > 0:
            raise InputError(f"{field}.{name}: must be > 0, got {value}")
    focal = c.focal
    if isinstance(focal, CameraConfig.FovDegrees):
        given = [(k, v) for k, v in (("x", focal.x), ("y", focal.y)) if v is not None]
        if not given:
            raise InputError(f"{field}.focal: give x or y (degrees)")
        for k, v in given:
            if not 0 < v < 180:
                raise InputError(f"{field}.focal.{k}: must be in (0, 180) degrees, got {v}")
    else:
        for k, v in (("x", focal.x), ("y", focal.y)):
            if v is not None and not v > 0:
                raise InputError(f"{field}.focal.{k}: must be > 0 (pixels), got {v}")
    if c.X_PB.base_frame not in (None, "world", "WorldBody"):
        raise InputError(f"{field}.X_PB.base_frame: the scene camera is posed in the world,"
                         f" got {c.X_PB.base_frame!r}")
    try:
        p_WC = c.X_PB.GetDeterministicValue().translation()
    except RuntimeError:
        raise InputError(f"{field}.X_PB: must be deterministic (no random distributions)") from None
    renderer = c.renderer_class
    if not (isinstance(renderer, RenderEngineVtkParams) or renderer in ("", "RenderEngineVtk")):
        raise InputError(f"{field}.renderer_class: only VTK renders here (headless), got {renderer!r}")
    if camera.look_at is not None:
        if len(camera.look_at) != 3:
            raise InputError(f"{where}: camera.look_at: expected 3 numbers, got {len(camera.look_at)}")
        d = [a - b for a, b in zip(camera.look_at, p_WC, strict=True)]
        if math.hypot(d[0], d[1]) < 1e-6:
            raise InputError(f"{where}: camera.look_at: must not be straight above or below the camera")
