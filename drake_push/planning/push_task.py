"""What a straight push is asked to do: the scenario's ``task.push``, and the straight-push planner's
input (a module of its own, light, so that reading a scenario does not load the planners)."""

import dataclasses as dc


@dc.dataclass
class PushTask:
    """A straight push of the hand toward an object (the foundation's kinematic demo)."""

    target: str = ""
    approach_deg: float = 0.0  # world direction of the push
    distance: float = 0.2  # m, travelled by the hand
    standoff: float = 0.10  # m, gap between palm and target at the start
    height: float = 0.06  # m, palm-centre height above the support
    speed: float = 0.1  # m/s
