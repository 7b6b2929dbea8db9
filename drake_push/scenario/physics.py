"""Physics sanity: refuse a physics run whose time step cannot resolve the scene, before it runs.

A discrete MultibodyPlant step of 0.5 s on the straight-push scene reports a finished push with the
target moved 0 mm (113 mm at 1 ms). Measured on that scene (SAP): with the objects on their plain
bases (point contact) an untouched dumbbell drifted 0.7, 3.5 and 46 mm at 1, 5 and 10 ms (0.1 m/s);
with compliant hydroelastic objects (tried, not kept) the target ended 114 mm away at every step up
to 10 ms, an untouched salt shaker drifted 17 mm at 20 ms and the poses went NaN at 50 ms, and at
1 m/s the target ended 211, 219, 237 and 153 mm away at 0.5, 1, 2 and 5 ms. The range of
``simulation.plant.time_step`` alone cannot say what is too large for a given scene, so the step
is also checked against the scene's two shortest scales (``STEPS`` steps each):

* **time**: the natural time scale of the shortest movable object, ``sqrt(h / g)`` (how fast it rocks
  or tips over; 96 ms for the 90 mm salt shaker): ``time_step <= sqrt(h_min / g) / STEPS``;
* **travel**: the hand, at the scene's push speed (``task.push.speed``, else :data:`HAND_SPEED`), moves
  ``speed * time_step`` per step, and a contact is first seen up to that far inside the object:
  ``speed * time_step <= w_min / STEPS``, ``w_min`` the narrowest movable object's width (its section's
  smallest side; 25 mm for the battery pack).

At the default 1 ms every shipped scene passes with a margin of at least 4.7 (2.4 for the 2 ms of
the ``*_physics.yaml`` files).
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Iterable

import numpy as np

from drake_push.core.errors import InputError
from drake_push.core.objects import ObjectType

#: Steps the plant must take over each of the scene's shortest scales (its time scale, its width).
STEPS = 20

#: Standard gravity (m/s^2), as the plant's.
GRAVITY = 9.81

#: The fastest hand motion of the physics demos when the scenario has no ``task.push`` (m/s): the
#: rearrangement playback's 0.12 m/s hand transits (its pushes are 0.05, the clutter grasp's 0.08).
HAND_SPEED = 0.12


@dc.dataclass(frozen=True)
class StepBound:
    """The largest time step a scene's physics resolves, and the scale that sets it, in words."""

    time_step: float  # s
    why: str


def narrowest_width(otype: ObjectType) -> float:
    """The smallest side of the minimum rotated rectangle of the object's horizontal section (m)."""
    corners = np.asarray(otype.section().minimum_rotated_rectangle.exterior.coords)[:4]
    sides = np.hypot(*(np.roll(corners, -1, axis=0) - corners).T)
    return float(sides.min())


def step_bound(objects: Iterable[tuple[str, ObjectType]], speed: float,
               speed_name: str = "task.push.speed") -> StepBound | None:
    """The largest time step that resolves ``objects`` (name, type) pushed at ``speed`` (m/s):
    the smaller of the time and travel bounds (module docstring). None without objects."""
    objects = list(objects)
    if not objects:
        return None
    short_name, short = min(objects, key=lambda o: o[1].height)
    tau = math.sqrt(short.height / GRAVITY)
    bound = StepBound(tau / STEPS, f"{short_name!r}, {short.height * 1e3:.0f} mm tall, rocks on a time scale"
                                   f" sqrt(h/g) = {tau * 1e3:.0f} ms: {STEPS} steps of it")
    narrow_name, narrow = min(objects, key=lambda o: narrowest_width(o[1]))
    width = narrowest_width(narrow)
    travel = width / STEPS / speed
    if travel < bound.time_step:
        bound = StepBound(travel, f"at {speed_name} {speed:g} m/s the hand must move at most 1/{STEPS} of"
                                  f" the {width * 1e3:.0f} mm-wide {narrow_name!r} per step")
    return bound


def check_physics_step(world, where: str) -> None:
    """InputError naming ``simulation.plant.time_step``, its value and its bound unless the world's
    physics step resolves its movable objects (:func:`step_bound`)."""
    scenario = world.scenario
    push = scenario.task.push
    speed, speed_name = (push.speed, "task.push.speed") if push is not None else (HAND_SPEED, "hand speed")
    bound = step_bound(((o.name, o.type) for o in world.objects.values() if o.movable), speed, speed_name)
    dt = scenario.simulation.plant.time_step
    if bound is not None and dt > bound.time_step:
        raise InputError(f"{where}: simulation.plant.time_step: {dt:g} s is too large for this scene's"
                         f" physics, at most {bound.time_step:.3g} s ({bound.why})")
