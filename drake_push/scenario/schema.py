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
import re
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
from drake_push.core.inputs import MAX_DEPTH, MAX_FILE_BYTES, as_finite_float, check_range, excerpt, read_text
from drake_push.core.robot_facts import WAM_POSITION_LOWER, WAM_POSITION_UPPER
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
    #: A ``drake-push calibrate pushes`` file (relative to the scenario's folder) replacing the
    #: object type's pressure kinds, mu_c range (and its own calibration) in the planners.
    calibration: str | None = None


@dc.dataclass
class ObstacleConfig:
    """An immovable box (a wall, a heavy appliance), yawed about z."""

    name: str = ""
    size: list[float] = dc.field(default_factory=lambda: [0.1, 0.1, 0.1])
    center: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    yaw_deg: float = 0.0


#: Goals of a rearrangement task (``task.rearrange.goal``).
REARRANGE_GOALS = ("in_hand", "pose")
#: Action libraries (thesis 4.3.2): push-grasp, sweep, pick-up and GoTo; or pick-up (no push) and GoTo.
REARRANGE_PLANNERS = ("pushing", "pick_and_place")
#: GoTo planners: an RRT allowed through any movable object, or minimum constraint removal.
REARRANGE_GOTOS = ("rrt", "mcr")


@dc.dataclass
class RearrangeTask:
    """Rearrangement planning (thesis ch. 4): bring ``goal_object`` into the hand or to a pose,
    moving whatever is in the way. The geometric checks of the goal pose (on a support, clear of
    furniture and immovable obstacles) need the resolved world: see
    :mod:`drake_push.scenario.rearrangement`."""

    goal_object: str = ""  # the object to bring to its goal
    goal: str = "in_hand"  # one of REARRANGE_GOALS
    goal_pose: PlanarPose | None = None  # with goal "pose": where (x, y in m, theta in deg)
    #: "FURNITURE/SUPPORT" of the goal pose; may be left out where unambiguous.
    goal_support: str | None = None
    goal_tolerance: float = 0.03  # m: the goal region's radius around goal_pose
    planner: str = "pushing"  # one of REARRANGE_PLANNERS
    goto: str = "rrt"  # one of REARRANGE_GOTOS


@dc.dataclass
class TaskConfig:
    #: Which demo ``drake-push demo`` runs (see drake_push.demos.DEMOS); None: inferred
    #: from the task (grasp_target -> push_grasp, push -> straight_push).
    demo: str | None = None
    push: PushTask | None = None
    grasp_target: str | None = None
    search_target: str | None = None
    rearrange: RearrangeTask | None = None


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
    text = read_text(path, "scenario")
    return loads_scenario(text, where=path.name)


def loads_scenario(text: str, where: str = "<scenario>") -> Scenario:
    """Like :func:`load_scenario`, from a YAML string."""
    if len(text) > MAX_FILE_BYTES:
        raise InputError(f"{where}: scenario too large ({len(text)} characters, at most {MAX_FILE_BYTES})")
    try:
        _check_events(text, where)
        raw = yaml.load(text, Loader=_TaggedLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{where}: not valid YAML{at}: {_clip(problem)}") from None
    except RecursionError:
        raise InputError(f"{where}: nested too deeply") from None
    if raw is None:
        raise InputError(f"{where}: empty scenario (no top-level mapping of fields:"
                         f" {_fields(_SCENARIO_FIELDS)})")
    if not isinstance(raw, dict):
        raise InputError(f"{where}: the top level must be a mapping of fields ({_fields(_SCENARIO_FIELDS)}),"
                         f" got {_kind(raw)}")
    try:
        check_structure(raw, Scenario, "")
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text, allow_yaml_with_no_schema=False)
    except (RuntimeError, TypeError, ValueError, OverflowError) as exc:  # past the structure check
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{where}: {_clip(first, 200)}") from None
    check_values(scenario, where)
    return scenario


class _NoAliasDumper(yaml.SafeDumper):
    """PyYAML's safe dumper, writing a value shared by two fields twice (the loader refuses aliases)."""

    def ignore_aliases(self, data: typing.Any) -> bool:
        return True


def dumps_scenario(data: dict) -> str:
    """YAML text of a scenario given as plain data (what the scene generators write); no aliases."""
    return yaml.dump(data, Dumper=_NoAliasDumper, sort_keys=False)


def _check_events(text: str, where: str) -> None:
    """Before anything is built: no aliases (``*name``: a tiny file could expand to gigabytes),
    nesting at most :data:`MAX_DEPTH` deep (PyYAML's parser is iterative, its composer is not)."""
    depth = 0
    for event in yaml.parse(text, Loader=_TaggedLoader):
        if isinstance(event, yaml.AliasEvent):
            line = event.start_mark.line + 1 if event.start_mark else "?"
            raise InputError(f"{where}: line {line}: YAML aliases (*{_clip(event.anchor, 20)}) are not"
                             " allowed in a scenario; repeat the value")
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                line = event.start_mark.line + 1 if event.start_mark else "?"
                raise InputError(f"{where}: line {line}: nested more than {MAX_DEPTH} levels deep")
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _clip(text: str, limit: int = 80) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(value: typing.Any) -> str:
    """What a raw YAML value is, in words, with at most a short excerpt of it."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)} items"
    if isinstance(value, str):
        return f"a string ({excerpt(value)})" if len(value) <= 40 else f"a string of {len(value)} characters"
    return excerpt(value)


@dc.dataclass(frozen=True)
class _Tagged:
    """A YAML node with a tag (``!FovDegrees {y: 45}``): Drake's way to pick a variant."""

    tag: str
    value: typing.Any


class _TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, keeping ``!Tag`` nodes as :class:`_Tagged` values and refusing
    duplicate keys (which would otherwise silently keep the last)."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            seen: set = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: PyYAML's own error says so
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {excerpt(key)}", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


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
    vector_size = None
    if origin in (typing.Union, types.UnionType):
        options = [t for t in typing.get_args(schema) if t is not type(None)]
        if value is None and len(options) < len(typing.get_args(schema)):
            return
        if isinstance(value, _Tagged):
            chosen = [t for t in options if getattr(t, "__name__", "") == value.tag]
            if not chosen:
                names = ", ".join(f"!{getattr(t, '__name__', t)}" for t in options
                                  if _schema_fields(t) is not None)
                raise InputError(f"{path}: unknown tag !{_clip(value.tag, 40)} (choose from {names})")
            check_structure(value.value, chosen[0], path)
            return
        # untagged: Drake takes the first alternative; a plain value may also match a primitive one
        plain = [t for t in options if t in (float, int, str, bool, np.ndarray)]
        sizes = {int(m.group(1)) for t in options
                 if (m := re.search(r"Vector.?(\d+)", getattr(t, "__name__", "")))}
        vector_size = sizes.pop() if len(sizes) == 1 else None
        schema = options[0]
        if not isinstance(value, dict) and plain:
            schema = plain[0]
        origin = typing.get_origin(schema)
    if isinstance(value, _Tagged):
        raise InputError(f"{path}: unexpected tag !{_clip(value.tag, 40)}")
    fields = _schema_fields(schema)
    if fields is not None:
        if not isinstance(value, dict):
            raise InputError(f"{path or 'scenario'}: expected a mapping of {_fields(fields)},"
                             f" got {_kind(value)}")
        for key, item in value.items():
            if key not in fields:
                where = f"{path}: unknown field" if path else "unknown field"
                raise InputError(f"{where} {excerpt(key)} (fields: {_fields(fields)})")
            sub = f"{path}.{key}" if path else key
            n = _LENGTHS.get((schema, key))
            if n is not None and isinstance(item, list) and len(item) != n:
                raise InputError(f"{sub}: expected {n} numbers, got {len(item)}")
            check_structure(item, fields[key], sub)
    elif origin is list or schema is np.ndarray:
        if not isinstance(value, list):
            raise InputError(f"{path}: expected a list, got {_kind(value)}")
        if vector_size is not None and len(value) != vector_size:
            raise InputError(f"{path}: expected {vector_size} numbers, got {len(value)}")
        item_type = typing.get_args(schema)[0] if origin is list else float
        for i, item in enumerate(value):
            check_structure(item, item_type, f"{path}[{i}]")
    elif origin is dict:
        if not isinstance(value, dict):
            raise InputError(f"{path}: expected a mapping, got {_kind(value)}")
        _, item_type = typing.get_args(schema)
        for key, item in value.items():
            check_structure(item, item_type, f"{path}.{_clip(key, 40)}")
    elif schema is float:
        if isinstance(value, str) and _YAML12_FLOAT.fullmatch(value):  # 1.0e6: Drake reads a number
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{path}: expected a number, got {_kind(value)}")
        as_finite_float(value, path)
    elif schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{path}: expected an integer, got {_kind(value)}")
        if not -(2**31) <= value < 2**31:  # Drake's config ints are C++ ints
            raise InputError(f"{path}: integer out of range, got {excerpt(value)}")
    elif schema is bool:
        if not isinstance(value, bool):
            raise InputError(f"{path}: expected true or false, got {_kind(value)}")
    elif schema is str and not isinstance(value, str):
        raise InputError(f"{path}: expected a string, got {_kind(value)}")
    elif schema is str and len(value) > MAX_STRING:
        raise InputError(f"{path}: string of {len(value)} characters, at most {MAX_STRING}")


def _fields(fields: dict[str, typing.Any]) -> str:
    return ", ".join(fields)


#: Lists of a fixed length, checked before anything is built: (schema, field) -> length.
_LENGTHS: dict[tuple[typing.Any, str], int] = {
    (Pose3, "xyz"): 3, (Pose3, "rpy_deg"): 3, (RobotConfig, "initial_arm_q"): 7,
    (ObstacleConfig, "size"): 3, (ObstacleConfig, "center"): 3, (SceneCamera, "look_at"): 3,
}

#: Longest string accepted anywhere in a scenario (descriptions).
MAX_STRING = 4096

#: Longest type, support or demo name (no real one is half as long).
MAX_IDENTIFIER = 64

_SCENARIO_FIELDS = {f.name: f.type for f in dc.fields(Scenario)}

#: The documented range of every number in a scenario: field -> (low, high, unit), both ends
#: inclusive unless the field is in :data:`OPEN_LOW`. Positions are within a room (100 m of the
#: origin), angles within two turns; the rest are physical or practical limits of the station.
RANGES: dict[str, tuple[float, float, str]] = {
    "position": (-100.0, 100.0, "m"),
    "angle_deg": (-720.0, 720.0, "deg"),
    "uncertainty.sigma_xy": (0.0, 0.5, "m"),
    "uncertainty.sigma_theta": (0.0, math.pi, "rad"),
    "uncertainty.samples": (1, 10_000, ""),
    "obstacle.size": (0.0, 100.0, "m"),
    "camera.size": (16, 4096, "px"),
    "camera.focal_px": (0.0, 1e5, "px"),
    "camera.range": (0.0, 1000.0, "m"),
    "task.push.distance": (0.0, 2.0, "m"),
    "task.push.standoff": (0.0, 1.0, "m"),
    "task.push.height": (0.0, 0.5, "m"),
    "task.push.speed": (0.01, 1.0, "m/s"),
    "task.rearrange.goal_tolerance": (0.0, 0.5, "m"),
    "simulation.plant.time_step": (1e-4, 0.01, "s"),
    "simulation.plant.penetration_allowance": (1e-6, 0.1, "m"),
    "simulation.plant.stiction_tolerance": (1e-7, 0.1, "m/s"),
    "simulation.plant.sap_near_rigid_threshold": (0.0, 1.0, ""),
    "simulation.publish_period": (1e-3, 1.0, "s"),
}

#: Fields whose low end is open (``(0, 2]``: zero itself is out of range).
OPEN_LOW = {"obstacle.size", "camera.focal_px", "camera.range", "task.push.distance", "task.push.height",
            "task.rearrange.goal_tolerance"}


def check_number(value: typing.Any, field: str, kind: str) -> None:
    """InputError (``field: must be in [lo, hi] unit, got value``) unless ``value`` is in
    ``RANGES[kind]``."""
    lo, hi, unit = RANGES[kind]
    check_range(value, field, lo, hi, unit=unit, lo_open=kind in OPEN_LOW)


def check_values(s: Scenario, where: str) -> None:
    """Checks on single values that need no geometry: ranges, sizes, counts, names, enums."""
    try:
        _check_values(s, where)
    except InputError as exc:
        message = str(exc)
        raise InputError(message if message.startswith(f"{where}: ") else f"{where}: {message}") from None


def _check_values(s: Scenario, where: str) -> None:
    def length(values: list, n: int, field: str) -> None:
        if len(values) != n:
            raise InputError(f"{field}: expected {n} numbers, got {len(values)}")

    def pose3(pose: Pose3, field: str) -> None:
        length(pose.xyz, 3, f"{field}.xyz")
        length(pose.rpy_deg, 3, f"{field}.rpy_deg")
        for i, v in enumerate(pose.xyz):
            check_number(v, f"{field}.xyz[{i}]", "position")
        for i, v in enumerate(pose.rpy_deg):
            check_number(v, f"{field}.rpy_deg[{i}]", "angle_deg")

    def planar(pose: PlanarPose, field: str) -> None:
        check_number(pose.x, f"{field}.x", "position")
        check_number(pose.y, f"{field}.y", "position")
        check_number(pose.theta_deg, f"{field}.theta_deg", "angle_deg")

    pose3(s.robot.base, "robot.base")
    if s.robot.initial_arm_q is not None:
        length(s.robot.initial_arm_q, 7, "robot.initial_arm_q")
        for i, (q, lo, hi) in enumerate(zip(s.robot.initial_arm_q, WAM_POSITION_LOWER, WAM_POSITION_UPPER,
                                            strict=True)):
            check_range(q, f"robot.initial_arm_q[{i}]", float(lo), float(hi),
                        unit="rad (the WAM's joint limits)")
    names: dict[str, str] = {}
    for group, items in (("furniture", s.furniture), ("objects", s.objects), ("obstacles", s.obstacles)):
        for i, item in enumerate(items):
            field = f"{group}[{i}].name"
            if not item.name or not _NAME.fullmatch(item.name):
                raise InputError(f"{field}: names must be non-empty [A-Za-z0-9_], at most 64 characters,"
                                 f" got {excerpt(item.name)}")
            if item.name in names:
                raise InputError(f"{field}: {item.name!r} already names {names[item.name]}")
            names[item.name] = field
    identifiers = [(f"furniture[{i}].type", f.type) for i, f in enumerate(s.furniture)]
    identifiers += [(f"objects[{i}].type", o.type) for i, o in enumerate(s.objects)]
    identifiers += [(f"objects[{i}].support", o.support) for i, o in enumerate(s.objects)]
    identifiers += [("task.demo", s.task.demo)]
    if s.task.rearrange is not None:
        identifiers += [(f"task.rearrange.{k}", getattr(s.task.rearrange, k))
                        for k in ("goal_object", "goal", "goal_support", "planner", "goto")]
    for field, value in identifiers:  # names of types, supports, demos: echoed in later messages
        if value is not None and len(value) > MAX_IDENTIFIER:
            raise InputError(f"{field}: at most {MAX_IDENTIFIER} characters, got {excerpt(value)}")
    for i, f in enumerate(s.furniture):
        planar(f.pose, f"furniture[{i}].pose")
    for i, o in enumerate(s.objects):
        planar(o.pose, f"objects[{i}].pose")
        if o.z is not None:
            check_number(o.z, f"objects[{i}].z", "position")
        u = o.uncertainty
        if u.sigma_xy < 0 or u.sigma_theta < 0:
            raise InputError(f"objects[{i}].uncertainty: sigmas must be >= 0")
        check_number(u.sigma_xy, f"objects[{i}].uncertainty.sigma_xy", "uncertainty.sigma_xy")
        check_number(u.sigma_theta, f"objects[{i}].uncertainty.sigma_theta", "uncertainty.sigma_theta")
        check_number(u.samples, f"objects[{i}].uncertainty.samples", "uncertainty.samples")
    for i, ob in enumerate(s.obstacles):
        length(ob.size, 3, f"obstacles[{i}].size")
        length(ob.center, 3, f"obstacles[{i}].center")
        for k, v in enumerate(ob.size):
            check_number(v, f"obstacles[{i}].size[{k}]", "obstacle.size")
        for k, v in enumerate(ob.center):
            check_number(v, f"obstacles[{i}].center[{k}]", "position")
        check_number(ob.yaw_deg, f"obstacles[{i}].yaw_deg", "angle_deg")
    if s.camera is not None:
        _check_camera(s.camera, where)
    t = s.task
    if t.push is not None:
        check_number(t.push.approach_deg, "task.push.approach_deg", "angle_deg")
        for name in ("distance", "standoff", "height", "speed"):
            check_number(getattr(t.push, name), f"task.push.{name}", f"task.push.{name}")
    object_names = {o.name for o in s.objects}
    for field, target in (("task.push.target", t.push.target if t.push else None),
                          ("task.grasp_target", t.grasp_target),
                          ("task.search_target", t.search_target)):
        if target is not None and target not in object_names:
            raise InputError(f"{field}: no object named {excerpt(target)}")
    if t.rearrange is not None:
        _check_rearrange(t.rearrange, object_names)
    plant = s.simulation.plant
    for name in ("time_step", "penetration_allowance", "stiction_tolerance", "sap_near_rigid_threshold"):
        check_number(getattr(plant, name), f"simulation.plant.{name}", f"simulation.plant.{name}")
    if plant.contact_surface_representation not in SURFACE_REPRESENTATIONS:
        raise InputError(f"simulation.plant.contact_surface_representation: must be one of"
                         f" {', '.join(SURFACE_REPRESENTATIONS)},"
                         f" got {excerpt(plant.contact_surface_representation)}")
    for field, value, choices in (
        ("discrete_contact_approximation", plant.discrete_contact_approximation, DISCRETE_APPROXIMATIONS),
        ("contact_model", plant.contact_model, CONTACT_MODELS),
    ):
        if value not in choices:
            raise InputError(f"simulation.plant.{field}: must be one of {', '.join(choices)},"
                             f" got {excerpt(value)}")
    check_number(s.simulation.publish_period, "simulation.publish_period", "simulation.publish_period")
    if s.simulation.object_mode not in ("kinematic", "physics"):
        raise InputError(
            f"simulation.object_mode: must be kinematic or physics, got {excerpt(s.simulation.object_mode)}"
        )


_NAME = re.compile(r"[A-Za-z0-9_]{1,64}")


def _check_rearrange(r: RearrangeTask, object_names: set[str]) -> None:
    """The rearrangement task's names, enums and numbers (its goal pose's geometry is checked
    against the resolved world, in :mod:`drake_push.scenario.rearrangement`)."""
    field = "task.rearrange"
    if r.goal_object not in object_names:
        given = excerpt(r.goal_object) if r.goal_object else "nothing"
        raise InputError(f"{field}.goal_object: no object named {given}"
                         f" (objects: {_clip(', '.join(sorted(object_names)) or 'none', 120)})")
    for name, value, choices in (("goal", r.goal, REARRANGE_GOALS),
                                 ("planner", r.planner, REARRANGE_PLANNERS),
                                 ("goto", r.goto, REARRANGE_GOTOS)):
        if value not in choices:
            raise InputError(f"{field}.{name}: must be one of {', '.join(choices)}, got {excerpt(value)}")
    check_number(r.goal_tolerance, f"{field}.goal_tolerance", "task.rearrange.goal_tolerance")
    if r.goal == "pose":
        if r.goal_pose is None:
            raise InputError(f"{field}.goal_pose: goal 'pose' needs a goal_pose {{x, y, theta_deg}}")
        check_number(r.goal_pose.x, f"{field}.goal_pose.x", "position")
        check_number(r.goal_pose.y, f"{field}.goal_pose.y", "position")
        check_number(r.goal_pose.theta_deg, f"{field}.goal_pose.theta_deg", "angle_deg")
    else:
        for name in ("goal_pose", "goal_support"):
            if getattr(r, name) is not None:
                raise InputError(f"{field}.{name}: only with goal 'pose' (the goal is {r.goal!r})")

#: A number in exponent form without a dot or sign (``1e6``, ``1.0e6``): YAML 1.1 (PyYAML) reads a
#: string, YAML 1.2 (Drake's loader) a number.
_YAML12_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d{1,3}")


#: MultibodyPlantConfig values Drake accepts ("" for the approximation: Drake's default solver).
DISCRETE_APPROXIMATIONS = ("", "tamsi", "sap", "similar", "lagged")


CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")


SURFACE_REPRESENTATIONS = ("polygon", "triangle")


def _check_camera(camera: SceneCamera, where: str) -> None:
    """One-line errors for the camera values the station and the planners rely on."""
    c = camera.config
    field = f"{where}: camera.config"
    for name, value in (("width", c.width), ("height", c.height)):
        check_number(value, f"{field}.{name}", "camera.size")
    for name in ("clipping_near", "clipping_far", "z_near", "z_far"):
        check_number(getattr(c, name), f"{field}.{name}", "camera.range")
    for near, far in (("clipping_near", "clipping_far"), ("z_near", "z_far")):
        if not getattr(c, near) < getattr(c, far):
            raise InputError(f"{field}.{near}: must be less than {far} ({getattr(c, far):g} m),"
                             f" got {getattr(c, near):g}")
    focal = c.focal
    if isinstance(focal, CameraConfig.FovDegrees):
        given = [(k, v) for k, v in (("x", focal.x), ("y", focal.y)) if v is not None]
        if not given:
            raise InputError(f"{field}.focal: give x or y (degrees)")
        for k, v in given:
            if not 0 < v < 180:
                raise InputError(f"{field}.focal.{k}: must be in (0, 180) degrees, got {v}")
    else:
        if focal.x is None and focal.y is None:
            raise InputError(f"{field}.focal: give x or y (pixels)")
        for k, v in (("x", focal.x), ("y", focal.y)):
            if v is not None:
                check_number(v, f"{field}.focal.{k}", "camera.focal_px")
    if c.X_PB.base_frame not in (None, "world", "WorldBody"):
        raise InputError(f"{field}.X_PB.base_frame: the scene camera is posed in the world,"
                         f" got {excerpt(c.X_PB.base_frame)}")
    for name in ("X_PB", "X_BC", "X_BD"):
        try:
            X = getattr(c, name).GetDeterministicValue()
        except RuntimeError:
            raise InputError(f"{field}.{name}: must be deterministic (no random distributions)") from None
        if not np.isfinite(X.GetAsMatrix4()).all():
            raise InputError(f"{field}.{name}: not a finite transform (a zero rotation axis?)")
        if name == "X_PB":
            p_WC = X.translation()
    try:
        c.MakeCameras()  # Drake's own checks: principal point inside the image, ranges, ...
    except RuntimeError as exc:
        problem = " ".join(str(exc).split()).removeprefix("Invalid camera configuration: ")
        raise InputError(f"{field}: {_clip(problem, 160)}") from None
    for i, v in enumerate(p_WC):
        check_number(float(v), f"{field}.X_PB.translation[{i}]", "position")
    renderer = c.renderer_class
    if not (isinstance(renderer, RenderEngineVtkParams) or renderer in ("", "RenderEngineVtk")):
        raise InputError(f"{field}.renderer_class: only VTK renders here (headless), got {excerpt(renderer)}")
    if camera.look_at is not None:
        if len(camera.look_at) != 3:
            raise InputError(f"{where}: camera.look_at: expected 3 numbers, got {len(camera.look_at)}")
        for i, v in enumerate(camera.look_at):
            check_number(v, f"{where}: camera.look_at[{i}]", "position")
        d = [a - b for a, b in zip(camera.look_at, p_WC, strict=True)]
        if math.hypot(d[0], d[1]) < 1e-6:
            raise InputError(f"{where}: camera.look_at: must not be straight above or below the camera")
