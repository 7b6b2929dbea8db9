"""Every tutorial notebook runs top to bottom (outputs are not kept), in its short mode, and each
cell that shows a replay inline produced its iframe."""

from pathlib import Path

import pytest

TUTORIALS = sorted((Path(__file__).resolve().parents[1] / "tutorials").glob("*.ipynb"))


@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_runs(path, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    notebook = nbformat.read(path, as_version=4)
    monkeypatch.setenv("MPLBACKEND", "Agg")  # figures render without a display
    monkeypatch.setenv("DRAKE_PUSH_TUTORIAL_QUICK", "1")  # notebooks may shorten their loops under test
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, with the cell and traceback, on the first failure
    errors = [o for c in notebook.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
    # every replay cell displayed the replay's page inline
    for cell in notebook.cells:
        if cell.cell_type == "code" and "show_replay(" in cell.source:
            shown = [o["data"]["text/html"] for o in cell.get("outputs", [])
                     if o.get("output_type") in ("execute_result", "display_data")
                     and "text/html" in o.get("data", {})]
            assert any("<iframe srcdoc=" in h and "MeshCat" in h for h in shown), \
                f"no inline replay: {cell.source[:80]}"
    # everything the notebook wrote is under out/ (git-ignored), nothing beside the notebook
    stray = [p.name for p in tmp_path.iterdir() if p.name not in ("out", ".ipynb_checkpoints")]
    assert not stray, f"outputs outside out/: {stray}"


def test_replay_tutorials_show_their_replays():
    """Each tutorial that makes a replay shows it inline."""
    nbformat = pytest.importorskip("nbformat")
    for path in TUTORIALS:
        source = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")
        makes = any(f in source for f in ("run_demo(", "run_push_grasp_demo(", "simulate_execution(",
                                          "run_search_demo(", "run_rearrangement(", "run_mpf_demo("))
        assert makes <= ("show_replay(" in source), path.name
