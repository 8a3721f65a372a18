"""Each notebook executed once a test session, in its own kernel, with its
:data:`CHECKS` run after the last cell: ``tests/test_notebooks.py`` checks
what it shows, ``tests/test_docs.py`` builds the site from its outputs
(so that the suite runs each notebook once)."""
import copy
import functools
import glob
import os
import tempfile

import nbformat
from nbclient import NotebookClient

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOTEBOOKS = sorted(glob.glob(os.path.join(ROOT, "notebooks", "*.ipynb")))

#: What each notebook shows, checked in its kernel once it has run.
CHECKS = {
    '01_block_diagram.ipynb': (
        "assert diagram.GetInputPort('elevation').size() == 2\n"
        "assert diagram.GetInputPort('elevation_acceleration').size() == 1\n"
        'assert diagram.CreateDefaultContext().num_continuous_states() == 9   # 6 of the plant, 3 of the leads\n'
        'assert frequency_response(diagram, [1.0]).magnitude_db[0] < -75   # the design target at 1 Hz\n'
    ),
    '02_linear_design.ipynb': (
        'assert abs(reduced.phase_margin_deg - 76.3) < 0.1\n'
        "assert full_poles.real.max() > 500       # the report's PID is unstable on Fig. 7\n"
        'assert abs(h.magnitude_db[0] + 79.60) < 0.01\n'
        'import warnings\n'
        'with warnings.catch_warnings(record=True) as caught:\n'
        "    warnings.simplefilter('always')\n"
        "    build_gree_diagram(p, gains, fidelity='full')\n"
        "assert any(type(w.message).__name__ == 'UnstableLoopWarning' for w in caught)\n"
    ),
    '03_friction.ipynb': (
        'assert worst < 1e-6\n'
        'assert abs(T.max() / Tc - 1) < 1e-4\n'
    ),
    '04_vibration_response.ipynb': (
        "assert s['peak_error_mdeg'] < 1.0          # the report's claim, on its own modelling\n"
        "assert rp.summary['status'] == 'saturated' and 0 < rp.summary['simulated_s'] < 0.05\n"
    ),
    '05_antenna_pointing.ipynb': (
        "assert rms['gree'] < 0.5 * rms['gimbal']\n"
    ),
    '06_monte_carlo.ipynb': (
        'assert spec.draw(3) == spec_from_mapping({**spec.to_plain(), "samples": 100}).draw(3)\n'
        'assert [r["index"] for r in rows] == list(range(8))\n'
        'assert summary["count_by_status"]["ok"] == 8\n'
        'assert y["of"] == 8 and 0 <= y["ci95"][0] <= y["fraction"] <= y["ci95"][1] <= 1\n'
        'assert sum(even) > sum(odd)\n'
        'assert spec.design == "nominal" and not sens["controller.f_hz"]["within_grid"]\n'
        'assert sens["controller.f_hz"]["effect_mdeg"] < 0      # the 500 Hz entry reads less error\n'
        'assert os.path.getsize(os.path.join(out, "sweep.png")) > 0\n'
    ),
    '07_wind_and_fusion.ipynb': (
        "assert res['gree'].rms_mdeg > 30.0            # the GREE alone reads the vibration\n"
        "assert not res['encoder'].within_ka             # the encoder cannot see the wind's deflection\n"
        "assert res['all'].within_ka and res['gree_encoder'].within_ka\n"
        "assert fm['all']['pointing_rms_mdeg'] < fm['encoder']['pointing_rms_mdeg']\n"
        "assert g['gree_gyro']['nominal']['median_mdeg'] < g['encoder']['nominal']['median_mdeg']\n"
        "assert r1[metric('encoder')] > 1.5 * r0[metric('encoder')]\n"
        "assert abs(r1[metric('gree_encoder')] / r0[metric('gree_encoder')] - 1) < 0.05\n"
        'assert np.sqrt(np.mean(gyro ** 2)) < 0.5   # the gyro sees the flexure\n'
    ),
}



@functools.lru_cache(maxsize=None)
def executed(path):
    """The notebook at ``path`` as run with its checks (in a temporary
    folder, under the kernel's own inline backend): its cells with their
    outputs, the checks' cell left out. Raises nbclient's
    ``CellExecutionError`` for a cell, or a check, that fails. Shared: do
    not modify it."""
    nb = nbformat.read(path, as_version=4)
    run = copy.deepcopy(nb)
    run.cells.append(nbformat.v4.new_code_cell(CHECKS[os.path.basename(path)]))
    backend = os.environ.pop("MPLBACKEND", None)      # the kernel's own (inline)
    try:
        with tempfile.TemporaryDirectory() as cwd:
            NotebookClient(run, timeout=600, kernel_name="python3",
                           resources={"metadata": {"path": cwd}}).execute()
    finally:
        if backend is not None:
            os.environ["MPLBACKEND"] = backend
    for cell, done in zip(nb.cells, run.cells):
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = done.outputs, done.execution_count
    return nb
