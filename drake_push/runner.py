"""Run independent cases (benchmark scenes, precomputation jobs) serially, on
local worker processes, or on an existing Dask distributed cluster.

Results come back in the order of ``cases`` whatever the backend, so a run
with ``--workers 4`` or ``--dask ADDRESS`` gives the same output as a serial
one. ``fn`` must be a picklable top-level function of one argument.

Layer 5 (application support): imports only ``core``.
"""

import multiprocessing as mp
import re
import signal
import socket
import struct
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
    dask_result_timeout_s: float = 3600.0,
) -> list[R]:
    """Evaluate ``fn`` on every case; returns the results in case order.

    ``dask_timeout_s`` bounds the connection to the scheduler (the handshake included) and
    ``dask_result_timeout_s`` the wait for each result. An interrupt (KeyboardInterrupt) cancels
    the queued cases and stops the running ones before it propagates.
    """
    cases = list(cases)
    if workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    disable = None if show_progress is None else not show_progress
    if dask_address is not None:
        return _run_dask(fn, cases, dask_address, desc, disable, dask_timeout_s, dask_result_timeout_s)
    if workers == 1 or len(cases) <= 1:
        return [fn(c) for c in progress(cases, total=len(cases), desc=desc, disable=disable)]
    results: list[Any] = [None] * len(cases)
    # forkserver: forking a process that already runs Drake's / BLAS threads can deadlock.
    # The workers ignore SIGINT: a Ctrl-C reaches the whole process group, and only this process
    # should act on it (by stopping them), not every worker with a traceback of its own.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("forkserver"),
                               initializer=_ignore_sigint)
    try:
        futures = {pool.submit(fn, c): i for i, c in enumerate(cases)}
        for fut in progress(as_completed(futures), total=len(cases), desc=desc, disable=disable):
            results[futures[fut]] = fut.result()
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)
    return results


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop at once (an interrupt or a failed case): drop the queued cases, kill the running ones.

    ``shutdown(wait=True)``, what the ``with`` block does, would wait for every running case, and
    the queue feeder would start the queued ones meanwhile.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=1.0)
        if proc.is_alive():
            proc.kill()
            proc.join(timeout=1.0)


#: ``--dask`` addresses: ``tcp://HOST:PORT`` with HOST a host name, an IPv4 address or a bracketed
#: IPv6 address.
_DASK_ADDRESS = re.compile(
    r"tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]{0,252}[A-Za-z0-9])?)"
    r":(?P<port>[0-9]{1,5})"
)

#: Largest first message accepted from a peer during the probe: a Dask scheduler's handshake is
#: under 100 bytes; a peer that announces more is not one (Dask itself would try to allocate it).
_MAX_HANDSHAKE_BYTES = 64 * 1024


def parse_dask_address(address: str) -> tuple[str, int]:
    """``(host, port)`` of a ``tcp://HOST:PORT`` address (port 1..65535), else an InputError."""
    shown = address if len(address) <= 60 else address[:57] + "..."
    match = _DASK_ADDRESS.fullmatch(address)
    if match is None:
        raise InputError(f"--dask: address must be tcp://HOST:PORT (a host name or an IP address "
                         f"and a port 1..65535), got {shown!r}")
    port = int(match["port"])
    if not 1 <= port <= 65535:
        raise InputError(f"--dask: port must be in [1, 65535], got {port} in {shown!r}")
    return match["host"].strip("[]"), port


def probe_dask_scheduler(address: str, timeout_s: float) -> None:
    """Check, within ``timeout_s``, that a Dask scheduler answers at ``address``.

    A scheduler sends its handshake (a small msgpack map with ``pickle-protocol`` among its keys)
    as soon as a connection is accepted. This reads it with a bounded size and time and closes
    the connection; Dask's own client would wait without a bound on a silent peer and trust the
    length prefix of a peer that speaks another protocol.
    """
    host, port = parse_dask_address(address)
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as sock:
            sock.settimeout(timeout_s)
            head = _recv_exactly(sock, 8)
            (nbytes,) = struct.unpack("<Q", head)
            if nbytes > _MAX_HANDSHAKE_BYTES:
                raise InputError(f"--dask: the peer at {address!r} is not a Dask scheduler "
                                 f"(its first message announces {nbytes} bytes)")
            body = _recv_exactly(sock, nbytes)
    except TimeoutError:
        raise InputError(f"--dask: the peer at {address!r} did not answer like a Dask scheduler "
                         f"within {timeout_s:g} s") from None
    except EOFError:
        raise InputError(f"--dask: the peer at {address!r} closed the connection: "
                         "not a Dask scheduler") from None
    except OSError as exc:
        raise InputError(f"--dask: cannot reach a Dask scheduler at {address!r}: "
                         f"{exc.strerror or exc}") from None
    if b"pickle-protocol" not in body:
        raise InputError(f"--dask: the peer at {address!r} is not a Dask scheduler "
                         "(its first message is not a Dask handshake)")


def _recv_exactly(sock: socket.socket, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = sock.recv(min(n - got, 65536))
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _run_dask(fn, cases, address, desc, disable, timeout_s, result_timeout_s):
    probe_dask_scheduler(address, timeout_s)
    try:
        from dask.distributed import Client  # dask is optional: only with --dask
        from dask.distributed import TimeoutError as DaskTimeoutError  # dask is optional: only with --dask
        from dask.distributed import wait as dask_wait  # dask is optional: only with --dask
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError("--dask needs dask[distributed]: pip install 'drake-push[dask]'") from exc
    try:
        client = Client(address, timeout=f"{timeout_s}s")
    except (OSError, DaskTimeoutError) as exc:
        raise InputError(f"--dask: cannot reach a Dask scheduler at {address!r}: {exc}") from exc
    futures: list = []
    try:
        futures = client.map(fn, cases, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(cases)
        pending = set(futures)
        with progress(None, total=len(cases), desc=desc, disable=disable) as bar:
            while pending:
                # The timeout bounds the wait for the next result, not the whole run.
                try:
                    done, pending = dask_wait(pending, timeout=result_timeout_s,
                                              return_when="FIRST_COMPLETED")
                except DaskTimeoutError:
                    raise InputError(f"--dask: no result from {address!r} within "
                                     f"{result_timeout_s:g} s") from None
                for fut in done:
                    results[index[fut.key]] = fut.result()
                bar.update(len(done))
        return results
    except BaseException:
        if futures:
            client.cancel(futures)  # an interrupt or a failed case: drop what is still queued
        raise
    finally:
        client.close(timeout=timeout_s)
