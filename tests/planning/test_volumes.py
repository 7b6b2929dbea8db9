"""Voxel volumes: conservative for the robot along a joint path and for objects over pose samples;
union, FindPenetrated, grid spill-over."""

import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Cylinder, Sphere

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.uncertainty import object_samples
from drake_push.planning import volumes as vm
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.scenario.resolve import load_world

Q_A = np.array(WAM_HOME)
Q_B = Q_A + np.array([0.8, 0.5, 0.0, -0.7, 0.3, 0.6, 0.3])
Q_C = Q_A + np.array([-0.4, 0.9, 0.2, -0.9, 0.0, -0.3, 1.0])


@pytest.fixture(scope="module")
def world():
    return load_world(DIAGRAMS_DIR / "table_push.yaml")


@pytest.fixture(scope="module")
def model(world):
    return RobotPlanningModel(world)


@pytest.fixture(scope="module")
def grid(world):
    return vm.Grid.for_world(world)


@pytest.fixture(scope="module")
def shapes(model):
    return vm.RobotShapes(model)


def _inside_points(shape, rng, n=400):
    """Points (k, 3) of a Drake shape in its frame: random interior points, and its extreme points
    (corners, rims, poles), which any conservative rasterisation must cover."""
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * half
        return np.vstack([rng.uniform(-half, half, (n, 3)), corners])
    if isinstance(shape, Cylinder):
        r, L = shape.radius(), shape.length()
        a = rng.uniform(0, 2 * np.pi, n)
        rr = r * np.sqrt(rng.uniform(size=n))
        inner = np.column_stack([rr * np.cos(a), rr * np.sin(a), rng.uniform(-L / 2, L / 2, n)])
        rim = np.column_stack([r * np.cos(a), r * np.sin(a), np.where(a < np.pi, L / 2, -L / 2)])
        return np.vstack([inner, rim])
    if isinstance(shape, Sphere | Capsule):
        r = shape.radius()
        L = shape.length() if isinstance(shape, Capsule) else 0.0
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        axis = np.column_stack([np.zeros(n), np.zeros(n), rng.uniform(-L / 2, L / 2, n)])
        return np.vstack([axis + d * r * rng.uniform(size=(n, 1)) ** (1 / 3), axis + d * r])
    raise AssertionError(type(shape))


def test_robot_volume_covers_the_collision_geometry_at_the_checker_resolution(model, grid, shapes):
    """The issue's test: every point the arm's collision geometry occupies along tau, at the
    checker's edge resolution, lies inside Volume(robot, tau)."""
    tau = np.array([Q_A, Q_B, Q_C])
    vol = shapes.volume(tau, grid)
    assert vol.outside == 0
    qs = vm.densify_path(model, tau)
    rng = np.random.default_rng(3)
    local = [[(X_BG, _inside_points(shape, rng)) for shape, X_BG in body] for body in shapes.shapes]
    X_WB = shapes.body_poses(qs)
    checked = 0
    for i in range(len(qs)):
        for j, body in enumerate(local):
            for X_BG, p_G in body:
                X = X_WB[i, j] @ X_BG
                p_W = p_G @ X[:3, :3].T + X[:3, 3]
                assert vol.contains(p_W).all(), f"config {i}, body {shapes.bodies[j].name()}"
                checked += len(p_W)
    assert checked > 100_000


def test_densify_path_matches_the_checker_edge_step(model):
    qs = vm.densify_path(model, np.array([Q_A, Q_B, Q_C]))
    step = model.checker.edge_step_size()
    assert step == pytest.approx(0.02)
    gaps = np.linalg.norm(np.diff(qs, axis=0), axis=1)
    assert gaps.max() <= step + 1e-12
    for q in (Q_A, Q_B, Q_C):  # the waypoints themselves are among the samples
        assert np.min(np.linalg.norm(qs - q, axis=1)) < 1e-12
    n_ab = int(np.ceil(np.linalg.norm(Q_B - Q_A) / step))
    n_bc = int(np.ceil(np.linalg.norm(Q_C - Q_B) / step))
    assert len(qs) == 1 + n_ab + n_bc


def test_robot_volume_is_not_grossly_inflated(model, grid, shapes):
    """At one configuration the volume is at most the geometry grown by ~3 voxels."""
    vol = shapes.volume(Q_A[None], grid, densify=False)
    solid = sum(_shape_volume(s) for body in shapes.shapes for s, _ in body)
    assert solid < vol.cubic_metres < 4.0 * solid


def _shape_volume(shape):
    if isinstance(shape, Box):
        return shape.width() * shape.depth() * shape.height()
    if isinstance(shape, Cylinder):
        return np.pi * shape.radius() ** 2 * shape.length()
    if isinstance(shape, Sphere):
        return 4 / 3 * np.pi * shape.radius() ** 3
    return np.pi * shape.radius() ** 2 * shape.length() + 4 / 3 * np.pi * shape.radius() ** 3


@pytest.mark.parametrize("name", ["target", "dumbbell", "poptarts"])
def test_object_volume_covers_every_pose_sample(world, grid, name):
    obj = world.objects[name]
    U = object_samples(obj, 0)
    if len(U) == 1:  # no declared uncertainty: make some
        U = obj.pose + np.random.default_rng(1).normal(0, [0.01, 0.01, 0.1], (20, 3))
    vol = vm.object_volume(obj.type, U, obj.z, grid)
    rng = np.random.default_rng(0)
    for x, y, th in U:
        for part in obj.type.parts:
            if part.kind == "cylinder":
                p = _inside_points(Cylinder(part.size[0], part.height), rng, 200)
            else:
                p = _inside_points(Box(part.size[0], part.size[1], part.height), rng, 200)
            p += [part.xy[0], part.xy[1], (part.z[0] + part.z[1]) / 2]
            c, s = np.cos(th), np.sin(th)
            p_W = np.column_stack([c * p[:, 0] - s * p[:, 1] + x, s * p[:, 0] + c * p[:, 1] + y,
                                   p[:, 2] + obj.z])
            assert vol.contains(p_W).all()
    # and not the world: a point 10 cm above the object is free
    assert not vol.contains([[obj.pose[0], obj.pose[1], obj.z + obj.type.height + 0.1]]).any()


def test_uncertainty_volume_grows_with_the_samples(world, grid):
    obj = world.objects["target"]  # sigma_xy 1 cm, 30 samples
    at_mean = vm.object_volume(obj.type, obj.pose, obj.z, grid)
    over_U = vm.uncertainty_volume(obj, grid)
    assert over_U.count > at_mean.count
    assert not (at_mean.occupancy & ~over_U.occupancy).any()  # the mean is among the samples


def test_union_and_find_penetrated(model, world, grid, shapes):
    vols = vm.object_volumes(world, grid)
    assert set(vols) == {n for n, o in world.objects.items() if o.movable}
    # a can placed where the hand is at Q_B is penetrated; the world's objects are not
    X = model.hand_pose(Q_B)
    p = X.translation()
    can = world.objects["can"].type
    placed = vm.object_volume(can, [p[0], p[1], 0.0], p[2] - 0.05, grid)
    robot = shapes.volume(np.array([Q_A, Q_B]), grid)
    found = vm.find_penetrated(robot, {**vols, "in_the_way": placed})
    assert "in_the_way" in found
    far = vm.object_volume(can, [p[0] + 0.6, p[1], 0.0], 0.0, grid)
    assert vm.find_penetrated(robot, {"far": far}) == []
    both = vm.union([robot, placed])
    assert both.count <= robot.count + placed.count
    assert not (robot.occupancy & ~both.occupancy).any() and not (placed.occupancy & ~both.occupancy).any()
    assert (robot | placed).count == both.count


def test_volume_index_answers_find_penetrated_without_the_volume(model, world, grid, shapes):
    """The index's answer for a path (hand finely, arm coarsely, held object included) and for a
    volume equals building Volume(robot, tau) and FindPenetrated on it, object by object."""
    vols = dict(vm.object_volumes(world, grid))
    can = world.objects["can"].type
    rng = np.random.default_rng(3)
    for k, q in enumerate((Q_B, Q_C, Q_A + np.array([0.3, 0.7, 0.0, -0.5, 0.0, 0.4, 0.0]))):
        for d in (-0.06, -0.02, 0.0, 0.03):  # cans at and around the hand along each path
            p = model.hand_pose(q).translation() + rng.normal(0, 0.03, 3)
            vols[f"can_{k}_{d}"] = vm.object_volume(can, [p[0], p[1] + d, 0.0], p[2] - 0.06, grid)
    index = vm.VolumeIndex(grid, vols)
    held = shapes.with_held(can, np.eye(4))
    arm = shapes.arm_only()
    hits = 0
    for path in (np.array([Q_A, Q_B]), np.array([Q_A, Q_C, Q_B]), np.array([Q_C, Q_A])):
        for sh in (shapes, held, arm):
            robot = sh.volume(path, grid)
            expected = vm.find_penetrated(robot, vols)
            assert index.penetrated(sh, path) == expected
            assert index.hit_by_volume(robot) == expected
            assert index.penetrated(sh, path, exclude=expected[:1]) == expected[1:]
            hits += len(expected)
    assert hits > 10  # the cases do hit objects


def test_block_rasterisation_equals_the_eight_corner_writes():
    """rho = h / 2 (one write per cube and a dilation) marks what the general path marks."""
    grid = vm.Grid.around([0, 0, 0], [0.3, 0.2, 0.1], 0.01)
    rng = np.random.default_rng(0)
    for n in (1, 50, 3000):
        p = rng.uniform(-0.03, 0.33, (n, 3))
        fast = grid.rasterise(p, 0.005)
        slow = grid.rasterise(p, 0.005 - 1e-13)  # the general path: hi may equal lo here only at exact ties
        assert np.array_equal(fast.occupancy, slow.occupancy) and fast.outside == slow.outside


def test_outside_the_grid_stays_conservative():
    grid = vm.Grid.around([0, 0, 0], [0.2, 0.2, 0.2], 0.01)
    a = grid.rasterise_dilated(np.array([[0.1, 0.1, 0.1], [0.5, 0.5, 0.5]]))
    b = grid.rasterise_dilated(np.array([[0.9, 0.9, 0.9]]))
    assert a.outside == 1 and b.outside == 1
    assert a.intersects(b)  # both spill: may overlap out there
    c = grid.rasterise_dilated(np.array([[0.05, 0.05, 0.05]]))
    assert not a.intersects(c) and not c.intersects(b)
    assert grid.rasterise(np.array([[0.1, 0.1, 0.1]]), 0.005).count == 8  # a cube touching 8 voxels


def test_bad_input(world, grid):
    with pytest.raises(InputError):
        vm.Grid.around([0, 0, 0], [0, 1, 1])
    with pytest.raises(InputError):
        vm.shape_points(object(), 0.01)
    other = vm.Grid.around([0, 0, 0], [1, 1, 1], 0.02)
    with pytest.raises(InputError):
        grid.empty().intersects(other.empty())
    with pytest.raises(InputError):
        vm.union([])
