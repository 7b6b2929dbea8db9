"""Interrupts and closed pipes (issue 16): SIGINT or SIGTERM during a ``--workers 2`` run stops the
workers at once, prints one line ``drake-push: interrupted`` and exits 130, writing nothing; a
stdout whose reader went away ends the run quietly."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.runner import run_cases

ROOT = Path(__file__).resolve().parents[2]
FIG5_4 = str(DIAGRAMS_DIR / "search" / "fig5_4_accessibility.json")

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc (Linux)")


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (the forkserver and its worker processes)."""
    found, todo = set(), [pid]
    while todo:
        p = todo.pop()
        try:
            tasks = os.listdir(f"/proc/{p}/task")
        except FileNotFoundError:
            continue
        for task in tasks:
            try:
                children = Path(f"/proc/{p}/task/{task}/children").read_text().split()
            except (FileNotFoundError, ProcessLookupError):
                continue
            for c in map(int, children):
                if c not in found:
                    found.add(c)
                    todo.append(c)
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def _interrupt_when(proc: subprocess.Popen, working, what: str, sig=signal.SIGINT) -> tuple[str, str, float]:
    """Wait (up to 60 s) until ``working()``, then send ``sig``; stdout, stderr and the seconds from
    the signal to the exit. The process is killed if it outlives the test."""
    try:
        deadline = time.monotonic() + 60
        while not working():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, what
            time.sleep(0.05)
        time.sleep(0.3)
        assert proc.poll() is None, "the run ended before the interrupt"
        sent = time.monotonic()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=10)
        return out, err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_during_workers_stops_them_and_exits_130(tmp_path, sig):
    plot = tmp_path / "fig.png"
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_push.cli", "bench", "search", "--quick", "--workers", "2",
         "--json", "--plot", str(plot)],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    workers: set[int] = set()

    def working() -> bool:  # the forkserver and at least two workers under it (its children)
        workers.update(_descendants(proc.pid))
        return len(workers) >= 3

    out, err, elapsed = _interrupt_when(proc, working, "the workers never started", sig)
    assert proc.returncode == 130, err
    assert elapsed < 3.0, elapsed
    assert err.strip().splitlines() == ["drake-push: interrupted"], err
    assert out == ""
    assert list(tmp_path.iterdir()) == []  # no figure, no temporary file
    deadline = time.monotonic() + 2
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(p) for p in workers), "worker processes outlived the interrupt"


def _slow_case(i: int) -> int:
    time.sleep(30)
    return i


def test_run_cases_interrupt_stops_pool_without_waiting():
    """In-process: a KeyboardInterrupt while waiting for results kills the pool at once."""
    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    start = time.monotonic()
    try:
        signal.setitimer(signal.ITIMER_REAL, 1.0)
        with pytest.raises(KeyboardInterrupt):
            run_cases(_slow_case, list(range(8)), workers=2)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert time.monotonic() - start < 10.0
    assert not [p for p in _descendants(os.getpid()) if _alive(p) and _is_pool_worker(p)]


def _is_pool_worker(pid: int) -> bool:
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
    except FileNotFoundError:
        return False
    return b"forkserver" not in cmd and b"resource_tracker" not in cmd


def test_closed_stdout_pipe_exits_quietly():
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader went away, as after `| head -c 1`
    try:
        proc = subprocess.run([sys.executable, "-m", "drake_push.cli", "search", "solve", FIG5_4,
                               "--json"], cwd=ROOT, env=_env(), stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert proc.returncode == 141, proc.stderr
    assert proc.stderr == ""


def test_sigint_during_a_dask_run_cancels_and_exits_130(tmp_path):
    """``--dask`` against a scheduler of the test's own on 127.0.0.1 (one worker process): SIGINT
    while cases are queued exits 130 within two seconds, writes nothing, and leaves no task behind."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  scheduler_port=0, dashboard_address=None, silence_logs=50) as cluster:
        scheduler = cluster.scheduler
        plot = tmp_path / "fig.png"
        proc = subprocess.Popen(
            [sys.executable, "-m", "drake_push.cli", "bench", "search", "--quick", "--dask",
             cluster.scheduler_address, "--json", "--plot", str(plot)],
            cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        out, err, elapsed = _interrupt_when(proc, lambda: bool(scheduler.tasks),
                                            "no case reached the scheduler")
        assert proc.returncode == 130, err
        assert elapsed < 2.0, elapsed
        assert err.strip().splitlines() == ["drake-push: interrupted"], err
        assert out == "" and list(tmp_path.iterdir()) == []
        deadline = time.monotonic() + 5
        while scheduler.tasks and time.monotonic() < deadline:  # cancelled, not left queued
            time.sleep(0.05)
        assert not scheduler.tasks, f"{len(scheduler.tasks)} tasks left on the scheduler"
