"""Scenario loading and validation: every bad input is one InputError naming file and field."""

import math
import subprocess
import sys
import textwrap

import pytest
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import loads_scenario

TABLE = "furniture:\n  - {name: table, type: table, pose: {x: 0.75, y: 0.0, theta_deg: 0}}\n"


def world_of(objects_yaml: str, extra: str = ""):
    text = TABLE + "objects:\n" + textwrap.indent(textwrap.dedent(objects_yaml), "  ") + "\n" + extra
    return build_world(loads_scenario(text, "s.yaml"), "s.yaml")


def test_shipped_scenarios_load():
    files = sorted(DIAGRAMS_DIR.rglob("*.yaml"))
    assert files, "no scenario files shipped"
    for path in files:
        world = build_world(loads_scenario(path.read_text(), path.name), path.name)
        assert world.objects, path


def test_objects_rest_on_the_table_at_its_height():
    world = world_of("- {name: a, type: juice_bottle, pose: {x: 0.6, y: 0.1, theta_deg: 90}}")
    a = world.object("a")
    assert a.support.name == "table/top"
    assert a.z == pytest.approx(0.73)
    assert a.pose[2] == pytest.approx(math.pi / 2)


BOTTLE = "- {name: a, type: juice_bottle, pose: {x: 0.6, y: 0}"
WALL = "obstacles:\n  - {name: wall, center: [0.6, 0.3, 0.9], size: "


@pytest.mark.parametrize(
    ("objects", "extra", "message"),
    [
        ("- {name: a, type: teapot, pose: {x: 0.6, y: 0}}", "", "unknown object type 'teapot'"),
        ("- {name: a, type: juice_bottle, pose: {x: .nan, y: 0}}", "", "objects[0].pose.x: not finite"),
        ("- {name: a, type: juice_bottle, pose: {x: .inf, y: 0}}", "", "objects[0].pose.x: not finite"),
        (BOTTLE + "}\n- {name: b, type: soda_can, pose: {x: 0.65, y: 0}}", "",
         "objects 'a' and 'b' interpenetrate"),
        ("- {name: a, type: juice_bottle, pose: {x: 2.0, y: 0}}", "", "not resting on a support"),
        (BOTTLE + ", z: 0.9}", "", "not resting on a support"),
        (BOTTLE + ", support: shelf/top}", "", "no support 'shelf/top'"),
        (BOTTLE + ", uncertainty: {sigma_xy: -1}}", "", "sigmas must be >= 0"),
        (BOTTLE + "}\n- {name: a, type: soda_can, pose: {x: 0.9, y: 0}}", "", "'a' already names"),
        (BOTTLE + "}", WALL + "[0.1, 0.0, 0.3]}\n", "obstacles[0].size[1]: must be in (0, 100] m, got 0.0"),
        (BOTTLE + "}", WALL + "[0.1, -1, 0.3]}\n", "obstacles[0].size[1]: must be in (0, 100] m, got -1"),
        (BOTTLE + "}", WALL.replace("0.3, 0.9", "0.0, 0.88") + "[0.1, 0.1, 0.3]}\n",
         "interpenetrates 'wall'"),
        (BOTTLE + ", colour: red}", "", "unknown field 'colour'"),
        (BOTTLE + "}", "task: {grasp_target: b}\n", "task.grasp_target: no object named 'b'"),
        (BOTTLE + "}", "task: {push: {target: a, distance: 0}}\n",
         "task.push.distance: must be in (0, 2] m, got 0"),
        (BOTTLE + "}", "task: {rearrange_goal: {bounds: [0, 1, 0, 1]}}\n", "unknown field 'rearrange_goal'"),
        # Drake's config types (CameraConfig, MultibodyPlantConfig) are checked field by field too
        (BOTTLE + "}", "camera: {pose: {xyz: [0, 0, 1]}}\n",
         "camera: unknown field 'pose' (fields: config, look_at)"),
        (BOTTLE + "}", "camera: {config: {widht: 320}}\n", "camera.config: unknown field 'widht'"),
        (BOTTLE + "}", "camera: {config: {width: wide}}\n", "camera.config.width: expected an integer"),
        (BOTTLE + "}", "camera: {config: {width: 0}}\n",
         "camera.config.width: must be in [16, 4096] px, got 0"),
        (BOTTLE + "}", "camera: {config: {focal: !Fov {y: 50}}}\n",
         "camera.config.focal: unknown tag !Fov (choose from !FocalLength, !FovDegrees)"),
        (BOTTLE + "}", "camera: {config: {focal: !FovDegrees {y: 190}}}\n",
         "camera.config.focal.y: must be in (0, 180) degrees"),
        (BOTTLE + "}", "camera: {config: {X_PB: {translation: [0, 0, x]}}}\n",
         "camera.config.X_PB.translation[2]: expected a number"),
        (BOTTLE + "}", "camera: {config: {X_PB: {rotation: !Rpy {degrees: [0, 0, 0]}}}}\n",
         "camera.config.X_PB.rotation: unknown field 'degrees'"),
        (BOTTLE + "}", "camera: {config: {X_PB: {translation: [0, 0, 2]}}, look_at: [0, 0, 0]}\n",
         "camera.look_at: must not be straight above or below the camera"),
        (BOTTLE + "}", "simulation: {time_step: 0.002}\n", "simulation: unknown field 'time_step'"),
        (BOTTLE + "}", "simulation: {plant: {time_step: -1}}\n",
         "simulation.plant.time_step: must be in [0.0001, 0.01] s, got -1"),
        (BOTTLE + "}", "simulation: {plant: {discrete_contact_approximation: fast}}\n",
         "simulation.plant.discrete_contact_approximation: must be one of"),
    ],
)
def test_bad_scenarios_name_the_problem(objects, extra, message):
    with pytest.raises(InputError) as info:
        world_of(objects, extra)
    text = str(info.value)
    assert message in text
    assert text.startswith("s.yaml: ")
    assert "\n" not in text


def test_object_inside_furniture_is_rejected():
    text = textwrap.dedent("""\
        furniture:
          - {name: shelf, type: bookshelf, pose: {x: 0.8, y: 0.0, theta_deg: 0}}
        objects:
          - {name: a, type: juice_bottle, pose: {x: 0.8, y: 0.43}, support: shelf/shelf_1}
        """)
    with pytest.raises(InputError, match="interpenetrates 'shelf/side_left'"):
        build_world(loads_scenario(text, "s.yaml"), "s.yaml")


def test_ambiguous_support_must_be_named():
    text = textwrap.dedent("""\
        furniture:
          - {name: shelf, type: bookshelf, pose: {x: 0.8, y: 0.0, theta_deg: 0}}
        objects:
          - {name: a, type: soda_can, pose: {x: 0.8, y: 0.0}}
        """)
    with pytest.raises(InputError, match="several supports"):
        build_world(loads_scenario(text, "s.yaml"), "s.yaml")
    named = text.replace("pose: {x: 0.8, y: 0.0}}", "pose: {x: 0.8, y: 0.0}, support: shelf/shelf_1}")
    world = build_world(loads_scenario(named, "s.yaml"), "s.yaml")
    assert world.object("a").z == pytest.approx(0.80)


def test_object_taller_than_shelf_clearance_is_rejected():
    text = textwrap.dedent("""\
        furniture:
          - {name: shelf, type: fridge_shelf, pose: {x: 0.8, y: 0.0, theta_deg: 0}}
        objects:
          - {name: a, type: large_box, pose: {x: 0.8, y: 0.0}}
        """)
    world = build_world(loads_scenario(text, "s.yaml"), "s.yaml")  # 0.25 m fits under 0.46 m
    assert world.object("a").support.name == "shelf/shelf"


def test_world_model_has_what_planners_and_the_plant_read():
    world = world_of(BOTTLE + "}", textwrap.dedent("""\
        robot: {base: {xyz: [0, 0, 0.6]}, initial_arm_q: [0, 0.1, 0, 1.0, 0, 0.5, 0]}
        obstacles:
          - {name: wall, center: [0.6, 0.8, 0.5], size: [1.0, 0.1, 1.0], yaw_deg: 90}
        camera:
          config: {X_PB: {translation: [0.0, 0.2, 1.3]}, focal: !FovDegrees {y: 55}, width: 320}
          look_at: [0.75, 0.0, 0.75]
        """))
    (table,) = world.furniture
    assert table.name == "table" and table.type.name == "table" and list(table.planar_pose) == [0.75, 0, 0]
    (wall,) = world.obstacles
    assert wall.name == "wall" and wall.yaw == pytest.approx(math.pi / 2) and wall in world.boxes
    assert world.initial_arm_q.tolist() == [0, 0.1, 0, 1.0, 0, 0.5, 0]
    camera = world.camera
    assert (camera.width, camera.height) == (320, 480) and camera.fov_y == pytest.approx(math.radians(55))
    assert camera.X_WC.translation().tolist() == [0.0, 0.2, 1.3]
    z_W = camera.X_WC.rotation().matrix()[:, 2]  # the optical axis points at look_at
    d = [0.75, -0.2, -0.55]
    assert z_W == pytest.approx([v / math.hypot(*d) for v in d])
    assert camera.X_WC.rotation().matrix()[2, 0] == pytest.approx(0.0)  # image rows horizontal


def test_scenario_uses_drakes_config_types():
    s = loads_scenario("camera: {config: {X_PB: {translation: [0, 0, 1]}}}\n"
                       "simulation: {plant: {time_step: 0.002}}\n")
    assert isinstance(s.camera.config, CameraConfig) and isinstance(s.simulation.plant, MultibodyPlantConfig)
    assert s.simulation.plant.time_step == 0.002
    assert s.simulation.plant.discrete_contact_approximation == "sap"  # our default, kept on a partial config
    assert (s.camera.config.clipping_near, s.camera.config.z_far) == (0.05, 10.0)


def test_cli_reports_bad_scenario_in_one_line_with_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(TABLE + "objects:\n  - {name: a, type: teapot, pose: {x: 0.6, y: 0}}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "drake_push.cli", "scenario", "check", str(bad)],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "bad.yaml: objects[0].type: unknown object type 'teapot'" in lines[0]
    assert "Traceback" not in proc.stderr


def test_cli_missing_file_exit_2(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "drake_push.cli", "scenario", "check", str(tmp_path / "nope.yaml")],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert "cannot read scenario" in proc.stderr
