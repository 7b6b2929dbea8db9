"""``--dask ADDRESS`` against peers that are not Dask schedulers (issue 16): the address format is
checked before any work, and a peer that speaks another protocol or stays silent gives one
InputError line within the timeout. The servers are this test's own, on 127.0.0.1 only."""

import os
import socket
import struct
import subprocess
import sys
import threading
import time
from contextlib import contextmanager, suppress
from pathlib import Path

import pytest

from drake_push.cli import main
from drake_push.core.errors import InputError
from drake_push.runner import parse_dask_address, run_cases

ROOT = Path(__file__).resolve().parents[1]


def _case(x: int) -> int:
    return x


@contextmanager
def loopback_server(answer: bytes | None):
    """A TCP server on 127.0.0.1 that sends ``answer`` to each connection (None: stays silent)
    and keeps it open until the test ends."""
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    srv.settimeout(0.2)
    stop = threading.Event()
    conns: list[socket.socket] = []

    def serve():
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conns.append(conn)
            if answer:
                with suppress(OSError):
                    conn.sendall(answer)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(timeout=2)
        for c in conns:
            c.close()
        srv.close()


# An HTTP answer: its first 8 bytes, read as Dask's length prefix, announce ~5.8 EiB.
HTTP = b"HTTP/1.1 200 OK\r\nContent-Length: 0\r\n\r\n"
# A well-formed length prefix with a body that is not a Dask handshake.
SMALL_NOT_DASK = struct.pack("<Q", 5) + b"hello"


@pytest.mark.parametrize("answer, match", [
    (HTTP, "is not a Dask scheduler"),
    (b"\xff" * 64, "is not a Dask scheduler"),
    (SMALL_NOT_DASK, "is not a Dask scheduler"),
    (b"abc", "did not answer like a Dask scheduler"),  # a few bytes, then silence
    (None, "did not answer like a Dask scheduler"),
])
def test_peer_that_is_not_a_scheduler_is_one_input_error(answer, match):
    with loopback_server(answer) as address:
        start = time.monotonic()
        with pytest.raises(InputError, match=match):
            run_cases(_case, [1, 2], dask_address=address, dask_timeout_s=1.0)
        assert time.monotonic() - start < 4.0


def test_peer_that_closes_at_once_is_one_input_error():
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    address = f"tcp://127.0.0.1:{srv.getsockname()[1]}"

    def close_one():
        conn, _ = srv.accept()
        conn.close()

    thread = threading.Thread(target=close_one, daemon=True)
    thread.start()
    try:
        with pytest.raises(InputError, match="closed the connection"):
            run_cases(_case, [1, 2], dask_address=address, dask_timeout_s=2.0)
    finally:
        thread.join(timeout=2)
        srv.close()


@pytest.mark.parametrize("address", [
    "127.0.0.1:8786", "tcp://127.0.0.1", "tcp://127.0.0.1:0", "tcp://127.0.0.1:65536",
    "tcp://127.0.0.1:99999999", "tcp://127.0.0.1:-1", "tcp://:8786", "udp://127.0.0.1:8786",
    "tcp://host name:8786", "tcp://127.0.0.1:8786/x", "tcp://a_b:1", "tcp://-a:1",
    "tcp://" + "a" * 300 + ":1", "tcp://127.0.0.1:8786\n", "",
])
def test_malformed_addresses_are_refused(address):
    with pytest.raises(InputError, match="--dask"):
        parse_dask_address(address)


@pytest.mark.parametrize("address, expected", [
    ("tcp://127.0.0.1:8786", ("127.0.0.1", 8786)),
    ("tcp://localhost:1", ("localhost", 1)),
    ("tcp://scheduler.example-cluster.internal:65535", ("scheduler.example-cluster.internal", 65535)),
    ("tcp://[::1]:8786", ("::1", 8786)),
])
def test_well_formed_addresses_parse(address, expected):
    assert parse_dask_address(address) == expected


def test_cli_refuses_malformed_address_before_work(capsys):
    assert main(["bench", "search", "--quick", "--dask", "tcp://127.0.0.1:0"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("drake-push: error: ")
    assert "--dask" in err and "65535" in err


def test_cli_garbage_peer_one_line_exit_2():
    with loopback_server(HTTP) as address:
        start = time.monotonic()
        proc = subprocess.run(
            [sys.executable, "-m", "drake_push.cli", "bench", "search", "--quick", "--dask", address],
            cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
            capture_output=True, text=True, timeout=60)
        elapsed = time.monotonic() - start
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drake-push: error: --dask: "), proc.stderr
    assert "not a Dask scheduler" in lines[0]
    assert proc.stdout == ""
    assert elapsed < 30
