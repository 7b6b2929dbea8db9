"""The CLI under fuzzed input (issue 16 item 7): a few dozen mutated scenario files, search problems,
MCube directories and numeric options, each through ``drake-push`` in a subprocess bounded by
``resource.setrlimit`` (4 GiB of address space, 60 s of CPU): it ends within 30 s with exit 0 or 2,
and an exit 2 is one line ``drake-push: error: ...`` with no traceback, nothing on stdout."""

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drake_push import DIAGRAMS_DIR
from tests.scenario.test_fuzz_loaders import WEIRD, _Dumper, _paths, _set
from tests.validation.test_fuzz_mcube import ARRAYS, NAMES
from tests.validation.test_mcube_hardening import _arrays, _dir

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = DIAGRAMS_DIR / "table_push.yaml"
PROBLEM = DIAGRAMS_DIR / "search" / "fig5_4_accessibility.json"

def _cli(n: int):
    """``n`` examples, the same every run (each is a process: 0.5 s for an option error, 2 to 4 s
    for a file that loads Drake)."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _bounded() -> None:
    """In the child: 4 GiB of address space (Drake loads in about 2) and 60 s of CPU."""
    resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, 4 * 2**30))
    resource.setrlimit(resource.RLIMIT_CPU, (60, 60))


def _run(argv: list[str], cwd: str) -> None:
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "drake_push.cli", *argv], capture_output=True, text=True,
                          timeout=60, cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT)},
                          preexec_fn=_bounded)
    assert time.monotonic() - start < 30, argv
    assert proc.returncode in (0, 2), (argv, proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    if proc.returncode == 2:
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("drake-push: error: "), proc.stderr[-2000:]
        assert len(lines[0]) < 400 and proc.stdout == "", lines[0]


@_cli(6)
@given(data=st.data())
def test_scenario_check_on_mutated_scenarios(data):
    from drake_push.scenario.schema import _TaggedLoader

    raw = __import__("yaml").load(SCENARIO.read_text(), Loader=_TaggedLoader)
    raw = _set(raw, data.draw(st.sampled_from(list(_paths(raw)))), data.draw(WEIRD))
    text = __import__("yaml").dump(raw, Dumper=_Dumper, allow_unicode=True).encode()
    if data.draw(st.booleans()):  # and a byte-level change: truncation, other bytes, another encoding
        how = data.draw(st.sampled_from(["cut", "bytes", "utf-16"]))
        i = data.draw(st.integers(0, len(text) - 1))
        text = (text[:i] if how == "cut" else text[:i] + data.draw(st.binary(min_size=1, max_size=4)) +
                text[i + 1:] if how == "bytes" else text.decode().encode("utf-16"))
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "s.yaml").write_bytes(text)
        _run(["scenario", "check", "s.yaml"], tmp)


@_cli(6)
@given(data=st.data())
def test_search_solve_on_mutated_problems(data):
    raw = json.loads(PROBLEM.read_text())
    raw = _set(raw, data.draw(st.sampled_from(list(_paths(raw)))), data.draw(WEIRD))
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "p.json").write_text(json.dumps(raw, allow_nan=True))
        _run(["search", "solve", "p.json", "--json"], tmp)


@_cli(4)
@given(data=st.data())
def test_validate_mcube_on_mutated_directories(data):
    arrays = _arrays()
    arrays[data.draw(st.sampled_from(NAMES))] = data.draw(ARRAYS)
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "d").mkdir()
        directory, record = _dir(Path(tmp) / "d", arrays)
        if data.draw(st.booleans()):
            blob = record.read_bytes()
            record.write_bytes(blob[: data.draw(st.integers(0, len(blob) - 1))])
        _run(["validate", "mcube", str(directory), "--limit", "1", "--json"], tmp)


OPTION_VALUES = st.one_of(st.sampled_from(["-1", "0", "1e9", "nan", "inf", "-inf", "1e-300", "9" * 400, "",
                                           "0x10", "1_000", "½", "\x00", "--json"]),
                          st.integers(-(2**70), 2**70).map(str), st.floats().map(repr))


@_cli(8)
@given(option=st.sampled_from(["--seed", "--max-objects", "--max-seconds"]), value=OPTION_VALUES)
def test_search_solve_on_fuzzed_options(option, value):
    with tempfile.TemporaryDirectory() as tmp:
        _run(["search", "solve", str(PROBLEM), option, value, "--json"], tmp)

