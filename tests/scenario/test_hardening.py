"""Scenario files as an attacker or a careless user writes them: every case one short
InputError line naming the field (issue 16), checked before any world is built."""

import resource
import time

import pytest

from drake_push.core.errors import InputError
from drake_push.core.inputs import MAX_FILE_BYTES
from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import RANGES, dumps_scenario, load_scenario, loads_scenario

BASE = ("furniture:\n  - {name: table, type: table, pose: {x: 0.75, y: 0.0, theta_deg: 0}}\n"
        "objects:\n  - {name: a, type: juice_bottle, pose: {x: 0.6, y: 0}}\n")
#: 413 bytes of YAML that expand to 10^9 strings (the "billion laughs").
ALIAS_BOMB = (
    'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    'b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\n'
    'd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\n'
    'f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\ng: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]\n'
    'h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]\ni: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]\n'
)
PASSWD = "root:x:0:0:root:/root:/bin/bash\n" + "".join(
    f"user{i}:x:{1000 + i}:{1000 + i}:User {i}:/home/user{i}:/bin/sh\n" for i in range(40))
PUSH = "task: {push: {target: a, distance: %s}}\n"
CAMERA = "camera: {config: %s}\n"


def error_of(text: str) -> str:
    with pytest.raises(InputError) as info:
        build_world(loads_scenario(text, "s.yaml"), "s.yaml")
    message = str(info.value)
    assert message.startswith("s.yaml: ")
    assert "\n" not in message
    assert len(message) < 240, message
    return message


@pytest.mark.parametrize(("text", "expected"), [
    ("", "empty scenario"),
    ("# only a comment\n", "empty scenario"),
    ("null\n", "empty scenario"),
    ("~\n", "empty scenario"),
    ("- a\n- b\n", "the top level must be a mapping of fields"),
    ("42\n", "the top level must be a mapping of fields"),
    (PASSWD, "got a string of"),
    (ALIAS_BOMB, "YAML aliases (*a) are not allowed"),
    ("a: " + "[" * 500 + "]" * 500 + "\n", "nested more than 32 levels deep"),
    ("a: " + "{b: " * 100 + "1" + "}" * 100 + "\n", "nested more than 32 levels deep"),
    (BASE + "task: {push: {target: a}}\ntask: {grasp_target: a}\n", "duplicate key 'task'"),
    (BASE.replace("y: 0}", "y: 0, y: 1}"), "duplicate key 'y'"),
    (BASE + PUSH % ("9" * 400), "task.push.distance: number too large, got an integer of 400 digits"),
    (BASE.replace("y: 0}", "y: 0}, uncertainty: {samples: " + "9" * 400 + "}"),
     "objects[0].uncertainty.samples: integer out of range"),
    (BASE.replace("x: 0.6", "x: " + "1" * 400), "objects[0].pose.x: number too large"),
    (BASE + "description: [" + ", ".join(["1"] * 2000) + "]\n",
     "description: expected a string, got a list of 2000"),
    (BASE + "description: " + "x" * 5000 + "\n", "description: string of 5000 characters"),
    (BASE.replace("name: a,", "name: " + "é" * 3 + ","), "names must be non-empty [A-Za-z0-9_]"),
    (BASE.replace("name: a,", "name: " + "a" * 65 + ","), "at most 64 characters"),
    (BASE.replace("type: juice_bottle", "type: " + "t" * 3000),
     "objects[0].type: at most 64 characters, got 'ttt"),
    (BASE.replace("y: 0}", "y: 0}, support: " + "s" * 3000), "objects[0].support: at most 64 characters"),
    (BASE + "task: {demo: " + "d" * 3000 + "}\n", "task.demo: at most 64 characters"),
    (BASE + CAMERA % ("{focal: !" + "X" * 300 + " {y: 50}}"), "unknown tag !XXXX"),
    # lists of the wrong length: one line naming the field, before Drake's loader sees them
    (BASE + CAMERA % "{X_PB: {translation: [0, 0]}}",
     "camera.config.X_PB.translation: expected 3 numbers, got 2"),
    (BASE + CAMERA % "{X_PB: {rotation: !Rpy {deg: [0, 0]}}}",
     "camera.config.X_PB.rotation.deg: expected 3 numbers, got 2"),
    (BASE + "robot: {base: {rpy_deg: [0, 0]}}\n", "robot.base.rpy_deg: expected 3 numbers, got 2"),
    (BASE + "robot: {initial_arm_q: [0, 0, 0]}\n", "robot.initial_arm_q: expected 7 numbers, got 3"),
    (BASE + "camera: {look_at: [1, 2]}\n", "camera.look_at: expected 3 numbers, got 2"),
])
def test_malformed_files_are_one_short_line(text, expected):
    assert expected in error_of(text)


@pytest.mark.parametrize(("extra", "expected"), [
    (PUSH % "1.0e6", "task.push.distance: must be in (0, 2] m, got 1000000.0"),
    ("task: {push: {target: a, standoff: 5}}\n", "task.push.standoff: must be in [0, 1] m, got 5"),
    ("task: {push: {target: a, height: 3}}\n", "task.push.height: must be in (0, 0.5] m, got 3"),
    ("task: {push: {target: a, speed: 1.0e-9}}\n", "task.push.speed: must be in [0.01, 1] m/s, got 1e-09"),
    ("task: {rearrange: {goal_object: a, goal_tolerance: 5}}\n",
     "task.rearrange.goal_tolerance: must be in (0, 0.5] m, got 5"),
    ("task: {rearrange: {goal_object: a, goal: pose, goal_pose: {x: 1.0e300}}}\n",
     "task.rearrange.goal_pose.x: must be in [-100, 100] m"),
    ("simulation: {plant: {time_step: 0.5}}\n",
     "simulation.plant.time_step: must be in [0.0001, 0.01] s, got 0.5"),
    ("simulation: {plant: {time_step: 1.0e-9}}\n", "simulation.plant.time_step: must be in [0.0001, 0.01] s"),
    ("simulation: {publish_period: 1.0e-12}\n",
     "simulation.publish_period: must be in [0.001, 1] s, got 1e-12"),
    ("simulation: {plant: {penetration_allowance: -1}}\n",
     "simulation.plant.penetration_allowance: must be in"),
    ("simulation: {plant: {stiction_tolerance: 0}}\n", "simulation.plant.stiction_tolerance: must be in"),
    ("simulation: {plant: {contact_surface_representation: cubes}}\n", "must be one of polygon, triangle"),
    (CAMERA % "{width: 1, height: 1}", "camera.config.width: must be in [16, 4096] px, got 1"),
    (CAMERA % "{width: 100000000}", "camera.config.width: must be in [16, 4096] px, got 100000000"),
    (CAMERA % "{height: 8}", "camera.config.height: must be in [16, 4096] px, got 8"),
    (CAMERA % "{clipping_near: 2.0, clipping_far: 1.0}", "clipping_near: must be less than clipping_far"),
    (CAMERA % "{focal: !FocalLength {}}", "camera.config.focal: give x or y (pixels)"),
    (CAMERA % "{center_x: -5}", "camera.config: Center X (-5) should lie in the range (0, 640)"),
    (CAMERA % "{X_PB: {translation: [1.0e9, 0, 1]}}",
     "camera.config.X_PB.translation[0]: must be in [-100, 100] m"),
    ("robot: {initial_arm_q: [100, 100, 100, 100, 100, 100, 100]}\n",
     "robot.initial_arm_q[0]: must be in [-2.6, 2.6] rad (the WAM's joint limits), got 100"),
    ("robot: {initial_arm_q: [0, 0, 0, 3.2, 0, 0, 0]}\n",
     "robot.initial_arm_q[3]: must be in [-0.9, 3.1] rad"),
    ("robot: {base: {xyz: [0, 0, 1.0e300]}}\n", "robot.base.xyz[2]: must be in [-100, 100] m"),
    ("obstacles:\n  - {name: w, size: [1.0e6, 1, 1], center: [3, 3, 0]}\n",
     "obstacles[0].size[0]: must be in (0, 100] m"),
])
def test_out_of_range_numbers_name_field_value_and_range(extra, expected):
    assert expected in error_of(BASE + extra)


@pytest.mark.parametrize(("objects", "expected"), [
    ("uncertainty: {samples: 1000000000}",
     "objects[0].uncertainty.samples: must be in [1, 10000], got 1000000000"),
    ("uncertainty: {samples: 0}", "objects[0].uncertainty.samples: must be in [1, 10000], got 0"),
    ("uncertainty: {sigma_xy: 3}", "objects[0].uncertainty.sigma_xy: must be in [0, 0.5] m, got 3"),
    ("uncertainty: {sigma_theta: 10}", "objects[0].uncertainty.sigma_theta: must be in [0, 3.14159] rad"),
])
def test_out_of_range_object_numbers(objects, expected):
    assert expected in error_of(BASE.replace("y: 0}", "y: 0}, " + objects))


def test_pose_far_away_is_out_of_range_not_off_support():
    far = BASE.replace("y: 0}", "y: 1.0e200}")
    assert "objects[0].pose.y: must be in [-100, 100] m, got 1e+200" in error_of(far)
    assert "objects[0].pose.theta_deg: must be in [-720, 720] deg" in error_of(
        BASE.replace("y: 0}", "y: 0, theta_deg: 1.0e300}"))


def test_exponent_numbers_are_read_as_numbers_like_drake_does():
    s = loads_scenario(BASE + PUSH % "1.5e-1", "s.yaml")
    assert s.task.push.distance == pytest.approx(0.15)


def test_alias_bomb_is_refused_before_expansion():
    usage = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    message = error_of(ALIAS_BOMB)
    assert time.perf_counter() - t0 < 1.0
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - usage < 50_000  # kB
    assert "line 2" in message


def test_every_range_is_documented_with_a_unit_or_a_count():
    for field, (lo, hi, unit) in RANGES.items():
        assert lo < hi, field
        assert unit or isinstance(lo, int) or field.endswith("threshold"), field


def test_files_are_read_as_bounded_utf8(tmp_path):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(BASE.encode() + b"description: caf\xe9\n")
    with pytest.raises(InputError, match=r"latin1.yaml: not UTF-8 text \(byte 0xe9 at offset \d+\)"):
        load_scenario(bad)
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (MAX_FILE_BYTES + 1))
    with pytest.raises(InputError, match="scenario file too large"):
        load_scenario(big)
    with pytest.raises(InputError, match="cannot read scenario \\(a directory\\)"):
        load_scenario(tmp_path)
    with pytest.raises(InputError, match="cannot read scenario \\(no such file\\)"):
        load_scenario(tmp_path / "missing.yaml")
    bom = tmp_path / "bom.yaml"
    bom.write_bytes(b"\xef\xbb\xbf" + BASE.encode())
    assert load_world(bom).objects


def test_a_wrong_file_is_never_printed_back(tmp_path):
    wrong = tmp_path / "passwd"
    wrong.write_text(PASSWD)
    with pytest.raises(InputError) as info:
        load_scenario(wrong)
    assert "root" not in str(info.value) and "/bin" not in str(info.value)


def test_a_long_value_is_quoted_as_a_short_excerpt():
    message = error_of(BASE + "simulation: {object_mode: " + "q" * 1000 + "}\n")
    assert "simulation.object_mode: must be kinematic or physics, got 'qqq" in message
    assert message.count("q") < 60


def test_generated_scenes_are_written_without_aliases():
    shared = [0.0, 0.0, 0.6]
    text = dumps_scenario({"robot": {"base": {"xyz": shared, "rpy_deg": [0, 0, 0]}},
                           "obstacles": [{"name": "w", "size": [0.1, 0.1, 0.1], "center": shared}]})
    assert "&" not in text and "*" not in text
    assert loads_scenario(text, "gen.yaml").obstacles[0].center == shared
