"""The public entry points' ``Examples`` sections run as doctests, as
python-control's do: an example that no longer gives what it shows fails."""
import doctest
import importlib
import warnings

import pytest

#: The modules whose docstrings carry examples.
MODULES = ["gree_drake.params", "gree_drake.controllers.pid", "gree_drake.diagram.build",
           "gree_drake.analysis.linear", "gree_drake.simulation.run",
           "gree_drake.simulation.scenarios", "gree_drake.statespace"]


@pytest.mark.parametrize("name", MODULES)
def test_the_examples_run(name):
    module = importlib.import_module(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # an example shows results, not warnings
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS
                                 | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.attempted > 0, f"{name}: no example ran"
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} failed"


def test_every_entry_point_has_an_example():
    from gree_drake import GreeParams, build_gree_diagram, design_pid
    from gree_drake.analysis import closed_loop_poles, frequency_response, linearize
    from gree_drake.simulation.run import simulate
    from gree_drake.simulation.scenarios import run_scenario
    for f in (GreeParams, build_gree_diagram, design_pid, closed_loop_poles,
              frequency_response, linearize, simulate, run_scenario):
        assert "Examples\n" in (f.__doc__ or "") and ">>> " in f.__doc__, f.__name__
