"""What the tutorials need inside Jupyter: a replay shown inline, and exercise checks.

A replay is one standalone HTML page (:mod:`drake_push.viz.meshcat_replay`); inline it is that page
in an iframe's ``srcdoc``, so it plays in JupyterLab, in a saved notebook and in a static render
(nbviewer) with no server and no file beside the notebook.
"""

from __future__ import annotations

import html as html_lib
import math
from pathlib import Path


def replay_iframe(path: str | Path, height: int = 520) -> str:
    """The HTML of an iframe that shows the replay at ``path`` (its page inlined in ``srcdoc``)."""
    page = Path(path).read_text(encoding="utf-8")
    return (f'<div class="drake-push-replay"><iframe srcdoc="{html_lib.escape(page, quote=True)}" '
            f'style="width:100%;height:{int(height)}px;border:1px solid #ccc" '
            f'title="Meshcat replay: {html_lib.escape(Path(path).name)}"></iframe></div>')


def show_replay(path: str | Path, height: int = 520):
    """The replay at ``path`` as a notebook output (IPython's HTML display object)."""
    from IPython.display import HTML  # Jupyter's, present wherever a notebook runs

    return HTML(replay_iframe(path, height))


def check(answer, expected, tol: float = 0.0, hint: str = "") -> bool:
    """An exercise's check: prints whether ``answer`` is right (numbers within ``tol``, other values
    equal; a collection compared as a set when ``expected`` is a set) and returns it. ``None``: not
    answered yet."""
    if answer is None:
        print("not answered yet: replace None with your answer and rerun this cell")
        return False
    if isinstance(expected, bool) or not isinstance(expected, int | float):
        right = (set(answer) == expected) if isinstance(expected, set | frozenset) else answer == expected
    else:
        right = isinstance(answer, int | float) and not isinstance(answer, bool) and \
            math.isfinite(answer) and abs(answer - expected) <= tol
    print("right!" if right else f"not quite: {hint}" if hint else "not quite: try again")
    return right
