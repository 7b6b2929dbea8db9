"""Minimum-constraint-removal GoTo (Hauser 2012; beyond the thesis, its section 4.4).

When no free path exists, the go-through-anything GoTo (:class:`~drake_push.planning.goto.GoToPlanner`
with ``penetrate="if_blocked"``) returns whatever path the RRT finds with the movable objects
ignored, and so may sweep through objects it need not have touched: the thesis names those
spurious moves as its main source of longer plans and failures. This GoTo instead finds, on a
roadmap, the path through the *fewest* movable objects.

The roadmap (a PRM): the start, the goal and ``samples`` seeded uniform joint samples that are free
of the immovable world (furniture, obstacles, immovable objects, the objects in ``avoid``), each
joined to its ``k`` nearest neighbours (joint-space Euclidean). Every node carries its *label*: the
set of movable objects the robot collides with there (Drake's point-pair penetration query on the
planning model, objects at their mean poses), as a bit mask. An edge's label is the union of the
labels of the configurations the checker's edge check visits (0.02 rad steps); an edge is usable
when those configurations are free of the immovable world.

The search is over (node, label set) states, ordered by the number of objects in the set, then by
path length, with a state dropped when its node was already reached with a subset of its set:
the first time the goal is popped its set is the smallest cover on the roadmap. Edges are
evaluated lazily (Lazy PRM): the search first takes each unevaluated edge as usable with the union
of its end labels (a lower bound on its true label); the edges of the path it returns are then
evaluated, and the search repeats until its path consists of evaluated edges only, which makes the
path's cover exact and minimal on the roadmap.

The path is then shortcut with segments that stay free of the immovable world and add no object
to its set, and its penetrated objects are reported, as for every GoTo, from the volumes
(Volume(robot, tau) against each object's uncertainty volume): the search minimises collisions at
the mean poses; the volumes may add objects that are only near the path.

Not supported here: a held object (use :class:`GoToPlanner` for moves with an object in the hand).

Measured (2-core dev machine, ``tools/compare_goto_mcr.py``, 3 seeds): into the juice bottle at the
back of ``clutter_shelf.yaml``, go-through-anything collides with 2, 3, 3 objects (0.3 s each), this
GoTo with 2, 2, 2 (1.3-2.4 s: 300 samples, k = 10; the lazy search repeats ~85 times); on
``table_push.yaml`` both take the straight segment and tie.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Iterable, Mapping

import numpy as np
from scipy.spatial import cKDTree

from drake_push.core.robot_facts import WAM_POSITION_LOWER, WAM_POSITION_UPPER
from drake_push.planning.goto import GoToPlanner, GoToResult, shortcut
from drake_push.planning.volumes import densify_path


class MinConstraintGoTo:
    """Minimum-constraint-removal GoTo on top of a :class:`GoToPlanner` (its model, checker, grid and
    object volumes are shared)."""

    def __init__(self, goto: GoToPlanner) -> None:
        self.goto = goto
        model = goto._model
        plant = model.plant
        inspector = plant.get_geometry_query_input_port().Eval(model._plant_context).inspector()
        self.names = list(goto._object_bodies)  # bit i: movable object names[i]
        self._object_bit: dict = {}
        for i, name in enumerate(self.names):
            for g in plant.GetCollisionGeometriesForBody(goto._object_bodies[name]):
                self._object_bit[g] = 1 << i
        self._robot_geometry = {g for body in goto._robot_bodies
                                for g in plant.GetCollisionGeometriesForBody(body)}
        self._inspector = inspector

    def names_of(self, mask: int) -> list[str]:
        return [n for i, n in enumerate(self.names) if mask >> i & 1]

    def label(self, q: np.ndarray) -> int:
        """Bit mask of the movable objects (at their mean poses) the robot penetrates at ``q``."""
        m = self.goto._model
        m.plant.SetPositions(m._plant_context, m.full_q(q))
        query = m.plant.get_geometry_query_input_port().Eval(m._plant_context)
        mask = 0
        for pair in query.ComputePointPairPenetration():
            a, b = pair.id_A, pair.id_B
            if a in self._robot_geometry:
                mask |= self._object_bit.get(b, 0)
            elif b in self._robot_geometry:
                mask |= self._object_bit.get(a, 0)
        return mask

    def edge_label(self, qa: np.ndarray, qb: np.ndarray) -> int:
        """Union of the labels along the segment at the checker's edge step."""
        mask = 0
        for q in densify_path(self.goto._model, np.array([qa, qb])):
            mask |= self.label(q)
        return mask

    def plan(self, q_start, q_goal, *, seed: int = 0, samples: int = 300, k: int = 10,
             avoid: Iterable[str] = (), try_free_first: bool = True, seed_with_rrt: bool = True,
             local_fraction: float = 0.3, local_sigma: float = 0.3, time_limit: float = 10.0,
             shortcut_tries: int = 30, compute_volume: bool = True, near: Iterable[str] = (),
             moved: Mapping[str, np.ndarray] | None = None,
             reached: Mapping[str, np.ndarray] | None = None) -> GoToResult:
        """A joint path through the fewest movable objects (``planner="goto_mcr"``).

        With ``try_free_first``, a free RRT-Connect GoTo first (``time_limit`` for it is a tenth
        of the whole); if it finds a path that is returned. ``avoid``: movable objects that count as
        immovable. ``samples``, ``k``: the roadmap's size and connectivity; ``seed`` seeds its
        samples and the shortcutting; ``local_fraction`` of the samples are drawn from normal
        distributions (``local_sigma`` rad) about the start and the goal, the rest uniformly in the
        joint limits. With ``seed_with_rrt`` the roadmap also holds the go-through-anything
        RRT-Connect path (its waypoints joined in order), so the cover found is never larger than
        that path's. ``time_limit`` (s) bounds the whole call; when it runs out the
        result fails with a reason. ``near``, ``moved``, ``reached``: as for
        :meth:`GoToPlanner.plan <drake_push.planning.goto.GoToPlanner.plan>`.
        """
        t0 = time.perf_counter()
        goto = self.goto
        q_start, q_goal, avoid = goto.checked_query(q_start, q_goal, avoid, "GoTo (MCR)")
        near = frozenset({*near, *(reached or {})})
        timings: dict[str, float] = {}
        if try_free_first:
            free = goto.plan(q_start, q_goal, seed=seed, time_limit=time_limit / 10, penetrate="never",
                             avoid=avoid, shortcut_tries=shortcut_tries, compute_volume=compute_volume,
                             near=near, moved=moved, reached=reached)
            timings["rrt free"] = free.timings["total"]
            if free.success:
                free.planner = "goto_mcr"
                free.timings = {**timings, "total": time.perf_counter() - t0}
                return free

        ignored = [n for n in self.names if n not in avoid]
        try:
            goto._place_moved(moved)  # obstacles of the roadmap too
            goto._place_reached(reached)
            goto._set_ignored(ignored)
            seed_path = None
            if seed_with_rrt:
                tr = time.perf_counter()
                seed_path, _, _, _ = goto._rrt(q_start, q_goal, tuple(ignored), seed,
                                               max(0.0, (t0 + time_limit - tr) / 4), 20_000,
                                               shortcut_tries, 1.0)
                timings["rrt through movable"] = time.perf_counter() - tr
            ts = time.perf_counter()
            found = self._search(q_start, q_goal, seed, samples, k, t0 + time_limit, seed_path,
                                 local_fraction, local_sigma)
            timings["roadmap search"] = time.perf_counter() - ts
            if isinstance(found, str):
                timings["total"] = time.perf_counter() - t0
                return GoToResult(success=False, reason=f"min-constraint roadmap: {found}",
                                  planner="goto_mcr", timings=timings)
            raw, mask = found
            rng = np.random.default_rng(seed)

            def edge_ok(qa, qb):  # free of the immovable world, and no new object
                return goto._edge_free(qa, qb) and (self.edge_label(qa, qb) & ~mask) == 0

            ts = time.perf_counter()
            path = shortcut(raw, edge_ok, rng, shortcut_tries)
            timings["shortcut"] = time.perf_counter() - ts
        finally:
            goto._detach()
        result = GoToResult(success=True, planner="goto_mcr", path=path, through_movable=mask != 0,
                            raw_waypoints=len(raw), timings=timings)
        result.collided = self.names_of(mask)
        if compute_volume:
            goto.add_volume(result, avoid, near)
        timings["total"] = time.perf_counter() - t0
        return result

    def _search(self, q_start, q_goal, seed, samples, k, deadline, seed_path=None,
                local_fraction=0.3, local_sigma=0.3):
        """(waypoints, mask) of a minimum-cover roadmap path, or a failure reason."""
        goto = self.goto
        for label, q in (("start", q_start), ("goal", q_goal)):
            if np.any(q < WAM_POSITION_LOWER - 1e-9) or np.any(q > WAM_POSITION_UPPER + 1e-9):
                return f"{label} configuration outside the joint limits"
            if not goto._state_free(q):
                return f"{label} configuration collides with the immovable world or an avoided object"
        rng = np.random.default_rng(seed)
        nodes = [q_start, q_goal]
        chain: list[int] = []
        if seed_path is not None:  # the go-through-anything path: its waypoints, joined in order
            chain = [0, *range(2, len(seed_path)), 1]
            nodes.extend(seed_path[1:-1])
        n_local = round(local_fraction * samples)
        tries = 0
        while len(nodes) < samples + 2 + max(0, len(chain) - 2) and tries < 20 * samples:
            tries += 1
            if tries <= 2 * n_local:  # near the start or the goal (narrow places: shelves, clutter)
                q = rng.normal(nodes[tries % 2], local_sigma)
                if np.any(q < WAM_POSITION_LOWER) or np.any(q > WAM_POSITION_UPPER):
                    continue
            else:
                q = rng.uniform(WAM_POSITION_LOWER, WAM_POSITION_UPPER)
            if goto._state_free(q):
                nodes.append(q)
            if time.perf_counter() > deadline:
                return "time limit reached while sampling"
        Q = np.array(nodes)
        labels = [self.label(q) for q in Q]
        _, nbrs = cKDTree(Q).query(Q, k=min(k + 1, len(Q)))
        pairs = {(min(i, int(j)), max(i, int(j))) for i, row in enumerate(nbrs) for j in row[1:] if i != j}
        pairs |= {(min(a, b), max(a, b)) for a, b in itertools.pairwise(chain)}
        adjacency: dict[int, list[tuple[int, float]]] = {i: [] for i in range(len(Q))}
        bound: dict[tuple[int, int], int | None] = {}  # edge -> label (a lower bound until evaluated)
        for a, b in pairs:
            length = float(np.linalg.norm(Q[a] - Q[b]))
            adjacency[a].append((b, length))
            adjacency[b].append((a, length))
            bound[(a, b)] = bound[(b, a)] = labels[a] | labels[b]
        evaluated: set[tuple[int, int]] = set()

        while True:
            if time.perf_counter() > deadline:
                return "time limit reached while searching"
            path, mask = _min_cover_search(adjacency, labels, bound)
            if path is None:
                return (f"no path on a roadmap of {len(Q)} nodes free of the immovable world "
                        f"(k = {k})")
            lazy = [(min(a, b), max(a, b)) for a, b in itertools.pairwise(path)
                    if (min(a, b), max(a, b)) not in evaluated]
            if not lazy:
                return Q[path], mask
            for a, b in lazy:
                evaluated.add((a, b))
                bound[(a, b)] = bound[(b, a)] = (self.edge_label(Q[a], Q[b]) | labels[a] | labels[b]
                                                 if goto._edge_free(Q[a], Q[b]) else None)


def _min_cover_search(adjacency, labels, edge_labels):
    """Best-first search over (node, mask) from node 0 to node 1: fewest objects, then shortest.

    ``adjacency``: node -> [(neighbour, length)]; ``labels``: node -> mask; ``edge_labels[(u, v)]``:
    the edge's mask, None when it is blocked. Returns (node path, mask) or (None, 0).
    """
    heap = [(labels[0].bit_count(), 0.0, 0, labels[0])]
    reached: dict[int, list[int]] = {}
    parent: dict[tuple[int, int], tuple[int, int] | None] = {(0, labels[0]): None}
    best: dict[tuple[int, int], float] = {(0, labels[0]): 0.0}
    while heap:
        _, dist, u, mask = heapq.heappop(heap)
        seen = reached.setdefault(u, [])
        if dist > best[(u, mask)] or any(m & ~mask == 0 for m in seen):
            continue
        seen.append(mask)
        if u == 1:
            path, state = [], (u, mask)
            while state is not None:
                path.append(state[0])
                state = parent[state]
            return path[::-1], mask
        for v, length in adjacency[u]:
            lab = edge_labels[(u, v)]
            if lab is None:
                continue
            m2 = mask | lab
            if any(m & ~m2 == 0 for m in reached.get(v, ())):
                continue
            d2 = dist + length
            if best.get((v, m2), np.inf) <= d2:
                continue
            best[(v, m2)] = d2
            parent[(v, m2)] = (u, mask)
            heapq.heappush(heap, (m2.bit_count(), d2, v, m2))
    return None, 0
