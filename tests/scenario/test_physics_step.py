"""Physics sanity (issue 16 item 6): a step too large for the scene is refused before the run, and
the straight push's success needs the target to have moved."""

import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.objects import object_type
from drake_push.demos.straight_push import push_outcome
from drake_push.scenario.physics import STEPS, check_physics_step, narrowest_width, step_bound
from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import loads_scenario

PHYSICS = (DIAGRAMS_DIR / "table_push_physics.yaml").read_text()


def error_of(text: str) -> str:
    with pytest.raises(InputError) as info:
        build_world(loads_scenario(text, "s.yaml"), "s.yaml")
    message = str(info.value)
    assert "\n" not in message and len(message) < 240, message
    return message


def test_the_shipped_physics_scene_passes():
    assert load_world(DIAGRAMS_DIR / "table_push_physics.yaml").objects


def test_a_step_past_the_shortest_objects_time_scale_is_refused():
    # the 90 mm salt shaker: sqrt(0.09 / 9.81) = 96 ms, 20 steps of it: 4.8 ms
    message = error_of(PHYSICS.replace("time_step: 0.002", "time_step: 0.008"))
    assert message.startswith("s.yaml: simulation.plant.time_step: 0.008 s is too large")
    assert "at most 0.00479 s" in message and "'shaker', 90 mm tall" in message


def test_a_step_the_fast_hand_crosses_too_much_of_an_object_in_is_refused():
    # at 1 m/s the hand must move at most 40 mm / 20 = 2 mm (the poptart box and shaker) per step
    text = PHYSICS.replace("speed: 0.1", "speed: 1.0").replace("time_step: 0.002", "time_step: 0.003")
    message = error_of(text)
    assert "time_step: 0.003 s is too large" in message and "at most 0.002 s" in message
    assert "task.push.speed 1 m/s" in message and "40 mm-wide" in message
    assert build_world(loads_scenario(text.replace("time_step: 0.003", "time_step: 0.0019"), "s.yaml"))


def test_a_kinematic_scene_is_checked_when_run_in_physics():
    world = load_world(DIAGRAMS_DIR / "table_push.yaml")
    world.scenario.simulation.plant.time_step = 0.009  # inside the range; a kinematic run never steps it
    with pytest.raises(InputError, match=r"table_push: simulation.plant.time_step: 0.009 s is too large"):
        check_physics_step(world, "table_push")


def test_the_bound_is_the_smaller_of_time_and_travel():
    battery = object_type("battery_pack")
    assert narrowest_width(battery) == pytest.approx(0.025, abs=1e-3)
    slow = step_bound([("b", battery)], speed=0.01)
    assert slow.time_step == pytest.approx((battery.height / 9.81) ** 0.5 / STEPS)
    fast = step_bound([("b", battery)], speed=1.0)
    assert fast.time_step == pytest.approx(narrowest_width(battery) / STEPS) and "25 mm-wide 'b'" in fast.why
    assert step_bound([], 0.1) is None


@pytest.mark.parametrize(("moved", "planned", "mode", "ok"), [
    (0.0, 100.0, "physics", False),  # the case: a finished push, the target moved 0 mm
    (49.0, 100.0, "physics", False),
    (60.0, 100.0, "physics", True),
    (114.0, 100.0, "physics", True),
    (0.0, 0.0, "physics", True),  # the plan never reaches the target
    (0.0, 100.0, "kinematic", True),  # kinematic replays the plan; nothing is simulated
])
def test_push_success_needs_the_target_to_move(moved, planned, mode, ok):
    success, reason = push_outcome(moved, planned, mode)
    assert success is ok
    assert bool(reason) is not ok
    if not ok:
        assert f"moved {moved:.0f} mm of the {planned:.0f} mm" in reason


def test_the_demo_summary_says_when_the_push_failed():
    from drake_push.cli import demo

    r = {"scenario": "s", "html": "d.html", "success": False, "reason": "the target moved 0 mm of the 100 mm",
         "sim_seconds": 6.0, "planning_s": 0.5, "wall_s": 3.0, "path_steps": 40, "contacts_at_end": [],
         "objects": 1, "mode": "physics", "object_displacement_mm": {"t": 0.0}, "target": "t",
         "target_planned_mm": 100.0}
    assert "t: FAILED: the target moved 0 mm of the 100 mm" in demo._table(r)
    assert "t: moved 80 mm, as planned" in demo._table({**r, "success": True, "reason": "",
                                                        "object_displacement_mm": {"t": 80.0}})
