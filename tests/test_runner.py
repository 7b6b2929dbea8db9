"""The shared case runner: serial, local processes and a Dask cluster give the same results."""

import numpy as np
import pytest

from drake_push.core.errors import InputError
from drake_push.runner import run_cases


def _case(seed: int) -> float:
    # Deterministic per case, so every backend must agree exactly.
    return float(np.random.default_rng(seed).normal(size=100).sum())


CASES = list(range(12))


def test_local_workers_match_serial():
    serial = run_cases(_case, CASES)
    assert serial == [_case(s) for s in CASES]
    assert run_cases(_case, CASES, workers=2) == serial


def test_dask_local_cluster_matches_serial():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert run_cases(_case, CASES, dask_address=cluster.scheduler_address) == run_cases(_case, CASES)


def _slow(x: int) -> int:
    import time  # a task body run on the Dask workers

    time.sleep(4)
    return x


def test_dask_result_wait_is_bounded():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None, protocol="tcp://", host="127.0.0.1") as cluster, \
            pytest.raises(InputError, match=r"no result .* within 1 s"):
        run_cases(_slow, [1, 2], dask_address=cluster.scheduler_address, dask_result_timeout_s=1.0)


def test_bad_options_are_input_errors():
    with pytest.raises(InputError, match="--workers"):
        run_cases(_case, CASES, workers=0)
    with pytest.raises(InputError, match="cannot reach a Dask scheduler"):
        run_cases(_case, CASES, dask_address="tcp://127.0.0.1:1", dask_timeout_s=1.0)
