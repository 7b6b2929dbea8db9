"""The abstract object-search problem (thesis ch. 5.2-5.3) and its expected time (eq. 5.1).

A scene holds objects ``o`` with removal times ``T(o)``. The target hides,
uniformly, somewhere in a set of occluded volumes; each volume is occluded
*jointly* by a set of objects and becomes visible once all of them are gone.
Object ``o`` is accessible once every object in ``blocked_by(o)`` is gone.

An arrangement ``A = (o_1, ..., o_n)`` removes every object once. With
``V_A(o_i)`` the volume that becomes visible when ``o_i`` goes (given that
``o_1..o_{i-1}`` are gone) and ``V`` the total occluded volume, the expected
time to find the target is (eq. 5.1)

    E(A) = sum_i  V_A(o_i) / V  *  sum_{j<=i} T(o_j).

Grouping by volume instead of by step, ``E(A) = sum_v P_v C_A(v)`` with
``P_v = volume_v / V`` and ``C_A(v)`` the time at which the last occluder of
``v`` is removed. Both forms are evaluated with numpy over whole batches of
arrangements; the planners use the incremental form

    E(A) = sum_i  T(o_i) * (1 - revealed(o_1..o_{i-1}) / V),

an additive path cost over states "set of removed objects" (bitmasks).

Objects are indexed ``0..n-1`` in the order given; bitmask bit ``i`` is object ``i``.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from drake_push.core.errors import InputError
from drake_push.core.inputs import excerpt
from drake_push.planning.result import PlanResult

#: Relative tolerance under which remaining probability counts as zero.
PROB_EPS = 1e-12

#: Largest removal time of one object (s): a day. With at most :data:`MAX_OBJECTS` objects
#: every sum of times stays far inside a float.
MAX_TIME = 86400.0

#: Most objects in one problem.
MAX_OBJECTS = 10000

#: Most cells of the (volume groups x objects) occluder table (one byte each): 32 MiB.
MAX_OCCLUDER_CELLS = 2**25


@dc.dataclass(frozen=True, eq=False)
class SearchProblem:
    """Objects with removal times and accessibility, and jointly occluded volumes.

    Build it with :meth:`build` (validates, merges volumes with the same
    occluder set) or :meth:`from_dict` (the JSON form of ``search solve``).

    Attributes:
        names: object names, index i is bit i.
        times: removal time T of each object, seconds, shape (n,).
        blocked_by: per object, bitmask of the objects that must go first.
        occluders: (K, n) bool, ``occluders[v, o]``: object o occludes volume v.
        volumes: (K,) occluded volume of each group (any consistent unit).
    """

    names: tuple[str, ...]
    times: np.ndarray
    blocked_by: tuple[int, ...]
    occluders: np.ndarray
    volumes: np.ndarray

    # ----------------------------------------------------------------- building
    @classmethod
    def build(
        cls,
        objects: Mapping[str, tuple[float, Iterable[str]]],
        volumes: Iterable[tuple[Iterable[str], float]],
        source: str = "problem",
    ) -> SearchProblem:
        """Validate and normalise: ``objects[name] = (time, blocked_by names)``,
        ``volumes = [(occluder names, volume), ...]``.

        Raises :class:`InputError` (one line) for unknown names, non-positive or
        non-finite times, negative or non-finite volumes, volumes without
        occluders, no volume at all, and cycles in ``blocked_by``.
        """
        names = tuple(objects)
        if not names:
            raise InputError(f"{source}: no objects")
        if len(names) > MAX_OBJECTS:
            raise InputError(f"{source}: {len(names)} objects, at most {MAX_OBJECTS}")
        index = {name: i for i, name in enumerate(names)}
        times = np.empty(len(names))
        blocked = []
        for i, name in enumerate(names):
            time, blockers = objects[name]
            label = _name(name)
            times[i] = _finite(time, f"{source}: objects.{label}.time")
            if not 0 < times[i] <= MAX_TIME:
                raise InputError(f"{source}: objects.{label}.time must be in (0, {MAX_TIME:g}] s,"
                                 f" got {excerpt(time)}")
            mask = 0
            for b in blockers:
                if b not in index:
                    raise InputError(f"{source}: objects.{label}.blocked_by names unknown object"
                                     f" {excerpt(b)}")
                if b == name:
                    raise InputError(f"{source}: objects.{label} is blocked_by itself")
                mask |= 1 << index[b]
            blocked.append(mask)
        groups: dict[frozenset[int], float] = {}
        for k, (occ_names, volume) in enumerate(volumes):
            occ = set()
            for o in occ_names:
                if o not in index:
                    raise InputError(f"{source}: volumes[{k}].occluders names unknown object {excerpt(o)}")
                occ.add(index[o])
            if not occ:
                raise InputError(
                    f"{source}: volumes[{k}] has no occluders (a visible volume cannot hide the target)"
                )
            vol = _finite(volume, f"{source}: volumes[{k}].volume")
            if vol < 0:
                raise InputError(f"{source}: volumes[{k}].volume must be >= 0, got {excerpt(volume)}")
            key = frozenset(occ)
            groups[key] = groups.get(key, 0.0) + vol
            if not math.isfinite(groups[key]):
                raise InputError(f"{source}: volumes[{k}].volume: the volumes sum to more than a float"
                                 f" holds ({excerpt(volume)}); use a smaller unit")
        groups = {k: v for k, v in groups.items() if v > 0}
        if not math.isfinite(sum(groups.values())):
            raise InputError(f"{source}: volumes: the volumes sum to more than a float holds; use a"
                             " smaller unit")
        if not groups:
            raise InputError(f"{source}: no occluded volume at all (the target cannot be hidden)")
        cycle = _find_cycle(blocked)
        if cycle:
            path = " -> ".join(_name(names[i]) for i in cycle[:8]) + (" -> ..." if len(cycle) > 8 else "")
            raise InputError(f"{source}: blocked_by has a cycle: {path}")
        keys = list(groups)
        if len(keys) * len(names) > MAX_OCCLUDER_CELLS:
            raise InputError(f"{source}: {len(keys)} distinct occluder sets x {len(names)} objects is more"
                             f" than {MAX_OCCLUDER_CELLS} cells")
        occluders = np.zeros((len(keys), len(names)), dtype=bool)
        for v, key in enumerate(keys):
            occluders[v, sorted(key)] = True
        vols = np.array([groups[k] for k in keys])
        return cls(names, times, tuple(blocked), occluders, vols)

    @classmethod
    def from_dict(cls, data: Any, source: str = "problem") -> SearchProblem:
        """The JSON form: ``{"objects": {"A": {"time": 2.0, "blocked_by": ["B"]}},
        "volumes": [{"occluders": ["A", "B"], "volume": 0.5}]}`` (optional
        top-level ``"description"``)."""
        if not isinstance(data, dict):
            raise InputError(f"{source}: top level must be a JSON object")
        _only_keys(data, {"objects", "volumes", "description"}, source)
        if not isinstance(data.get("description", ""), str):
            raise InputError(f"{source}: 'description' must be a string")
        objects = data.get("objects")
        vols = data.get("volumes")
        if not isinstance(objects, dict) or not objects:
            raise InputError(f"{source}: 'objects' must be a non-empty object of name -> entry")
        if not isinstance(vols, list):
            raise InputError(f"{source}: 'volumes' must be a list")
        parsed_objects = {}
        for name, entry in objects.items():
            where = f"{source}: objects.{_name(name)}"
            if not isinstance(entry, dict):
                raise InputError(f"{where} must be an object with 'time' (and 'blocked_by')")
            _only_keys(entry, {"time", "blocked_by"}, where)
            if "time" not in entry:
                raise InputError(f"{where} has no 'time'")
            blockers = entry.get("blocked_by", [])
            if not isinstance(blockers, list) or not all(isinstance(b, str) for b in blockers):
                raise InputError(f"{where}.blocked_by must be a list of object names")
            parsed_objects[name] = (entry["time"], blockers)
        parsed_volumes = []
        for k, entry in enumerate(vols):
            where = f"{source}: volumes[{k}]"
            if not isinstance(entry, dict):
                raise InputError(f"{where} must be an object with 'occluders' and 'volume'")
            _only_keys(entry, {"occluders", "volume"}, where)
            occ = entry.get("occluders")
            if not isinstance(occ, list) or not all(isinstance(o, str) for o in occ):
                raise InputError(f"{where}.occluders must be a list of object names")
            if "volume" not in entry:
                raise InputError(f"{where} has no 'volume'")
            parsed_volumes.append((occ, entry["volume"]))
        return cls.build(parsed_objects, parsed_volumes, source)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (volumes merged by occluder set)."""
        return {
            "objects": {
                name: {"time": float(self.times[i]), "blocked_by": self.names_of(self.blocked_by[i])}
                for i, name in enumerate(self.names)
            },
            "volumes": [
                {"occluders": [self.names[o] for o in np.flatnonzero(row)], "volume": float(v)}
                for row, v in zip(self.occluders, self.volumes, strict=True)
            ],
        }

    # ------------------------------------------------------------ derived data
    @property
    def n(self) -> int:
        return len(self.names)

    @property
    def total_volume(self) -> float:
        return float(self.volumes.sum())

    @property
    def probabilities(self) -> np.ndarray:
        """P_v = volume_v / V: the target is uniform over the occluded volume."""
        return self.volumes / self.volumes.sum()

    @property
    def occluder_masks(self) -> tuple[int, ...]:
        """Per volume, the bitmask of its occluders."""
        weights = [1 << i for i in range(self.n)]
        return tuple(sum(w for w, f in zip(weights, row, strict=True) if f) for row in self.occluders)

    def names_of(self, mask: int) -> list[str]:
        return [self.names[i] for i in range(self.n) if mask >> i & 1]

    def indices(self, order: Sequence[str | int]) -> np.ndarray:
        """Object indices of an order given by names or indices."""
        lookup = {name: i for i, name in enumerate(self.names)}
        try:
            return np.array([o if isinstance(o, int | np.integer) else lookup[o] for o in order],
                            dtype=np.int64)
        except KeyError as exc:
            raise ValueError(f"unknown object {exc.args[0]!r} in order") from None

    def accessible(self, removed: int) -> list[int]:
        """Objects not yet removed whose blockers are all removed."""
        return [i for i in range(self.n)
                if not removed >> i & 1 and self.blocked_by[i] & ~removed == 0]

    def order_violation(self, order: Sequence[str | int]) -> str | None:
        """Why ``order`` is not a valid arrangement (None when it is): every object
        exactly once, each only after all of its blockers."""
        idx = self.indices(order)
        if sorted(idx.tolist()) != list(range(self.n)):
            return "not a permutation of all objects"
        removed = 0
        for i in idx.tolist():
            missing = self.blocked_by[i] & ~removed
            if missing:
                return f"{self.names[i]} removed before its blockers {self.names_of(missing)}"
            removed |= 1 << i
        return None

    def subproblem(self, objects: Sequence[int], rows: np.ndarray | None = None) -> SearchProblem:
        """The problem restricted to ``objects`` (a union of connected components:
        their blockers and the occluders of their volumes must lie inside). ``rows``: the
        indices of the volumes those objects occlude, when the caller knows them (they are then
        not searched for, which makes one call cost the size of the part, not of the problem)."""
        objects = list(objects)
        if rows is None:
            inside = np.zeros(self.n, dtype=bool)
            inside[objects] = True
            rows = np.flatnonzero(self.occluders[:, inside].any(axis=1))
        part = self.occluders[rows]
        cols = part[:, objects]
        if int(cols.sum()) != int(part.sum()):
            raise ValueError("subproblem: a volume has occluders outside the object set")
        remap = {o: k for k, o in enumerate(objects)}
        blocked = []
        for o in objects:
            mask = 0
            for b in set_bits(self.blocked_by[o]):
                if b not in remap:
                    raise ValueError("subproblem: a blocker lies outside the object set")
                mask |= 1 << remap[b]
            blocked.append(mask)
        return SearchProblem(tuple(self.names[o] for o in objects), self.times[objects].copy(),
                             tuple(blocked), cols.copy(), self.volumes[rows].copy())

    def components(self) -> list[list[int]]:
        """Connected components of the graph whose edges join an object to its
        blockers and the joint occluders of each volume (thesis Algorithm 3),
        each sorted, listed by smallest member."""
        parent = list(range(self.n))

        def find(a: int) -> int:
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        def union(a: int, b: int) -> None:
            ra, rb = find(a), find(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)

        for o in range(self.n):
            for b in set_bits(self.blocked_by[o]):
                union(o, b)
        first = self.occluders.argmax(axis=1)  # every volume has an occluder
        for v, o in zip(*np.nonzero(self.occluders), strict=True):
            union(int(first[v]), int(o))
        comps: dict[int, list[int]] = {}
        for o in range(self.n):
            comps.setdefault(find(o), []).append(o)
        return sorted(comps.values(), key=lambda c: c[0])


# ------------------------------------------------------------------ eq. 5.1
def revealed_per_step(problem: SearchProblem, order: Sequence[str | int]) -> np.ndarray:
    """V_A(o_i) / V for each step i of a full arrangement: the probability mass
    revealed when ``o_i`` is removed."""
    idx = problem.indices(order)
    pos = np.empty(problem.n, dtype=np.int64)
    pos[idx] = np.arange(len(idx))
    step = np.where(problem.occluders, pos[None, :], -1).max(axis=1)
    return np.bincount(step, weights=problem.probabilities, minlength=problem.n)


def expected_time(problem: SearchProblem, order: Sequence[str | int]) -> float:
    """Thesis eq. 5.1 for a full arrangement (every object once, accessibility not checked)."""
    idx = problem.indices(order)
    if sorted(idx.tolist()) != list(range(problem.n)):
        raise ValueError("expected_time needs a permutation of all objects")
    return float(revealed_per_step(problem, idx) @ np.cumsum(problem.times[idx]))


def expected_times(problem: SearchProblem, orders: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """Eq. 5.1 for a batch of arrangements, shape (B, n) of object indices -> (B,)."""
    orders = np.asarray(orders, dtype=np.int64)
    out = np.empty(len(orders))
    P = problem.probabilities
    for start in range(0, len(orders), chunk):
        block = orders[start:start + chunk]
        pos = np.argsort(block, axis=1)  # inverse permutation: position of each object
        step = np.where(problem.occluders[None], pos[:, None, :], -1).max(axis=2)  # (b, K)
        finish = np.cumsum(problem.times[block], axis=1)  # (b, n): time when step i ends
        out[start:start + chunk] = np.take_along_axis(finish, step, axis=1) @ P
    return out


# ---------------------------------------------------------------- results
@dc.dataclass(kw_only=True)
class SearchPlan(PlanResult):
    """A search planner's answer: an arrangement and its expected time, or why none.

    ``planner`` is the algorithm. With ``success`` False, ``order`` and
    ``expected_time`` are None and ``reason`` says why (an A* limit, for example).
    ``stats`` holds the planner's counters (A* expansions, component sizes).
    """

    order: tuple[str, ...] | None = None
    expected_time: float | None = None
    stats: dict[str, Any] = dc.field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The plan as ``search solve --json`` prints it (``failure``: the reason, if any)."""
        out: dict[str, Any] = {
            "order": list(self.order) if self.order is not None else None,
            "expected_time": self.expected_time,
            "planning_time_s": self.planning_s,
        }
        if not self.success:
            out["failure"] = self.reason
        return out


def complete_order(problem: SearchProblem, prefix: Sequence[int]) -> list[int]:
    """Extend an accessible prefix to a full arrangement with the objects that
    reveal nothing more (they do not change eq. 5.1), each as soon as it is
    accessible, lowest index first."""
    order = list(prefix)
    removed = 0
    for i in order:
        removed |= 1 << i
    while len(order) < problem.n:
        nxt = problem.accessible(removed)[0]  # exists: blocked_by is acyclic
        order.append(nxt)
        removed |= 1 << nxt
    return order


# ---------------------------------------------------------------- helpers
def set_bits(mask: int) -> list[int]:
    """Indices of the set bits of ``mask``, lowest first (cost: the number of bits set)."""
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def _finite(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where} must be a number, got {excerpt(value)}")
    try:
        v = float(value)
    except OverflowError:
        raise InputError(f"{where} must be finite, got {excerpt(value)}") from None
    if not math.isfinite(v):
        raise InputError(f"{where} must be finite, got {v}")
    return v


def _name(name: Any) -> str:
    """An object name as quoted in a message (at most a short excerpt)."""
    text = str(name)
    return text if len(text) <= 40 and text.isprintable() else excerpt(text)


def _only_keys(entry: dict, allowed: set[str], where: str) -> None:
    extra = sorted(set(entry) - allowed)
    if extra:
        raise InputError(f"{where}: unknown key {excerpt(extra[0])} (allowed: {', '.join(sorted(allowed))})")


def _find_cycle(blocked: Sequence[int]) -> list[int] | None:
    """A cycle in the blocked_by relation as [a, b, ..., a], or None."""
    n = len(blocked)
    state = [0] * n  # 0 new, 1 on stack, 2 done
    for root in range(n):
        if state[root]:
            continue
        stack = [(root, iter([b for b in range(n) if blocked[root] >> b & 1]))]
        path = [root]
        state[root] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                state[node] = 2
                stack.pop()
                path.pop()
            elif state[nxt] == 1:
                return [*path[path.index(nxt):], nxt]
            elif state[nxt] == 0:
                state[nxt] = 1
                path.append(nxt)
                stack.append((nxt, iter([b for b in range(n) if blocked[nxt] >> b & 1])))
    return None
