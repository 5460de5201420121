"""The example notebooks under examples/ run top to bottom (nbclient, a real IPython kernel),
are stored without outputs, and all three run in under 2 minutes together."""

from __future__ import annotations

import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOTEBOOKS = ("scenario_study.ipynb", "validation_calibration.ipynb", "design_sweep.ipynb")
_TIMES: dict[str, float] = {}


def test_the_three_notebooks_exist():
    assert sorted(p.name for p in EXAMPLES.glob("*.ipynb")) == sorted(NOTEBOOKS)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_is_stored_without_outputs(name):
    nb = nbformat.read(EXAMPLES / name, as_version=4)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, (name, cell.source[:60])


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs(name, tmp_path):
    nb = nbformat.read(EXAMPLES / name, as_version=4)
    t0 = time.perf_counter()
    NotebookClient(
        nb, timeout=240, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    _TIMES[name] = time.perf_counter() - t0
    print(f"{name}: {_TIMES[name]:.1f} s")
    errors = [
        o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"
    ]
    assert not errors
    text = "".join(
        o.get("text", "")
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "stream"
    )
    assert "Traceback" not in text and "warning:" not in text.lower()


def test_notebooks_run_in_under_two_minutes():
    if len(_TIMES) < len(NOTEBOOKS):
        pytest.skip("needs the three notebook runs of this session")
    total = sum(_TIMES.values())
    print(
        f"notebooks: {', '.join(f'{k} {v:.1f} s' for k, v in _TIMES.items())}; total {total:.1f} s"
    )
    assert total < 120
