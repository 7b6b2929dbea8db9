"""The CLI's promise for bad input (issue 16): one line ``drake-push: error: ...``, exit 2,
no traceback, checked before the work; strict JSON; output paths that never clobber."""

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.cli import main
from drake_push.cli.common import emit
from drake_push.core.errors import InputError
from drake_push.core.paths import figure_path, output_path, replace_atomically, write_text_atomically

FIG5_4 = str(DIAGRAMS_DIR / "search" / "fig5_4_accessibility.json")
SEARCH_SCENE = str(DIAGRAMS_DIR / "search" / "table_search.yaml")
ROOT = Path(__file__).resolve().parents[2]
CALIBRATION_PUSHES = str(ROOT / "tests" / "data" / "poptart_box_pushes.csv")


def strict_loads(text: str):
    def refuse(name):
        raise AssertionError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("drake-push: error: ")
    assert "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------------------------------ strict JSON
def test_emit_writes_non_finite_floats_as_null_and_lists_them(capsys):
    emit({"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": np.float64(-np.inf)},
          "e": np.array([0.5, np.nan]), "f": np.int64(3), "g": np.bool_(True)}, True)
    out = strict_loads(capsys.readouterr().out)
    assert out["a"] is None and out["b"] == [1.0, None] and out["c"] == {"d": None}
    assert out["e"] == [0.5, None] and out["f"] == 3 and out["g"] is True
    assert out["nonfinite"] == [{"path": "a", "value": "nan"}, {"path": "b[1]", "value": "inf"},
                                {"path": "c.d", "value": "-inf"}, {"path": "e[1]", "value": "nan"}]


def test_emit_leaves_finite_results_unchanged(capsys):
    result = {"x": 1.5, "n": 2, "s": "ok", "l": [None, True], 3: "int key"}
    emit(result, True)
    assert strict_loads(capsys.readouterr().out) == {"x": 1.5, "n": 2, "s": "ok", "l": [None, True],
                                                     "3": "int key"}


def test_search_solve_json_is_strict(capsys):
    assert main(["search", "solve", FIG5_4, "--json"]) == 0
    out = strict_loads(capsys.readouterr().out)
    assert "nonfinite" not in out and out["algorithms"]


def _mcube_dir(tmp_path: Path, bad: float) -> Path:
    (tmp_path / "records").mkdir()
    (tmp_path / "shapes.json").write_text(json.dumps({
        "shapes": [{"id": "el", "kind": "ellipse", "semi_axes": [0.05, 0.035]}],
        "pusher": {"radius_m": 0.00475}}))
    pose = np.zeros((3, 3))
    pose[1, 0] = bad
    tip = np.tile([-0.06, 0.0], (3, 1))
    np.savez(tmp_path / "records" / "lab_el_v10.npz", init_pose=pose, final_pose=np.zeros((3, 3)),
             tip_start=tip, tip_end=tip + np.array([0.05, 0.0]), zhou_quadratic_final=np.zeros((3, 3)),
             zhou_poly4_final=np.zeros((3, 3)), mu_quadratic=0.25, mu_poly4=0.25, surface="lab",
             shape="el", speed_mm_s=10)
    return tmp_path


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_validate_mcube_with_a_non_finite_pose_is_one_line(tmp_path, capsys, bad):
    assert main(["validate", "mcube", str(_mcube_dir(tmp_path, bad)), "--json"]) == 2
    assert "init_pose[1] is not finite" in one_error_line(capsys)
    assert capsys.readouterr().out == ""


# ------------------------------------------------------------------------------ numeric options
@pytest.mark.parametrize(("argv", "expected"), [
    (["search", "solve", FIG5_4, "--seed", "-1"], "argument --seed: must be in [0, 4294967295], got '-1'"),
    (["search", "solve", FIG5_4, "--seed", str(2**32)], "argument --seed: must be in [0, 4294967295]"),
    (["search", "solve", FIG5_4, "--seed", "x"], "argument --seed: must be an integer, got 'x'"),
    (["search", "solve", FIG5_4, "--max-objects", "65"],
     "argument --max-objects: must be in [1, 62], got '65'"),
    (["search", "solve", FIG5_4, "--max-seconds", "nan"], "argument --max-seconds: must be in (0, 86400] s"),
    (["search", "scene", SEARCH_SCENE, "--resolution", "1e-9"],
     "argument --resolution: must be in [0.005, 0.2] m, got '1e-9'"),
    (["search", "scene", SEARCH_SCENE, "--seed", "-1"], "argument --seed: must be in [0, 4294967295]"),
    (["validate", "mcube", "somewhere", "--limit", "-1"], "argument --limit: must be >= 1, got '-1'"),
    (["validate", "mcube", "somewhere", "--limit", "0"], "argument --limit: must be >= 1, got '0'"),
    (["validate", "clutter", "--workers", "0"], "argument --workers: must be in [1, 256], got '0'"),
    (["validate", "capture", "--seed", "-1"], "argument --seed: must be in [0, 4294967295]"),
    (["validate", "clutter", "--seed", "-1"], "argument --seed"),
    (["bench", "clutter", "--seed", "-1"], "argument --seed"),
    (["bench", "push-grasp", "--seed", "-1"], "argument --seed"),
    (["bench", "search", "--seed", "-1"], "argument --seed"),
    (["bench", "mpf", "--seed", "-1"], "argument --seed"),
    (["bench", "mpf", "--particles", "1000000000"], "argument --particles: must be in [10, 1000000]"),
    (["bench", "clutter", "--scenes", "0"], "argument --scenes: must be in [1, 100000]"),
    (["bench", "mpf", "--contact-distance", "1e300"], "argument --contact-distance: must be in (0, 0.05] m"),
    (["bench", "components", "--sizes", "100000"], "argument --sizes: must be in [2, 10000]"),
    (["plot", "capture", "juice_bottle", "--distances", "0.1", "-1"],
     "argument --distances: must be in (0, 1] m"),
    (["plot", "capture", "juice_bottle", "--distances", "nan"], "argument --distances: must be in (0, 1] m"),
    (["calibrate", "pushes", "f.csv", "--object", "poptart_box", "--bootstrap", "-1"],
     "argument --bootstrap: must be in [0, 10000], got '-1'"),
    (["calibrate", "pushes", "f.csv", "--object", "poptart_box", "--radius", "nan"],
     "argument --radius: must be in (0, 0.1] m"),
    (["calibrate", "pushes", "f.csv", "--object", "poptart_box", "--seed", "-1"], "argument --seed"),
    (["validate", "mcube", "somewhere", "--calibrate", "0"], "--calibrate FRACTION must be in (0, 1), got 0"),
    (["validate", "mcube", "somewhere", "--calibrate", "inf"], "--calibrate FRACTION must be in (0, 1)"),
    (["validate", "mcube", "somewhere", "--calibrate", "nan"], "--calibrate FRACTION must be in (0, 1)"),
    (["validate", "mcube", "somewhere", "--calibrate", "0.3", "--bootstrap", "-2"],
     "argument --bootstrap: must be in [0, 10000]"),
    (["search", "solve"], "the following arguments are required: problem"),
    (["frobnicate"], "argument COMMAND: invalid choice: 'frobnicate'"),
    (["search", "solve", FIG5_4, "--no-such-flag"], "unrecognized arguments: --no-such-flag"),
])
def test_bad_options_are_one_line_before_any_work(capsys, argv, expected):
    assert main(argv) == 2
    assert expected in one_error_line(capsys)


def test_help_still_prints_usage(capsys):
    assert main(["search", "solve", "--help"]) == 0
    assert "usage: drake-push search solve" in capsys.readouterr().out


# ------------------------------------------------------------------------------------ output paths
def test_figure_path_is_the_path_written():
    assert figure_path("out/fig") == Path("out/fig.png")
    assert figure_path("out/fig.pdf") == Path("out/fig.pdf")
    assert output_path("fig", "-o", figure=True) == Path("fig.png")


def test_output_path_refuses_what_it_must_not_replace(tmp_path):
    with pytest.raises(InputError, match="is a directory"):
        output_path(tmp_path, "--html")
    with pytest.raises(InputError, match="not a regular file"):
        output_path("/dev/full", "--html")
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="is not a directory"):
        output_path(tmp_path / "file" / "sub" / "out.html", "--html")
    with pytest.raises(InputError, match="not a file name"):
        output_path(f"{tmp_path}/", "--html")
    with pytest.raises(InputError, match=r"a figure is written as \.png, \.pdf, \.svg, not '\.jpg'"):
        output_path(tmp_path / "f.jpg", "-o", figure=True)
    link = tmp_path / "link.html"
    link.symlink_to(tmp_path / "file")
    with pytest.raises(InputError, match="not a regular file"):
        output_path(link, "--html")
    assert output_path(tmp_path / "new" / "deeper" / "out.html", "--html") == tmp_path / "new/deeper/out.html"
    assert output_path(tmp_path / "file", "--html") == tmp_path / "file"  # a regular file is replaced


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_output_path_refuses_a_read_only_directory(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(InputError, match="is not writable"):
            output_path(ro / "out.html", "--html")
    finally:
        ro.chmod(0o700)


def test_atomic_writes_replace_only_regular_files(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):
        write_text_atomically(fifo, "<html>")
    assert fifo.is_fifo() and [p.name for p in tmp_path.iterdir()] == ["fifo"]  # no temporary left
    tmp = tmp_path / "t"
    tmp.write_text("new")
    with pytest.raises(InputError):
        replace_atomically(tmp, fifo)
    target = write_text_atomically(tmp_path / "a" / "b.html", "hello")
    assert target.read_text() == "hello"
    write_text_atomically(target, "again")
    assert target.read_text() == "again"


@pytest.mark.parametrize(("argv", "expected"), [
    (["search", "scene", SEARCH_SCENE, "--problem-out", "/dev/full"],
     "--problem-out /dev/full: exists and is not a regular file"),
    (["search", "scene", SEARCH_SCENE, "--problem-out", "{tmp}"], "is a directory"),
    (["search", "scene", SEARCH_SCENE, "--html", "{tmp}/file/x.html"], "is not a directory"),
    (["demo", "--html", "{tmp}"], "--html {tmp}: is a directory"),
    (["plot", "capture", "juice_bottle", "-o", "{tmp}/fig.bmp"], "a figure is written as"),
    (["validate", "capture", "--plot", "/dev/null"], "--plot /dev/null: exists and is not a regular file"),
    (["bench", "search", "--plot", "{tmp}"], "is a directory"),
    (["bench", "mpf", "--plot", "{tmp}/x.gif"], "a figure is written as"),
    (["bench", "clutter", "--figure", "{tmp}"], "is a directory"),
    (["bench", "clutter", "--scenes-dir", "{tmp}/file"],
     "--scenes-dir {tmp}/file: exists and is not a directory"),
    (["bench", "push-grasp", "--scenes-dir", "{tmp}/file/x"], "is not a directory"),
    (["validate", "clutter", "--scenes-dir", "{tmp}/file"], "exists and is not a directory"),
    (["calibrate", "pushes", CALIBRATION_PUSHES, "--object", "poptart_box", "-o", "{tmp}"],
     "-o {tmp}: is a directory"),
    (["calibrate", "pushes", CALIBRATION_PUSHES, "--object", "poptart_box", "-o", "/dev/full"],
     "-o /dev/full: exists and is not a regular file"),
    (["calibrate", "pushes", CALIBRATION_PUSHES, "--object", "poptart_box", "-o", "{tmp}/file/c.yaml"],
     "is not a directory"),
    (["validate", "mcube", "{tmp}", "--calibrate", "0.3", "--plot", "{tmp}"], "--plot {tmp}: is a directory"),
    (["validate", "mcube", "{tmp}", "--calibrate", "0.3", "--plot", "{tmp}/c.jpg"], "a figure is written as"),
    (["validate", "mcube", "{tmp}", "--calibrate", "0.3", "--plot", "/dev/full"], "not a regular file"),
])
def test_output_paths_are_checked_before_the_run(tmp_path, capsys, argv, expected):
    (tmp_path / "file").write_text("keep")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    assert expected.replace("{tmp}", str(tmp_path)) in one_error_line(capsys)
    assert (tmp_path / "file").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


# ------------------------------------------------------------------------------------ subprocesses
ALIAS_BOMB = ('a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
              + "".join(f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi",
                                                                                strict=True)))


def _bounded() -> None:
    """In the child: 4 GiB of address space (Drake loads in about 2) and 60 s of CPU."""
    resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, 4 * 2**30))
    resource.setrlimit(resource.RLIMIT_CPU, (60, 60))


@pytest.mark.parametrize(("name", "content", "command", "expected"), [
    ("bomb.yaml", ALIAS_BOMB, ["scenario", "check"], "YAML aliases (*a) are not allowed"),
    ("passwd", "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n",
     ["scenario", "check"], "the top level must be a mapping"),
    ("empty.yaml", "", ["scenario", "check"], "empty scenario"),
    ("p.json", '{"objects": {"A": {"time": NaN}}, "volumes": []}', ["search", "solve"],
     "NaN is not a JSON number"),
    ("p.json", "[" * 100_000, ["search", "solve"], "nested 100000 levels deep"),
])
def test_cli_subprocess_one_line_exit_2(tmp_path, name, content, command, expected):
    path = tmp_path / name
    path.write_text(content)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "drake_push.cli", *command, str(path)],
                          capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path,
                          preexec_fn=_bounded)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drake-push: error: "), proc.stderr
    assert expected in lines[0] and "Traceback" not in proc.stderr
    assert "root:x" not in proc.stderr and len(lines[0]) < 300
    assert proc.stdout == ""


@pytest.mark.parametrize("argv", [
    ["search", "scene", SEARCH_SCENE, "--html", "{tmp}/x.html"],
    ["demo", str(DIAGRAMS_DIR / "search_fridge.yaml"), "--html", "{tmp}/x.html"],
])
def test_camera_image_folder_beside_the_replay_is_checked_before_the_run(tmp_path, capsys, argv):
    (tmp_path / "x_camera").write_text("keep")
    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    assert f"camera images {tmp_path}/x_camera: exists and is not a directory" in one_error_line(capsys)
    assert (tmp_path / "x_camera").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x_camera"]


def test_figures_are_written_atomically_at_the_path_reported(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_push.viz.figures import save_figure

    fig = plt.figure()
    try:
        assert save_figure(fig, tmp_path / "fig") == tmp_path / "fig.png"  # -o DIR writes DIR.png: says so
        assert (tmp_path / "fig.png").read_bytes().startswith(b"\x89PNG")
        assert save_figure(fig, tmp_path / "fig.svg").read_text().lstrip().startswith("<?xml")
        os.mkfifo(tmp_path / "pipe.png")
        with pytest.raises(InputError, match="not a regular file"):
            save_figure(fig, tmp_path / "pipe.png")
    finally:
        plt.close(fig)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png", "fig.svg", "pipe.png"]


def test_camera_images_replace_only_regular_files(tmp_path):
    from drake_push.core.paths import camera_image_dir
    from drake_push.demos.search import _save_png

    assert camera_image_dir(tmp_path / "out" / "demo.html") == tmp_path / "out" / "demo_camera"
    image = np.zeros((4, 4, 3), np.uint8)
    os.mkfifo(tmp_path / "look_00.png")
    with pytest.raises(InputError, match="not a regular file"):
        _save_png(image, tmp_path / "look_00.png")
    assert (tmp_path / "look_00.png").is_fifo() and len(list(tmp_path.iterdir())) == 1
    (tmp_path / "look_01.png").write_text("old")
    _save_png(image, tmp_path / "look_01.png")
    assert (tmp_path / "look_01.png").read_bytes().startswith(b"\x89PNG")


def _leaf_commands():
    """(words, parser) of every command, from the CLI's own parser."""
    import argparse

    from drake_push.cli import build_parser

    todo = [([], build_parser())]
    while todo:
        words, parser = todo.pop()
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            yield words, parser
        for action in subs:
            todo += [([*words, name], sub) for name, sub in action.choices.items()]


SEEDED = sorted(" ".join(w) for w, p in _leaf_commands()
                if any("--seed" in a.option_strings for a in p._actions))


def test_every_seeded_command_is_listed():
    assert len(SEEDED) >= 8 and {"search solve", "bench mpf", "calibrate pushes"} <= set(SEEDED)


@pytest.mark.parametrize("command", SEEDED)
@pytest.mark.parametrize("seed", ["-1", "4294967296", "1.5", "nan"])
def test_every_seeded_command_refuses_a_bad_seed_before_work(capsys, command, seed):
    words = command.split()
    parser = dict((" ".join(w), p) for w, p in _leaf_commands())[command]
    positionals = ["x" for a in parser._actions if not a.option_strings and a.nargs not in ("?", "*")]
    extra = ["--object", "poptart_box"] if command == "calibrate pushes" else []
    assert main([*words, *positionals, *extra, "--seed", seed]) == 2
    assert "argument --seed: must be" in one_error_line(capsys)


def test_an_interrupt_masked_as_another_exception_still_exits_130(monkeypatch, capsys):
    """Python called from C++ (Drake's bindings) can turn the KeyboardInterrupt into, e.g., a
    TypeError from pybind11's overload resolution: the signal handler's flag says what happened."""
    import signal

    import drake_push.cli as cli

    def masked(argv):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
        except KeyboardInterrupt:
            raise TypeError("__init__(): incompatible constructor arguments") from None
        return 0

    monkeypatch.setattr(cli, "_main", masked)
    before = signal.getsignal(signal.SIGINT)  # Python's default, or SIG_IGN in a background job
    assert cli.main(["demo"]) == 130
    assert capsys.readouterr().err == "drake-push: interrupted\n"
    assert signal.getsignal(signal.SIGINT) is before  # the handlers restored
