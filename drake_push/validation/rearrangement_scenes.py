"""Random rearrangement scenes (thesis ch. 4's benchmark): a goal object to bring into the hand,
among 2-7 other objects on a table or a cabinet shelf in front of the WAM, some of them in the
corridor between the robot and the goal (so that most scenes need rearranging), some of them
ungraspable or unliftable (``large_box``, ``dumbbell``), all under one of three pose-uncertainty
levels. Every scene is seeded (same seed, same scene) and built as a scenario file would be:
plain data, written as YAML text, read back by :func:`drake_push.scenario.schema.loads_scenario`
and resolved by :func:`drake_push.scenario.resolve.build_world` (which rejects interpenetration).

:func:`random_set` is the benchmark's random set (seeds and their parameters, cycling the
furniture and the uncertainty levels); :func:`table_4_1_seeds` the five table scenes of Table 4.1
(one per graspable goal type, no pose uncertainty and no heavy objects, where both the pushing and
the pick-and-place planner should find plans).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from drake_push.core.errors import InputError
from drake_push.core.objects import furniture_type, object_type
from drake_push.core.uncertainty import sigma_level
from drake_push.core.world import WorldModel, place
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import Scenario, dumps_scenario, loads_scenario

#: Pose uncertainty levels: "none"; "sigma2": the thesis' level 2 (ch. 2, Table 2.1: 0.005 m,
#: 0.034 rad); "2cm": Fig. 4.8's high uncertainty (0.02 m, 0.05 rad).
UNCERTAINTY_LEVELS = ("none", "sigma2", "2cm")
#: Pose samples per object under the sigma levels (fewer than ch. 2's 30: a scene has up to
#: 8 objects, each an uncertainty volume).
UNCERTAINTY_SAMPLES = 10

#: Furniture kinds: the library table, or a cabinet's shelf (both within the WAM's reach).
FURNITURE_KINDS = ("table", "shelf")

#: Goal object types (graspable; Table 4.1 uses one scene per type) and the small obstacles' types.
GOAL_TYPES = ("soda_can", "juice_bottle", "poptart_box", "salt_shaker", "battery_pack")
SMALL_TYPES = GOAL_TYPES
#: Ungraspable or unliftable obstacles (the "heavy" ones).
HEAVY_TYPES = ("large_box", "dumbbell")

#: Objects in a scene, the goal included (inclusive range), and heavy obstacles among them.
N_OBJECTS = (3, 8)
N_HEAVY = (0, 2)
#: At most this many objects, and heavy ones, on the cabinet's shelf (0.45 x 0.8 m: more do not fit
#: with room between them).
MAX_ON_SHELF = 5
MAX_HEAVY_ON_SHELF = 1

#: Margin (m) every footprint keeps inside its support's region, and the least gap (m) between
#: two objects' outlines (room for a finger).
EDGE_MARGIN = 0.05
MIN_GAP = 0.03

#: How far short of the goal's centre (m) the corridor's objects stand at most (room for the hand
#: to come down between them and the goal).
GOAL_STANDOFF = 0.12

#: Half-width (m) of the corridor from the robot towards the goal in which half of the other
#: objects are drawn (about a hand's half-width plus an object's radius).
CORRIDOR_HALF_WIDTH = 0.10

#: Per furniture kind: the furniture (type and x of its centre, m; centred at y = 0, facing the
#: robot), the support objects stand on, the robot base's height (m; the base at x = y = 0), the
#: box (x0, x1, y0, y1; m) the goal's position is drawn in, the box every object's position is
#: drawn in (both within the arm's reach at push height: checked by IK for the forward push
#: pose), and the scene camera (position, look-at point; m).
FURNITURE: dict[str, dict] = {
    "table": {"type": "table", "x": 0.85, "support": "table/top", "base_z": 0.60,
              "goal_box": (0.78, 0.95, -0.20, 0.20), "object_box": (0.55, 0.98, -0.35, 0.35),
              "camera": ([0.1, 0.0, 1.6], [0.85, 0.0, 0.73])},
    "shelf": {"type": "cabinet", "x": 0.85, "support": "cabinet/shelf", "base_z": 0.45,
              "goal_box": (0.86, 0.93, -0.12, 0.12), "object_box": (0.675, 1.025, -0.35, 0.35),
              "camera": ([0.0, 0.20, 1.05], [0.85, 0.0, 0.58])},
}

#: Tries per object placement, and whole-scene restarts (with fresh draws) when one runs out.
PLACE_TRIES = 300
SCENE_RESTARTS = 40


def scene_params(seed: int) -> dict:
    """The parameters a seed draws when a caller gives none: furniture, object and heavy counts,
    uncertainty level, goal object type."""
    rng = np.random.default_rng([seed, 0])
    furniture = FURNITURE_KINDS[int(rng.integers(len(FURNITURE_KINDS)))]
    n_objects = int(rng.integers(N_OBJECTS[0], N_OBJECTS[1] + 1))
    top = N_HEAVY[1]
    if furniture == "shelf":
        n_objects, top = min(n_objects, MAX_ON_SHELF), MAX_HEAVY_ON_SHELF
    return {
        "furniture": furniture,
        "n_objects": n_objects,
        "n_heavy": int(rng.integers(N_HEAVY[0], min(top, n_objects - 1) + 1)),
        "uncertainty": UNCERTAINTY_LEVELS[int(rng.integers(len(UNCERTAINTY_LEVELS)))],
        "goal_type": GOAL_TYPES[int(rng.integers(len(GOAL_TYPES)))],
    }


def _uncertainty(level: str) -> dict:
    if level == "none":
        return {"sigma_xy": 0.0, "sigma_theta": 0.0, "samples": 1}
    if level == "sigma2":
        s = sigma_level(2)
        return {"sigma_xy": s.sigma_xy, "sigma_theta": s.sigma_theta, "samples": UNCERTAINTY_SAMPLES}
    return {"sigma_xy": 0.02, "sigma_theta": 0.05, "samples": UNCERTAINTY_SAMPLES}


def _region(kind: str) -> shapely.Geometry:
    """The support's region in the world, shrunk by the edge margin (furniture at (x, 0, 0))."""
    spec = FURNITURE[kind]
    ftype = furniture_type(spec["type"])
    name = spec["support"].split("/", 1)[1]
    sup = next(s for s in ftype.supports if s.name == name)
    return place(sup.polygon(), np.array([spec["x"], 0.0, 0.0])).buffer(-EDGE_MARGIN)


def _check(name: str, value, choices) -> None:
    if value not in choices:
        raise InputError(f"random rearrangement scene: {name} must be one of {', '.join(map(str, choices))},"
                         f" got {value!r}")


def scene_dict(seed: int, *, furniture: str | None = None, n_objects: int | None = None,
               n_heavy: int | None = None, uncertainty: str | None = None, goal_type: str | None = None
               ) -> dict:
    """The scenario (YAML-ready plain data) of random scene ``seed``; parameters left None are
    drawn from the seed (:func:`scene_params`)."""
    drawn = scene_params(seed)
    furniture = drawn["furniture"] if furniture is None else furniture
    n_objects = drawn["n_objects"] if n_objects is None else n_objects
    uncertainty = drawn["uncertainty"] if uncertainty is None else uncertainty
    goal_type = drawn["goal_type"] if goal_type is None else goal_type
    if n_heavy is None:
        n_heavy = min(drawn["n_heavy"], n_objects - 1)
    _check("furniture", furniture, FURNITURE_KINDS)
    _check("uncertainty", uncertainty, UNCERTAINTY_LEVELS)
    _check("goal_type", goal_type, GOAL_TYPES)
    _check("n_objects", n_objects, range(N_OBJECTS[0], N_OBJECTS[1] + 1))
    _check("n_heavy", n_heavy, range(N_HEAVY[0], min(N_HEAVY[1], n_objects - 1) + 1))
    spec = FURNITURE[furniture]
    for attempt in range(SCENE_RESTARTS):
        rng = np.random.default_rng([seed, 1, attempt])
        objects = _place_objects(rng, furniture, n_objects, n_heavy, goal_type)
        if objects is not None:
            break
    else:
        raise InputError(f"random rearrangement scene {seed}: could not place {n_objects} objects"
                         f" ({n_heavy} heavy) on the {furniture} in {SCENE_RESTARTS} tries")
    u = _uncertainty(uncertainty)
    cam, look = spec["camera"]
    return {
        "name": f"rearrange_{furniture}_{seed:04d}",
        "description": f"random rearrangement scene {seed}: a {goal_type} to grasp on the {furniture}"
                       f" among {n_objects - 1} objects ({n_heavy} heavy), uncertainty {uncertainty}",
        "robot": {"base": {"xyz": [0.0, 0.0, spec["base_z"]], "rpy_deg": [0, 0, 0]}},
        "furniture": [{"name": spec["support"].split("/")[0], "type": spec["type"],
                       "pose": {"x": spec["x"], "y": 0.0, "theta_deg": 0}}],
        "objects": [{"name": name, "type": kind, "support": spec["support"],
                     "pose": {"x": round(float(p[0]), 4), "y": round(float(p[1]), 4),
                              "theta_deg": round(float(np.degrees(p[2])), 2)},
                     "uncertainty": dict(u)} for name, kind, p in objects],
        "camera": {"config": {"X_PB": {"translation": cam}}, "look_at": look},
        "task": {"rearrange": {"goal_object": "goal", "goal": "in_hand"}},
    }


def _place_objects(rng: np.random.Generator, furniture: str, n_objects: int, n_heavy: int, goal_type: str
                   ) -> list[tuple[str, str, np.ndarray]] | None:
    """(name, type, pose) of every object, the goal first, or None where a placement ran out of
    tries. Heavy objects are placed before the small ones (they are the hardest to fit); every
    other object goes to the corridor between the robot and the goal."""
    spec = FURNITURE[furniture]
    region = _region(furniture)
    kinds = [goal_type] + [str(rng.choice(HEAVY_TYPES)) for _ in range(n_heavy)]
    kinds += [str(rng.choice(SMALL_TYPES)) for _ in range(n_objects - 1 - n_heavy)]
    placed: list[shapely.Geometry] = []
    out: list[tuple[str, str, np.ndarray]] = []
    goal_xy = None
    for k, kind in enumerate(kinds):
        section = object_type(kind).section()
        in_corridor = k > 0 and k % 2 == 1
        for _ in range(PLACE_TRIES):
            theta = rng.uniform(-math.pi, math.pi)
            if k == 0:
                x0, x1, y0, y1 = spec["goal_box"]
                xy = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
            elif in_corridor:  # along the line from the base to the goal, short of the goal
                d = np.hypot(*goal_xy)
                u = goal_xy / d
                s = rng.uniform(spec["object_box"][0] / max(u[0], 1e-6), d - GOAL_STANDOFF)
                xy = s * u + rng.uniform(-CORRIDOR_HALF_WIDTH, CORRIDOR_HALF_WIDTH) * np.array([-u[1], u[0]])
            else:
                x0, x1, y0, y1 = spec["object_box"]
                xy = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
            pose = np.array([xy[0], xy[1], theta])
            fp = place(section, pose)
            if not region.covers(fp) or any(fp.distance(q) < MIN_GAP for q in placed):
                continue
            x0, x1, y0, y1 = spec["object_box"]
            if not (x0 <= xy[0] <= x1 and y0 <= xy[1] <= y1):
                continue
            break
        else:
            return None
        placed.append(fp)
        if k == 0:
            goal_xy = xy
        out.append(("goal" if k == 0 else f"{kind}_{k}", kind, pose))
    return out


def random_rearrangement_scenario(seed: int, *, furniture: str | None = None, n_objects: int | None = None,
                                  n_heavy: int | None = None, uncertainty: str | None = None,
                                  goal_type: str | None = None) -> Scenario:
    """Random scene ``seed`` as a checked :class:`Scenario` (through the YAML loader). Parameters
    left None are drawn from the seed: furniture one of :data:`FURNITURE_KINDS`, ``n_objects``
    (goal included) in :data:`N_OBJECTS`, ``n_heavy`` in :data:`N_HEAVY`, uncertainty one of
    :data:`UNCERTAINTY_LEVELS`, the goal's type one of :data:`GOAL_TYPES`."""
    data = scene_dict(seed, furniture=furniture, n_objects=n_objects, n_heavy=n_heavy,
                      uncertainty=uncertainty, goal_type=goal_type)
    return loads_scenario(dumps_scenario(data), where=f"{data['name']}.yaml")


def random_rearrangement_world(seed: int, **kw) -> WorldModel:
    """The resolved world of :func:`random_rearrangement_scenario` (same keywords)."""
    scenario = random_rearrangement_scenario(seed, **kw)
    return build_world(scenario, f"{scenario.name}.yaml")


def random_set(n: int = 100, seed0: int = 0) -> list[tuple[int, dict]]:
    """The benchmark's random set: (seed, parameters) of ``n`` scenes, seeds ``seed0``...; the
    furniture alternates table / shelf and the uncertainty level cycles every two scenes (so
    every six scenes hold each pair), the object and heavy counts and the goal type are drawn
    from the seed. ``random_rearrangement_scenario(seed, **params)`` builds one."""
    out = []
    for k in range(n):
        seed = seed0 + k
        drawn = scene_params(seed)
        furniture = FURNITURE_KINDS[k % len(FURNITURE_KINDS)]
        n_objects = min(drawn["n_objects"], MAX_ON_SHELF) if furniture == "shelf" else drawn["n_objects"]
        n_heavy = min(drawn["n_heavy"], n_objects - 1, MAX_HEAVY_ON_SHELF if furniture == "shelf" else 9)
        out.append((seed, {"furniture": furniture, "n_objects": n_objects, "n_heavy": n_heavy,
                           "uncertainty": UNCERTAINTY_LEVELS[(k // 2) % len(UNCERTAINTY_LEVELS)],
                           "goal_type": drawn["goal_type"]}))
    return out


#: Table 4.1's scenes, one per goal type in :data:`GOAL_TYPES` order: per type, the first seed
#: whose drawn parameters are a table, no uncertainty and no heavy object *and* whose scene both
#: planners plan (the thesis' Table 4.1 averages scenes where both do). Chosen by planning the
#: candidates in seed order with both planners (20 s budget): soda can 117, 405 and 465 and pop-tart
#: box 120 plan with neither, so 535 and 168 stand in for them.
TABLE_4_1_SEEDS = (535, 38, 168, 81, 27)


def table_4_1_seeds() -> list[int]:
    """Seeds of Table 4.1's five random table scenes (:data:`TABLE_4_1_SEEDS`), built with
    ``random_rearrangement_scenario(seed)``."""
    return list(TABLE_4_1_SEEDS)
