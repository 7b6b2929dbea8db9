"""Output paths: checked before a run, written atomically, never anything but a regular file.

:func:`output_path` is called by the CLI on every output option (``--html``, ``-o``,
``--plot``, ``--problem-out``, figures) before any work starts; it returns the path that will
be written, which is also the path reported (a figure without a suffix gets ``.png``, the
format it is written in). :func:`replace_atomically` is the last step of every atomic write:
it replaces nothing but a regular file, so that ``--html /dev/full`` (as root) cannot turn a
device node into an HTML file.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from drake_push.core.errors import InputError

#: Formats a figure may be written in (its suffix picks it).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def figure_path(path: str | Path) -> Path:
    """The path a figure is written to: ``path``, with ``.png`` added when it has no suffix."""
    path = Path(path)
    return path if path.suffix else path.with_name(path.name + ".png")


def output_path(path: str | Path, what: str, figure: bool = False) -> Path:
    """Check, before any work, that ``path`` can be written; returns the path that will be.

    The path must be absent or a regular file (not a directory, a device, a pipe or a link), and
    its nearest existing ancestor a writable directory (the missing ones are created when the file
    is written). With ``figure``, the suffix must be one of :data:`FIGURE_SUFFIXES` (none: .png).
    """
    text = str(path)
    if not text or text.endswith(("/", os.sep)) or Path(text).name in ("", ".", ".."):
        raise InputError(f"{what} {text!r}: not a file name")
    path = Path(text)
    if figure:
        if not path.suffix:  # a directory or a device given without a suffix: refused as given
            _check_existing(path, what)
        path = figure_path(path)
        if path.suffix.lower() not in FIGURE_SUFFIXES:
            raise InputError(f"{what} {path}: a figure is written as {', '.join(FIGURE_SUFFIXES)},"
                             f" not {path.suffix!r}")
    _check_existing(path, what)
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        if ancestor.is_symlink():  # a dangling link
            break
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{what} {path}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InputError(f"{what} {path}: directory {ancestor} is not writable")
    return path


def output_dir(path: str | Path, what: str) -> Path:
    """Check, before any work, that directory ``path`` can be written into: absent (it is created)
    or a directory, its nearest existing ancestor a writable directory."""
    text = str(path)
    if not text:
        raise InputError(f"{what}: give a directory")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise InputError(f"{what} {path}: exists and is not a directory")
    ancestor = path
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{what} {path}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InputError(f"{what} {path}: directory {ancestor} is not writable")
    return path


def _check_existing(path: Path, what: str) -> None:
    """InputError unless ``path`` is absent or a regular file."""
    try:
        info = path.lstat()
    except (FileNotFoundError, NotADirectoryError):  # the ancestors are checked by the caller
        return
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot be written ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{what} {path}: is a directory; give a file name")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{what} {path}: exists and is not a regular file; it is not replaced")


def replace_atomically(tmp: str | Path, path: str | Path) -> None:
    """``os.replace(tmp, path)`` unless ``path`` exists as anything but a regular file (then
    InputError; ``tmp`` is left for the caller to remove)."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: exists and is not a regular file; it is not replaced")
    os.replace(tmp, path)


def write_text_atomically(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` as :func:`write_bytes_atomically` does."""
    return write_bytes_atomically(path, text.encode("utf-8"))


def write_bytes_atomically(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file beside it and :func:`replace_atomically`;
    creates the missing parent directories."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        replace_atomically(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def camera_image_dir(html: str | Path) -> Path:
    """The folder beside a replay where a run writes its camera images: ``out/demo.html`` ->
    ``out/demo_camera`` (check it with :func:`output_dir` before the run)."""
    html = Path(html)
    return html.parent / f"{html.with_suffix('').name}_camera"


#: Environment variable naming the MCube push directory (``shapes.json`` + ``records/*.npz``).
MCUBE_ENV = "DRAKE_PUSH_MCUBE"

#: Environment variable naming a folder of shared data; the MCube pushes are its ``data/mcube_push``.
SHARED_ENV = "DRAKE_PUSH_SHARED"


def mcube_dir(environ: dict[str, str] | None = None) -> Path:
    """Where the commands, tests and tutorials look for the MCube pushing data (the MIT MCube
    planar pushing dataset converted, with Zhou's evaluation logs): ``$DRAKE_PUSH_MCUBE``, else
    ``$DRAKE_PUSH_SHARED/data/mcube_push``, else ``../shared/data/mcube_push`` beside the
    repository (the path need not exist; the caller says what is missing)."""
    env = os.environ if environ is None else environ
    if env.get(MCUBE_ENV):
        return Path(env[MCUBE_ENV])
    shared = Path(env[SHARED_ENV]) if env.get(SHARED_ENV) else Path(__file__).resolve().parents[3] / "shared"
    return shared / "data" / "mcube_push"
