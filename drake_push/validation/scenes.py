"""The thesis' random benchmark scenes, written as scenario files: the library table in front of the
WAM (base at (0, 0, 0.6)), a target (alternately juice bottle and soda can) and obstacles drawn from
the same five object types. Here: what every benchmark scene shares, and the clutter scenes of ch. 3
(Table 3.1; ``bench clutter`` and ``validate clutter``: a target and five obstacles uniform in a
0.4 x 0.5 m area). The push-grasp scenes of ch. 2 are in :mod:`drake_push.bench.push_grasp`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drake_push.core.errors import InputError
from drake_push.core.objects import object_type
from drake_push.core.world import OVERLAP_AREA_TOL, place

#: Scenes executed by ``validate clutter``.
N_VALIDATION = 10
#: x of the library table's centre in front of the robot (m).
TABLE_X = 0.85
#: Target types, alternating with the scene index, and the obstacles' types.
TARGET_TYPES = ("juice_bottle", "soda_can")
OBSTACLE_TYPES = ("juice_bottle", "soda_can", "poptart_box", "salt_shaker", "battery_pack")
#: Clutter scenes: objects in all, and the area their centres are drawn in (x0, x1, y0, y1; m).
N_OBJECTS = 6
REGION = (0.70, 1.10, -0.25, 0.25)


def scene_dict(index: int, seed: int = 0, n_objects: int = N_OBJECTS) -> dict:
    """Scenario (a YAML-ready dict) of benchmark scene ``index``."""
    rng = np.random.default_rng([seed, index])
    x0, x1, y0, y1 = REGION
    types = [TARGET_TYPES[index % len(TARGET_TYPES)]]
    types += [str(t) for t in rng.choice(OBSTACLE_TYPES, size=n_objects - 1)]
    placed, objects = [], []
    for k, kind in enumerate(types):
        section = object_type(kind).section()
        for _ in range(1000):
            pose = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)])
            fp = place(section, pose)
            if all(fp.intersection(q).area <= OVERLAP_AREA_TOL and not fp.within(q) for q in placed):
                break
        else:
            raise InputError(f"clutter scene {index}: could not place object {k}")
        placed.append(fp)
        objects.append({"name": "target" if k == 0 else f"obstacle{k}", "type": kind,
                        "pose": {"x": float(pose[0]), "y": float(pose[1]),
                                 "theta_deg": float(np.degrees(pose[2]))}})
    return {
        "name": f"clutter_{index:03d}",
        "description": f"clutter-grasp benchmark scene {index} (seed {seed}): 1 target, "
                       f"{n_objects - 1} obstacles uniform in a 0.4 x 0.5 m area",
        "robot": {"base": {"xyz": [0.0, 0.0, 0.6], "rpy_deg": [0, 0, 0]}},
        "furniture": [{"name": "table", "type": "table", "pose": {"x": TABLE_X, "y": 0.0, "theta_deg": 0}}],
        "objects": objects,
        "task": {"grasp_target": "target"},
    }


def write_scene(index: int, directory: Path, seed: int = 0) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"clutter_{index:03d}.yaml"
    from drake_push.scenario.schema import dumps_scenario  # loads Drake: kept off the CLI's start-up path

    path.write_text(dumps_scenario(scene_dict(index, seed)))
    return path
