"""Writing a figure: in the format its suffix names, atomically, replacing nothing but a regular file."""

from __future__ import annotations

import io
from pathlib import Path

from drake_push.core.paths import figure_path, write_bytes_atomically


def save_figure(fig, path: str | Path, **savefig_kwargs) -> Path:
    """Render matplotlib ``fig`` in memory, then write it to ``path`` (``.png`` added without a suffix)
    through :func:`write_bytes_atomically`: a failed render leaves nothing, a device or a directory at
    the path is never written over. Returns the path written."""
    path = figure_path(path)
    data = io.BytesIO()
    fig.savefig(data, format=path.suffix[1:].lower(), **savefig_kwargs)
    return write_bytes_atomically(path, data.getvalue())
