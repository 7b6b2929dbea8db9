"""The robot in its scene for planning: IK for hand poses and straight hand paths (Drake
``InverseKinematics`` + SNOPT) and arm collision checks (``SceneGraphCollisionChecker``).

Along a straight hand path each waypoint is 1-5 cm from the last: there a few damped Newton steps
on the hand's Jacobian from the previous configuration reach the pose exactly (the minimum-norm
joint change, which is what SNOPT's stay-close cost asks for) in ~0.1 ms instead of SNOPT's
~4 ms; SNOPT solves the first waypoint, and any waypoint where the Newton steps do not converge
within the joint limits.
"""

import dataclasses as dc
import math
from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.geometry import Shape
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.planning import RobotDiagram, RobotDiagramBuilder, SceneGraphCollisionChecker
from pydrake.solvers import SnoptSolver, Solve, SolverOptions

from drake_push.core.errors import InputError
from drake_push.core.robot_facts import (
    OPEN_HAND,
    WAM_HOME,
    WAM_POSITION_LOWER,
    WAM_POSITION_UPPER,
    Preshape,
)
from drake_push.plant.contents import add_plant_contents
from drake_push.plant.robot import WamBh280, set_hand


def push_hand_pose(p_WH: Sequence[float], direction: float) -> RigidTransform:
    """X_WH for pushing along world angle ``direction`` (rad) with the palm centre at p_WH.

    H's +z (palm normal) points along the push, +x to its left, +y up.
    """
    c, s = math.cos(direction), math.sin(direction)
    R_WH = RotationMatrix(np.array([[-s, 0.0, c], [c, 0.0, s], [0.0, 1.0, 0.0]]))
    return RigidTransform(R_WH, np.asarray(p_WH, dtype=float))


@dc.dataclass
class IkResult:
    success: bool
    q: np.ndarray  # arm joint positions (rad)
    reason: str = ""


@dc.dataclass
class PathResult:
    """IK along a hand path: one arm configuration per waypoint, or why it failed."""

    success: bool
    q: np.ndarray  # (steps, 7)
    X_WH: list[RigidTransform]
    reason: str = ""
    failed_step: int | None = None


#: Newton steps :meth:`RobotPlanningModel.track` takes at most, and its damping (a pose error of
#: a few cm converges in 2-3 steps; damping keeps steps bounded near singular postures).
TRACK_ITERATIONS = 6
TRACK_DAMPING = 1e-3
#: The largest joint step (rad) of one Newton step: a bigger one means a near-singular posture,
#: where the minimum-norm step is not what SNOPT's stay-close answer would be.
TRACK_MAX_STEP = 0.15
#: SNOPT's major iterations per IK solve for models that ask for a limit (``ik_iterations``), such
#: as rearrangement's: there a reachable hand pose converges in a few ms (the benchmark's 300
#: solves: at most 16 ms) and an unreachable one ran to SNOPT's default 1000 iterations or its own
#: infeasibility test, 30-50 ms each, most of a PickUp's placement search; with this limit the
#: same solves succeed and a failure costs a fifth. Not the default: some reachable poses need
#: more (the search demo's reach into the cabinet, whose limited solve failed and whose restart
#: from a random seed then landed on another IK branch, a 3.5 rad joint jump along its path).
IK_MAJOR_ITERATIONS = 100


class RobotPlanningModel:
    """The robot in its scene for IK and collision checks.

    Builds a :class:`pydrake.planning.RobotDiagram` of ``world`` with every
    object welded at its current pose (planning happens for one arrangement at
    a time) and the hand held at ``preshape``. Only the 7 arm joints vary. ``ik_iterations``:
    a cap on SNOPT's major iterations per IK solve (see :data:`IK_MAJOR_ITERATIONS`).
    ``newton_first``: :meth:`solve_ik` tries damped Newton steps from the seed before SNOPT.
    ``extra_shapes``: more collision geometry of the environment, body name -> a shape posed in W,
    each welded as its own body (a collision checker's filters then switch it on and off alone).
    """

    def __init__(self, world, preshape: Preshape = OPEN_HAND, include_objects: bool = True,
                 ik_iterations: int | None = None, newton_first: bool = False,
                 extra_shapes: Mapping[str, Shape] | None = None) -> None:
        self.newton_first = bool(newton_first)
        builder = RobotDiagramBuilder(time_step=0.0)
        self.robot: WamBh280 = add_plant_contents(builder.plant(), world, weld_objects=True,
                                                  include_objects=include_objects)
        self.plant: MultibodyPlant = builder.plant()
        for name, shape in (extra_shapes or {}).items():
            body = self.plant.AddRigidBody(name, self.plant.AddModelInstance(name))
            self.plant.WeldFrames(self.plant.world_frame(), body.body_frame())
            self.plant.RegisterCollisionGeometry(body, RigidTransform(), shape, name,
                                                 CoulombFriction(0.5, 0.5))
        self.plant.Finalize()
        self.diagram: RobotDiagram = builder.Build()
        self.world = world
        self.preshape = preshape
        self._context = self.diagram.CreateDefaultContext()
        self._plant_context = self.plant.GetMyMutableContextFromRoot(self._context)
        set_hand(self.plant, self._plant_context, self.robot, preshape.spread, preshape.proximal)
        self._q_hand = self.plant.GetPositions(self._plant_context, self.robot.hand).copy()
        self._checker: SceneGraphCollisionChecker | None = None
        self._snopt = SnoptSolver()
        self._snopt_options = SolverOptions()  # ik_iterations: SNOPT's major iterations (None: its default)
        if ik_iterations is not None:
            self._snopt_options.SetOption(SnoptSolver.id(), "Major iterations limit", int(ik_iterations))
        marker = np.zeros(self.plant.num_velocities())
        self.plant.SetVelocitiesInArray(self.robot.arm, np.ones(7), marker)
        self._arm_v = np.flatnonzero(marker)  # the arm's columns of the hand's Jacobian

    # configuration vectors: the plant's q is [arm (7), hand]
    def full_q(self, q_arm: np.ndarray) -> np.ndarray:
        q = np.zeros(self.plant.num_positions())
        self.plant.SetPositionsInArray(self.robot.arm, q_arm, q)
        self.plant.SetPositionsInArray(self.robot.hand, self._q_hand, q)
        return q

    def hand_pose(self, q_arm: np.ndarray) -> RigidTransform:
        """X_WH at arm configuration ``q_arm``."""
        self.plant.SetPositions(self._plant_context, self.full_q(q_arm))
        return self.robot.hand_frame.CalcPoseInWorld(self._plant_context)

    def solve_ik(
        self,
        X_WH: RigidTransform,
        q_seed: np.ndarray | None = None,
        position_tol: float = 1e-3,
        angle_tol: float = 1e-2,
        min_distance: float | None = None,
        stay_close: float = 1.0,
        restarts: int = 12,
        newton: bool | None = None,
    ) -> IkResult:
        """Arm configuration putting H at ``X_WH`` (within the tolerances), near ``q_seed``.

        With ``newton_first`` (or ``newton``; and no ``min_distance``), damped Newton steps from the
        seed first (:meth:`track`); then SNOPT from the seed; if that fails, from the seed and then from
        fixed pseudo-random seeds with a loose orientation bound first, then the
        requested one (palm-forward poses near the body are hard to reach straight
        from a far seed). Deterministic.
        """
        q_seed = WAM_HOME if q_seed is None else np.asarray(q_seed, dtype=float)
        if min_distance is None and stay_close > 0 and (self.newton_first if newton is None else newton):
            # a seed at or near the target: damped Newton steps reach what SNOPT's closest-to-the-seed
            # solution is (``bench rearrangement``'s Table 4.1 scenes: 148 of 404 solves, 98 % within
            # 0.05 rad of SNOPT's, in ~0.3 ms instead of ~3 ms). Not the default: SNOPT stops on the
            # tolerance box's edge nearest the seed, Newton near its centre, and a plan played in
            # physics can tell (tests/demos/test_rearrangement_demo.py's hand-made carry, on the edge
            # of its 4 cm tolerance with SNOPT's waypoints, slips out of it with Newton's, which
            # differ by at most 0.016 rad)
            near = self.track(X_WH, q_seed, position_tol, angle_tol)
            if near is not None:
                return near
        elif min_distance is None:  # a seed already at the target: SNOPT's answer too (feasible, the
            there = self.track(X_WH, q_seed, position_tol, angle_tol, iterations=0)  # cost's minimum)
            if there is not None:
                return there
        result = self._solve_ik_once(X_WH, q_seed, q_seed, position_tol, angle_tol, min_distance, stay_close)
        if result.success:
            return result
        for seed in [q_seed, *_RESTART_SEEDS[:restarts]]:
            loose = self._solve_ik_once(X_WH, seed, seed, 10 * position_tol, 0.3, None, 0.0)
            if not loose.success:
                continue
            tight = self._solve_ik_once(X_WH, loose.q, q_seed, position_tol, angle_tol, min_distance,
                                        stay_close)
            if tight.success:
                return tight
        return result

    def _solve_ik_once(self, X_WH, q_guess, q_near, position_tol, angle_tol, min_distance, stay_close
                       ) -> IkResult:
        ik = InverseKinematics(self.plant, self._plant_context, with_joint_limits=True)
        q = ik.q()
        prog = ik.get_mutable_prog()
        arm = self._arm_indices()
        guess = self.full_q(q_guess)
        others = np.setdiff1d(np.arange(self.plant.num_positions()), arm)
        if len(others):
            prog.AddBoundingBoxConstraint(guess[others], guess[others], q[others])
        p = X_WH.translation()
        ik.AddPositionConstraint(self.robot.hand_frame, [0, 0, 0], self.plant.world_frame(),
                                 p - position_tol, p + position_tol)
        ik.AddOrientationConstraint(self.robot.hand_frame, RotationMatrix(), self.plant.world_frame(),
                                    X_WH.rotation(), angle_tol)
        if min_distance is not None:
            ik.AddMinimumDistanceLowerBoundConstraint(min_distance)
        if stay_close > 0:
            prog.AddQuadraticErrorCost(stay_close * np.eye(7), q_near, q[arm])
        prog.SetInitialGuess(q, guess)
        result = (self._snopt.Solve(prog, None, self._snopt_options) if self._snopt.enabled()
                  else Solve(prog))
        q_arm = result.GetSolution(q)[arm]
        if not result.is_success():
            return IkResult(False, q_arm, f"IK failed ({result.get_solution_result().name})")
        return IkResult(True, q_arm)

    def track(self, X_WH: RigidTransform, q_near: np.ndarray, position_tol: float = 1e-3,
              angle_tol: float = 1e-2, iterations: int = TRACK_ITERATIONS) -> IkResult | None:
        """The arm configuration putting H at ``X_WH`` by damped Newton steps on the hand's
        Jacobian from ``q_near`` (a nearby solution: the previous waypoint of a path), within a
        tenth of the tolerances and the joint limits; None where they do not converge (then use
        :meth:`solve_ik`)."""
        plant, ctx, frame = self.plant, self._plant_context, self.robot.hand_frame
        cols = self._arm_v
        q = np.asarray(q_near, dtype=float).copy()
        if np.any(q < WAM_POSITION_LOWER) or np.any(q > WAM_POSITION_UPPER):
            return None
        free = np.ones(7, dtype=bool)  # a joint that reaches its limit stays there (as SNOPT's would)
        R_target, p_target = X_WH.rotation(), X_WH.translation()
        for i in range(iterations + 1):
            plant.SetPositions(ctx, self.full_q(q))
            X = frame.CalcPoseInWorld(ctx)
            e_p = p_target - X.translation()
            aa = (R_target @ X.rotation().inverse()).ToAngleAxis()
            if i == 0 and np.all(np.abs(e_p) <= position_tol + 1e-9) and aa.angle() <= angle_tol + 1e-9:
                return IkResult(True, q)  # already there within the tolerances (SNOPT's answer too)
            if np.linalg.norm(e_p) < 0.1 * position_tol and aa.angle() < 0.1 * angle_tol:
                return IkResult(True, q)
            J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, frame, np.zeros(3),
                                                  plant.world_frame(), plant.world_frame())[:, cols[free]]
            e = np.concatenate([aa.axis() * aa.angle(), e_p])
            dq = J.T @ np.linalg.solve(J @ J.T + TRACK_DAMPING**2 * np.eye(6), e)
            if np.max(np.abs(dq)) > TRACK_MAX_STEP:  # near a singular posture: leave it to SNOPT
                return None
            q[free] += dq
            clipped = np.clip(q, WAM_POSITION_LOWER, WAM_POSITION_UPPER)
            free &= clipped == q
            q = clipped
            if np.count_nonzero(free) < 6:
                return None
        return None

    def _arm_indices(self) -> np.ndarray:
        marker = np.zeros(self.plant.num_positions())
        self.plant.SetPositionsInArray(self.robot.arm, np.ones(7), marker)
        return np.flatnonzero(marker)

    def straight_path(
        self,
        X_WH_start: RigidTransform,
        direction: np.ndarray,
        distance: float,
        step: float = 0.01,
        q_seed: np.ndarray | None = None,
        max_joint_step: float = 0.25,
        min_distance: float | None = None,
        restarts: int = 12,
        first_restarts: int = 12,
    ) -> PathResult:
        """IK along a straight hand path from ``X_WH_start`` moving ``distance`` (m) along
        the world ``direction``, orientation fixed. Each waypoint is seeded from the
        previous solution; a jump above ``max_joint_step`` (rad) counts as a failure.
        ``restarts``: :meth:`solve_ik`'s restarts per waypoint after the first (fewer fail faster);
        ``first_restarts``: the first's (always SNOPT from the seed), which picks the arm's posture
        for the whole path; the others are tracked (:meth:`track`), SNOPT where that fails."""
        direction = np.asarray(direction, dtype=float)
        norm = np.linalg.norm(direction)
        if not (np.isfinite(direction).all() and norm > 0 and math.isfinite(distance) and distance >= 0):
            raise InputError("straight path: direction must be a non-zero finite vector, distance >= 0")
        n = max(1, math.ceil(distance / step))
        poses = [RigidTransform(X_WH_start.rotation(), X_WH_start.translation() + direction / norm * s)
                 for s in np.linspace(0.0, distance, n + 1)]
        qs: list[np.ndarray] = []
        # SNOPT picks the first waypoint's posture, which the whole path keeps (Newton's, a little
        # elsewhere in the arm's null space, lost Fig. 4.1's sweep: IK failed along it)
        first = self.solve_ik(poses[0], q_seed, min_distance=min_distance, restarts=first_restarts,
                              newton=False)
        if not first.success:
            return PathResult(False, np.zeros((0, 7)), poses, f"start pose unreachable: {first.reason}", 0)
        qs.append(first.q)
        for i, X in enumerate(poses[1:], start=1):
            res = self.track(X, qs[-1]) if min_distance is None else None
            if res is None:
                res = self.solve_ik(X, qs[-1], min_distance=min_distance, stay_close=10.0, restarts=restarts)
            if not res.success:
                return PathResult(False, np.array(qs), poses, f"waypoint {i}: {res.reason}", i)
            jump = float(np.max(np.abs(res.q - qs[-1])))
            if jump > max_joint_step:
                return PathResult(False, np.array(qs), poses,
                                  f"waypoint {i}: joint jump {jump:.2f} rad (path not continuous)", i)
            qs.append(res.q)
        return PathResult(True, np.array(qs), poses)

    # collision checking
    @property
    def checker(self) -> SceneGraphCollisionChecker:
        if self._checker is None:
            self._checker = SceneGraphCollisionChecker(
                model=self.diagram, robot_model_instances=[self.robot.arm, self.robot.hand],
                edge_step_size=0.02, env_collision_padding=0.0, self_collision_padding=0.0,
            )
        return self._checker

    def collision_free(self, q_arm: np.ndarray) -> bool:
        return bool(self.checker.CheckConfigCollisionFree(self.full_q(q_arm)))

    def path_collision_free(self, qs: np.ndarray) -> tuple[bool, int | None]:
        """Whether the piecewise-linear joint path is free; else the first bad segment."""
        full = [self.full_q(q) for q in qs]
        for i in range(len(full) - 1):
            if not self.checker.CheckEdgeCollisionFree(full[i], full[i + 1]):
                return False, i
        if len(full) == 1 and not self.checker.CheckConfigCollisionFree(full[0]):
            return False, 0
        return True, None

    def colliding_bodies(self, q_arm: np.ndarray, margin: float = 0.0) -> list[tuple[str, str]]:
        """Pairs of body names in collision (or closer than ``margin``) at ``q_arm``."""
        self.plant.SetPositions(self._plant_context, self.full_q(q_arm))
        query = self.plant.get_geometry_query_input_port().Eval(self._plant_context)
        inspector = query.inspector()
        pairs = set()
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(margin):
            if pair.distance >= margin:
                continue
            names = tuple(self.plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
                          for g in (pair.id_A, pair.id_B))
            pairs.add(tuple(sorted(names)))
        return sorted(pairs)


#: Fixed restart seeds for IK (a seeded generator: reproducible across runs).
_RESTART_SEEDS = list(np.random.default_rng(20130501).uniform(WAM_POSITION_LOWER, WAM_POSITION_UPPER,
                                                              size=(24, 7)))
