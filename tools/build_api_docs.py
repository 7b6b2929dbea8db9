"""Builds the API reference of drake_push from its docstrings with pdoc (``make docs``).

Usage: python tools/build_api_docs.py OUT_DIR. Any warning pdoc raises (a module that fails to import,
a broken reference) is printed and makes the exit status 1, so the tests can require a clean build.
"""

import sys
import warnings
from pathlib import Path


def build(out: Path) -> list[str]:
    """Writes the HTML reference into ``out``; returns pdoc's warnings (empty: a clean build)."""
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="restructuredtext", show_source=False,
                          footer_text="drake-push: physics-based manipulation planning on Drake")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc("drake_push", "!drake_push.cli.__main__", output_directory=out)
    return [f"{w.category.__name__}: {w.message}" for w in caught]


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: build_api_docs.py OUT_DIR", file=sys.stderr)
        return 2
    out = Path(argv[0])
    problems = build(out)
    for p in problems:
        print(p, file=sys.stderr)
    print(f"API reference: {out / 'index.html'}" + (f" ({len(problems)} warnings)" if problems else ""))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
