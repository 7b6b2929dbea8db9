"""The ``drake-push`` command line: ``drake-push <group> <command> [options]``.

Conventions shared by every subcommand:

* ``--json`` prints exactly one strict JSON object on stdout (no NaN or Infinity: they become
  ``null``, listed under ``"nonfinite"``; see :func:`~drake_push.cli.common.emit`); otherwise a
  readable table.
* ``--seed S`` (0 to 2**32 - 1) makes a run reproducible.
* progress bars go to stderr, so ``--json`` output stays parseable.
* bad input -> one line ``drake-push: error: ...`` on stderr and exit code 2, usage errors
  included; numeric options have ranges (``int_in`` / ``float_in`` in ``cli/common.py``) and
  output paths are checked before the run (:func:`drake_push.core.paths.output_path`).

One module per command group (``cli/bench.py``, ``cli/validate.py``, ...) holds the
group's argument code and a ``COMMANDS`` list of :class:`~drake_push.cli.common.Command`;
the commands call into the layers below, never the other way.

Layer 5, the top: nothing imports it.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import signal
import sys
import typing
import warnings
from collections.abc import Sequence

from drake_push.cli.common import Command
from drake_push.core.errors import CacheWarning, InputError

#: The command groups, one module each (each has a ``COMMANDS`` list). They are imported when the
#: parser is built, and each imports the layers it drives only inside its ``run`` functions, so that
#: ``drake-push --help`` starts without loading Drake.
COMMAND_MODULES: tuple[str, ...] = (
    "drake_push.cli.bench",
    "drake_push.cli.calibrate",
    "drake_push.cli.demo",
    "drake_push.cli.plot",
    "drake_push.cli.scenario",
    "drake_push.cli.search",
    "drake_push.cli.validate",
)


GROUP_HELP = {
    "validate": "check predictions against real data or Drake's physics",
    "bench": "benchmarks that reproduce the thesis' tables (print JSON with --json)",
    "search": "object search by manipulation",
    "plot": "figures",
    "scenario": "scenario files",
    "calibrate": "fit the push model to your own objects' pushes",
}


def _commands() -> list[Command]:
    commands: list[Command] = []
    for module_name in COMMAND_MODULES:
        commands.extend(importlib.import_module(module_name).COMMANDS)
    return commands


class Parser(argparse.ArgumentParser):
    """argparse, with a usage error as the documented one line ``drake-push: error: ...``
    (exit 2) instead of a usage block; ``--help`` still prints the usage."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"drake-push: error: {_one_line(message)} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="drake-push",
        description="Physics-based manipulation planning in clutter, on Drake.",
    )
    top = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    groups: dict[str, argparse._SubParsersAction] = {}
    for cmd in _commands():
        if cmd.group is None:
            sub = top.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        else:
            if cmd.group not in groups:
                group_parser = top.add_parser(cmd.group, help=GROUP_HELP.get(cmd.group, ""))
                groups[cmd.group] = group_parser.add_subparsers(
                    dest="subcommand", metavar="SUBCOMMAND", required=True
                )
            sub = groups[cmd.group].add_parser(cmd.name, help=cmd.help, description=cmd.help)
        cmd.add_arguments(sub)
        sub.set_defaults(_run=cmd.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit code (2: bad input, 130: interrupted, 141: stdout closed)."""
    interrupted: list[int] = []

    def on_signal(signum, frame):
        interrupted.append(signum)
        raise KeyboardInterrupt

    previous = _install_signal_handlers(on_signal)
    show = warnings.showwarning

    def show_warning(message, category, filename, lineno, file=None, line=None):
        """Our own warnings (a cache that cannot be used) as one line; others as before."""
        if issubclass(category, CacheWarning):
            print(f"drake-push: warning: {_one_line(str(message))}", file=sys.stderr)
        else:
            show(message, category, filename, lineno, file, line)

    warnings.showwarning = show_warning
    try:
        return _main(argv)
    except BaseException as exc:  # mapped to the documented exit codes below
        if interrupted or isinstance(exc, KeyboardInterrupt):
            # Python code called from C++ (Drake's bindings) can turn the KeyboardInterrupt into
            # another exception, e.g. a TypeError from pybind11's overload resolution; the flag
            # says that an interrupt caused it.
            print("drake-push: interrupted", file=sys.stderr)
            if argv is None:  # the process's own command line: end now
                _skip_final_collection()
            return 130
        if isinstance(exc, BrokenPipeError):
            _silence_stdout()
            return 141
        raise
    finally:
        warnings.showwarning = show
        _restore_signal_handlers(previous)


def _skip_final_collection() -> None:
    """Let the process end at once: the interpreter's final garbage collection of Drake's objects
    (and Dask's client) takes 1 to 3 s after an interrupt; frozen objects are not collected, while
    the exit handlers (multiprocessing's clean-up) still run."""
    gc.freeze()


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2, its one line already printed)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        code = args._run(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at exit
    except InputError as exc:
        print(f"drake-push: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    return int(code or 0)


def _install_signal_handlers(handler) -> dict:
    """SIGINT and SIGTERM raise KeyboardInterrupt (main thread only; elsewhere left as they are)."""
    previous = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, handler)
    except ValueError:  # not the main thread
        pass
    return previous


def _restore_signal_handlers(previous: dict) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def _silence_stdout() -> None:
    """Stdout's reader went away (``... | head``): send what is left to /dev/null, so the
    interpreter's final flush does not fail with a second BrokenPipeError."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def _one_line(message: str) -> str:
    return " ".join(message.split())
