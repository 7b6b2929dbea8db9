"""Go-through-anything GoTo vs minimum-constraint-removal GoTo on goals inside clutter.

For each scene, the goal is the hand at an object (palm at its centre, facing away from the robot,
6 cm above its support): no free path exists, and any path penetrates that object. Both planners
run with the same seeds; reported per run: success, the movable objects the path collides with at
their mean poses (exact, Drake point-pair penetration at the checker's edge step), those the
volumes report (Volume(robot, tau) against each uncertainty volume), and planning seconds.

    PYTHONPATH=. python tools/compare_goto_mcr.py [--seeds 3] [--json]
"""

import argparse
import itertools
import json
import math
import sys

import numpy as np

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import WAM_HOME
from drake_push.planning.goto import GoToPlanner
from drake_push.planning.goto_mcr import MinConstraintGoTo
from drake_push.plant.kinematics import push_hand_pose
from drake_push.scenario.resolve import load_world

SCENES = [("table_push", "target"), ("table_push", "shaker"), ("clutter_shelf", "target"),
          ("clutter_shelf", "shaker")]


def collided(mcr: MinConstraintGoTo, path: np.ndarray) -> list[str]:
    mask = 0
    for a, b in itertools.pairwise(path):
        mask |= mcr.edge_label(a, b)
    return mcr.names_of(mask)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = []
    for scene, goal_object in SCENES:
        world = load_world(DIAGRAMS_DIR / f"{scene}.yaml")
        goto = GoToPlanner(world)
        mcr = MinConstraintGoTo(goto)
        obj = world.objects[goal_object]
        p_WB = world.X_WB.translation()
        direction = math.atan2(obj.pose[1] - p_WB[1], obj.pose[0] - p_WB[0])
        home = np.array(WAM_HOME if world.initial_arm_q is None else world.initial_arm_q)
        ik = goto.model.solve_ik(push_hand_pose([obj.pose[0], obj.pose[1], obj.z + 0.06], direction), home)
        if not ik.success:
            print(f"{scene}/{goal_object}: goal unreachable ({ik.reason})", file=sys.stderr)
            continue
        for seed in range(args.seeds):
            for name in ("through_anything", "min_constraint"):
                r = (goto.plan(home, ik.q, seed=seed, penetrate="always") if name == "through_anything"
                     else mcr.plan(home, ik.q, seed=seed))
                rows.append({"scene": scene, "goal_at": goal_object, "planner": name, "seed": seed,
                             "success": r.success, "reason": r.reason,
                             "collided": collided(mcr, r.path) if r.success else [],
                             "penetrated": r.penetrated, "planning_s": round(r.planning_s, 3)})
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    for row in rows:
        print(f"{row['scene']:14s} {row['goal_at']:8s} {row['planner']:17s} seed {row['seed']} "
              f"ok={row['success']!s:5s} collided={len(row['collided'])} {row['collided']} "
              f"penetrated={len(row['penetrated'])} {row['penetrated']} {row['planning_s']:.2f} s")
    for name in ("through_anything", "min_constraint"):
        mine = [r for r in rows if r["planner"] == name]
        ok = [r for r in mine if r["success"]]
        if ok:
            print(f"{name}: solved {len(ok)}/{len(mine)}, collided mean "
                  f"{np.mean([len(r['collided']) for r in ok]):.2f}, penetrated mean "
                  f"{np.mean([len(r['penetrated']) for r in ok]):.2f}, planning s mean "
                  f"{np.mean([r['planning_s'] for r in ok]):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
