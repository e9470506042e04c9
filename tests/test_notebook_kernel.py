"""A real notebook executed with nbclient in an IPython kernel (matplotlib's inline backend): each
plot a cell returns is shown once, reprs are short summaries, nothing dumps arrays."""

from __future__ import annotations

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

CELLS = [
    "%matplotlib inline\nimport numpy as np\nimport frachybrid as fh",
    'fh.bode("0.15 + 0.07/s^0.71").plot()',
    'loop = fh.Loop("4.39/(s+0.1746)", fh.clegg(0.2, 0.8))\nloop',
    "res = fh.simulate(loop, 5.0, 0.01)\nres",
    "res.plot()",
    "res.metrics()",
    "print(repr(loop)); print(repr(res))",
]


@pytest.fixture(scope="module")
def executed():
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(src) for src in CELLS]
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", allow_errors=False)
    client.execute()
    return nb


def _images(cell) -> int:
    return sum("image/png" in out.get("data", {}) for out in cell.outputs)


def test_a_returned_plot_is_shown_once(executed):
    assert _images(executed.cells[1]) == 1  # the Bode plot (shown twice before)
    assert _images(executed.cells[4]) == 1  # the simulation


@pytest.mark.parametrize(("index", "title"), [(2, "Loop"), (3, "SimulationResult"), (5, "StepMetrics")])
def test_results_display_as_summary_tables(executed, index, title):
    (out,) = [o for o in executed.cells[index].outputs if "text/html" in o.get("data", {})]
    page = out["data"]["text/html"]
    assert page.startswith(f"<div><b>{title}</b>")
    assert "array(" not in page
    assert len(page) < 5000


def test_plain_reprs_are_one_line_each(executed):
    text = "".join(o.get("text", "") for o in executed.cells[6].outputs)
    lines = text.strip().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("Loop(")
    assert lines[1].startswith("SimulationResult(")
    assert all(len(line) < 200 for line in lines)
