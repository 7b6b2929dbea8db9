"""Run independent cases (benchmark scenes, precomputation jobs) serially, on
local worker processes, or on an existing Dask distributed cluster.

Results come back in the order of ``cases`` whatever the backend, so a run
with ``--workers 4`` or ``--dask ADDRESS`` gives the same output as a serial
one. ``fn`` must be a picklable top-level function of one argument.

Layer 5 (application support): imports only ``core``.
"""

from __future__ import annotations

import multiprocessing as mp
import sys
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from tqdm import tqdm

from drake_push.core.errors import InputError


def progress[T](iterable: Iterable[T], total: int | None = None, desc: str = "", disable: bool | None = None):
    """A tqdm progress bar on stderr; silent when stderr is not a terminal unless forced."""
    if disable is None:
        disable = not sys.stderr.isatty()
    return tqdm(iterable, total=total, desc=desc, file=sys.stderr, disable=disable, leave=False)


def run_cases[T, R](
    fn: Callable[[T], R],
    cases: Sequence[T],
    workers: int = 1,
    dask_address: str | None = None,
    desc: str = "",
    show_progress: bool | None = None,
    dask_timeout_s: float = 10.0,
) -> list[R]:
    """Evaluate ``fn`` on every case; returns the results in case order."""
    cases = list(cases)
    if workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    disable = None if show_progress is None else not show_progress
    if dask_address is not None:
        return _run_dask(fn, cases, dask_address, desc, disable, dask_timeout_s)
    if workers == 1 or len(cases) <= 1:
        return [fn(c) for c in progress(cases, total=len(cases), desc=desc, disable=disable)]
    results: list[Any] = [None] * len(cases)
    # forkserver: forking a process that already runs Drake's / BLAS threads can deadlock.
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("forkserver")) as pool:
        futures = {pool.submit(fn, c): i for i, c in enumerate(cases)}
        for fut in progress(as_completed(futures), total=len(cases), desc=desc, disable=disable):
            results[futures[fut]] = fut.result()
    return results


def _run_dask(fn, cases, address, desc, disable, timeout_s):
    try:
        from dask.distributed import Client  # dask is optional: only with --dask
        from dask.distributed import as_completed as dask_as_completed  # dask is optional: only with --dask
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError("--dask needs dask[distributed]: pip install 'drake-push[dask]'") from exc
    try:
        client = Client(address, timeout=f"{timeout_s}s")
    except OSError as exc:
        raise InputError(f"--dask: cannot reach a Dask scheduler at {address!r}: {exc}") from exc
    try:
        futures = client.map(fn, cases, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(cases)
        done = dask_as_completed(futures, with_results=True)
        for fut, result in progress(done, total=len(cases), desc=desc, disable=disable):
            results[index[fut.key]] = result
        return results
    finally:
        client.close()
