"""Every combination of the model options, plain, compiled and monolithic (issues 11, 12).

Each builds, or is refused with a ``ValueError`` naming the option and the
rule; ``ModelOptions.validate`` refuses exactly what the builder refuses; the
combinations with only continuous state linearize to finite poles, one per
state, and the compiled diagram has the same poles as the plain one (but for
Dahl friction at rest, which only the plain blocks linearize).
"""
import itertools
import warnings

import numpy as np
import pytest

from gree_drake import GreeParams, ModelOptions, build_gree_diagram
from gree_drake.analysis import closed_loop_poles
from gree_drake.diagram.options import OPTION_VALUES
from gree_drake.diagram.compile import PythonFallbackWarning

COMBINATIONS = [dict(zip(OPTION_VALUES, values))
                for values in itertools.product(*OPTION_VALUES.values())]
P = GreeParams()


def _id(c):
    return "-".join(c.values())


def test_every_option_is_enumerated():
    assert len(COMBINATIONS) == 2 * 2 * 2 * 4 * 2 * 2 * 2
    assert set(OPTION_VALUES) | {"compensation_gain"} == set(ModelOptions.__dataclass_fields__)


def _refusal(combo):
    try:
        ModelOptions(**combo)
    except ValueError as e:
        return str(e)
    return None


@pytest.mark.parametrize("combo", COMBINATIONS, ids=_id)
def test_builds_or_is_refused_by_name(combo):
    refused = _refusal(combo)
    for fast in ("python", "compiled", "monolithic"):
        if refused is not None:
            with pytest.raises(ValueError) as e:
                build_gree_diagram(P, **combo, execution=fast)
            name, rule = str(e.value).split(":", 1)
            assert name in OPTION_VALUES, str(e.value)
            assert "needs" in rule and "=" in rule, str(e.value)
            assert str(e.value) == refused
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("error", PythonFallbackWarning)   # nothing silently Python
            d = build_gree_diagram(P, options=ModelOptions(**combo), execution=fast)
        assert d.HasOutputPort("elevation_error")
        assert d.HasOutputPort("friction_reversals") == (combo["friction"] == "hybrid"
                                                          and fast != "monolithic")


LINEARIZABLE = [c for c in COMBINATIONS
                if _refusal(c) is None and c["friction"] != "hybrid"]


@pytest.mark.parametrize("combo", LINEARIZABLE, ids=_id)
@pytest.mark.filterwarnings("ignore::gree_drake.UnstableLoopWarning")
def test_continuous_combinations_linearize(combo):
    """The report's PID (its poles are not repeated: the lead PID's two equal
    lead sections make the compiled form's poles agree to 4e-3 only)."""
    plain = build_gree_diagram(P, options=ModelOptions(**combo), controller="pid")
    n = plain.CreateDefaultContext().num_continuous_states()
    poles = closed_loop_poles(plain)
    assert len(poles) == n and np.all(np.isfinite(poles))
    fast = build_gree_diagram(P, options=ModelOptions(**combo), execution="compiled", controller="pid")
    if combo["friction"] == "dahl":
        # Drake differentiates the compiled |beta'| symbolically, and its
        # derivative at beta' = 0 (at rest) is 0/0: refused, saying to
        # linearize the plain blocks, whose AutoDiff |x| has slope 0 there
        # (gree_drake.scalar.absolute).
        with pytest.raises(ValueError, match="execution='python'"):
            closed_loop_poles(fast)
        return
    fast_poles = closed_loop_poles(fast)
    # the same linear model, pole for pole: the constant dummy states of the
    # compiled form's stateless C++ blocks (a stateless SymbolicVectorSystem
    # in a Diagram aborts drake 1.51.1) are left out
    assert len(fast_poles) == n, (combo, len(fast_poles), n)
    gap = [np.min(np.abs(fast_poles - q)) / max(abs(q), 1.0) for q in poles]
    assert max(gap) < 1e-6, (combo, max(gap))


def test_the_hybrid_combinations_are_refused_by_linearize():
    d = build_gree_diagram(P, friction="hybrid")
    with pytest.raises(ValueError, match="discrete or abstract state"):
        closed_loop_poles(d)


def test_keyword_options_override_and_unknown_ones_are_refused():
    d = build_gree_diagram(P, options=ModelOptions(fidelity="full"), fidelity="reduced")
    assert d.GetSubsystemByName("motor").num_continuous_states() == 0
    with pytest.raises(ValueError, match="fidelty: not a model option"):
        build_gree_diagram(P, fidelty="full")


def test_physical_absolute_lever_arm_builds():
    """The defect of issue 11: a MatrixGain bound over the compile function."""
    opts = ModelOptions(sensor="physical", back_emf="absolute", compensation="lever_arm")
    for fast in ("python", "compiled"):
        assert build_gree_diagram(P, options=opts, execution=fast).HasOutputPort("encoder_angle")
