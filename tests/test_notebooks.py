"""The notebooks in ``notebooks/``: committed clean, and each one runs.

* Committed without outputs: no code cell of a committed notebook holds outputs or an
  execution count (a notebook saved after running it fails here; clear its outputs).
* Runs: each notebook is executed with nbclient on the ``python3`` kernel (at most
  ``CELL_TIMEOUT`` s per cell) in a temporary working folder, offline
  (``WRISTDYN_NO_VIEWER=1``, ``MPLBACKEND=Agg``); no cell may raise, and each notebook
  must show at least one figure (``image/png`` output: the inline backend works headless).
  The file on disk is not modified by the run.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
EXPECTED = {
    "01_rig_dynamics_tour",
    "02_friction_identification",
    "03_coupling_maps",
    "04_thesis_reproduction",
}
#: per-cell execution limit [s]
CELL_TIMEOUT = 120


def _ids(path: Path) -> str:
    return path.stem


def test_every_notebook_is_there() -> None:
    assert {p.stem for p in NOTEBOOKS} >= EXPECTED, f"notebooks in {NOTEBOOK_DIR}: {NOTEBOOKS}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids)
def test_committed_without_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [
        k
        for k, cell in enumerate(nb.cells)
        if cell.cell_type == "code" and (cell.outputs or cell.execution_count is not None)
    ]
    assert not dirty, (
        f"{path.name}: code cells {dirty} hold outputs or execution counts; clear them "
        "before committing (Jupyter: clear outputs of all cells; or regenerate the notebooks "
        "with python notebooks/_build.py)"
    )


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids)
def test_notebook_runs(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WRISTDYN_NO_VIEWER", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        kernel_name="python3",
        timeout=CELL_TIMEOUT,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # raises CellExecutionError (with the traceback) if a cell fails
    outputs = [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]
    errors = [out for out in outputs if out.output_type == "error"]
    assert not errors, f"{path.name}: {[(e.ename, e.evalue) for e in errors]}"
    images = [out for out in outputs if "image/png" in out.get("data", {})]
    assert images, f"{path.name}: no figure (image/png output) was shown"
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before, f"{path.name} was rewritten"
