"""The object and furniture library: one definition, consistent for plant and planners."""

import math

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_push.core import footprint as fp
from drake_push.core.errors import InputError
from drake_push.core.objects import furniture_sdf, furniture_types, object_sdf, object_type, object_types

REQUIRED = {"juice_bottle", "soda_can", "poptart_box", "large_box", "dumbbell", "salt_shaker", "battery_pack"}


def test_library_has_the_thesis_objects_and_flags():
    assert set(object_types()) >= REQUIRED
    assert not object_type("large_box").graspable  # too wide for the hand
    assert not object_type("dumbbell").liftable  # too heavy
    assert object_type("juice_bottle").graspable and object_type("juice_bottle").liftable
    assert {"table", "bookshelf", "cabinet", "fridge_shelf"} <= set(furniture_types())
    with pytest.raises(InputError, match="unknown object type 'teapot'"):
        object_type("teapot")


def test_footprints_keep_exact_types():
    assert object_type("juice_bottle").footprint() == fp.Circle(0.035)
    assert object_type("poptart_box").footprint() == fp.Rectangle(0.04, 0.06)
    dumbbell = object_type("dumbbell")
    # Stands on its two plates (the bar is raised): two contact patches ...
    assert dumbbell.footprint().area == pytest.approx(2 * 0.06 * 0.11)
    # ... while at the bar's height its outline is one non-convex dog-bone.
    section = dumbbell.section(0.05)
    assert section.geom_type == "Polygon"
    assert section.convex_hull.area > section.area * 1.1


@pytest.mark.parametrize("name", sorted(REQUIRED))
def test_object_models_carry_the_library_mass_and_inertia(name):
    t = object_type(name)
    plant, _ = AddMultibodyPlantSceneGraph(DiagramBuilder(), 0.0)
    Parser(plant).AddModelsFromString(object_sdf(t, "obj"), "sdf")
    plant.Finalize()
    body = plant.GetBodyByName("obj")
    context = plant.CreateDefaultContext()
    assert body.get_mass(context) == pytest.approx(t.mass)
    np.testing.assert_allclose(body.CalcCenterOfMassInBodyFrame(context), t.center_of_mass, atol=1e-12)
    assert len(plant.GetCollisionGeometriesForBody(body)) == len(t.parts)


def test_cylinder_inertia_closed_form():
    t = object_type("soda_can")
    r, h, m = 0.033, 0.122, t.mass
    np.testing.assert_allclose(np.diag(t.inertia()), [m * (3 * r**2 + h**2) / 12] * 2 + [m * r**2 / 2])


@pytest.mark.parametrize("name", ["table", "bookshelf", "cabinet", "fridge_shelf"])
def test_supports_lie_on_board_tops(name):
    t = furniture_types()[name]
    for support in t.supports:
        x0, x1, y0, y1 = support.region
        centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        under = [b for b in t.boxes if np.all(np.abs(centre - b.center[:2]) <= np.array(b.size[:2]) / 2)]
        tops = [b.center[2] + b.size[2] / 2 for b in under if b.center[2] + b.size[2] / 2 <= support.z + 1e-9]
        assert tops and math.isclose(max(tops), support.z, abs_tol=1e-9), (name, support.name)
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(furniture_sdf(t, name), "sdf")
    plant.Finalize()
