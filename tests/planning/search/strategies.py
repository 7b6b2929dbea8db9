"""Hypothesis strategies for random abstract search problems."""

from hypothesis import strategies as st

from drake_push.planning.search.problem import SearchProblem


@st.composite
def problems(draw, min_objects: int = 1, max_objects: int = 6, max_volumes: int = 8):
    n = draw(st.integers(min_objects, max_objects))
    names = [f"o{i}" for i in range(n)]
    # blockers drawn from a random topological order -> acyclic by construction
    rank = draw(st.permutations(range(n)))
    objects = {}
    for i, name in enumerate(names):
        earlier = [names[j] for j in range(n) if rank[j] < rank[i]]
        blockers = draw(st.lists(st.sampled_from(earlier), unique=True, max_size=2)) if earlier else []
        time = draw(st.floats(0.1, 10.0, allow_nan=False))
        objects[name] = (time, blockers)
    volumes = draw(st.lists(
        st.tuples(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True),
                  st.floats(0.0, 1.0, allow_nan=False)),
        min_size=1, max_size=max_volumes))
    first_occ, _ = volumes[0]
    volumes[0] = (first_occ, draw(st.floats(0.05, 1.0)))  # some volume, always
    return SearchProblem.build(objects, volumes)
