"""Every notebook runs end to end (nbclient) and displays its figures inline
(``image/png`` outputs). The notebooks explain; the numbers they show are
checked here, by ``notebook_run.CHECKS`` run in the same kernel after the
last cell."""
import os

import nbformat
import pytest

from notebook_run import CHECKS, NOTEBOOKS, executed


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 3
    assert sorted(CHECKS) == sorted(os.path.basename(p) for p in NOTEBOOKS)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=os.path.basename)
def test_notebook_executes(path):
    nb = nbformat.read(path, as_version=4)
    # Committed without outputs (stripped).
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
    name = os.path.basename(path)
    assert not any("assert " in c.source for c in nb.cells if c.cell_type == "code"), (
        f"{name}: checks belong in CHECKS, not in the notebook")
    nb = executed(path)
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if "image/png" in o.get("data", {})]
    assert images, f"{name}: no figure shown inline"
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.get("output_type") == "error"]
    assert not errors
