"""The command line starts without loading the layers its commands drive."""

import subprocess
import sys

#: What building the parser (``drake-push --help``) must not import: the planners, the diagrams,
#: the benchmarks and validation runs, and the heavy optional libraries.
HEAVY = ("drake_push.planning.push_grasp", "drake_push.planning.clutter_grasp", "drake_push.plant.kinematics",
         "drake_push.mechanics.simulate", "drake_push.station", "drake_push.systems",
         "drake_push.bench.push_grasp",
         "drake_push.validation.clutter", "drake_push.demos.common", "matplotlib", "numba", "trimesh")


def test_building_the_parser_loads_no_heavy_modules():
    code = ("import sys, drake_push.cli as c; c.build_parser(); "
            f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"loaded at start-up: {out.stdout.strip()}"
