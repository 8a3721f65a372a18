"""Random sweep specs (issue 15's bad input): the only outcomes are a spec
whose every draw builds, or a ``ValueError`` naming the key or the field,
never another exception, before anything runs."""
import re

from hypothesis import HealthCheck, example, given, settings, strategies as st

from gree_drake.sweeps.spec import DISTRIBUTIONS, spec_from_mapping

FIELDS = ["params.mass.I1", "params.friction.Tc", "params.accelerometer.SF",
          "vibration.synthetic.seed", "controller.f_hz", "model.friction",
          "settings.execution", "settings.duration", "track.elevation_deg",
          "params.mass.nope", "name", "params", "vibration.synthetic.modes"]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-5, 2000),
                    st.floats(allow_nan=True, allow_infinity=True, width=32),
                    st.text(max_size=5), st.sampled_from(["hybrid", "dahl", "full"]))
ARGS = st.one_of(SCALARS, st.lists(SCALARS, max_size=3),
                 st.lists(st.lists(st.floats(0.001, 900), min_size=3, max_size=3),
                          max_size=3))
#: Plausible distributions (most draws build), beside hostile ones.
NUMBER = st.floats(-0.5, 2000.0)
PLAUSIBLE = st.one_of(
    st.builds(lambda a: {"relative_normal": a}, st.floats(-0.1, 0.6)),
    st.builds(lambda a: {"relative_uniform": a}, st.floats(-0.1, 1.2)),
    st.builds(lambda a, b: {"normal": [a, b]}, NUMBER, st.floats(-0.1, 10.0)),
    st.builds(lambda a, b: {"uniform": [a, b]}, NUMBER, NUMBER),
    st.builds(lambda a, b: {"integers": [a, b]}, st.integers(-5, 50), st.integers(-5, 50)),
    st.builds(lambda v: {"choice": v}, st.lists(SCALARS, min_size=1, max_size=3)),
    st.builds(lambda v: {"grid": v}, st.lists(SCALARS, min_size=1, max_size=3)))
DIST = st.one_of(PLAUSIBLE, PLAUSIBLE, PLAUSIBLE,
                 st.dictionaries(st.sampled_from(DISTRIBUTIONS + ("gamma",)), ARGS,
                                 min_size=1, max_size=2), SCALARS)
TOP = st.fixed_dictionaries({"samples": st.integers(1, 5)}, optional={
    "seed": st.integers(0, 50), "threshold_mdeg": st.floats(0.01, 10.0),
    "design": st.sampled_from(["nominal", "drawn", "x"]),
    "metric": st.sampled_from(["peak_error_mdeg", "readout_error_rms_mdeg", "speed"])})
KEYS = r"(scenario|samples|seed|threshold_mdeg|metric|design|vary)"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(TOP, st.dictionaries(st.sampled_from(FIELDS), DIST, max_size=3))
@example({"samples": 3}, {"vibration.synthetic.seed": {"integers": [0, 1e30]}})
@example({"samples": 3}, {"settings.execution": {"choice": ["python", 3]}})
@example({"samples": 4}, {"controller.f_hz": {"grid": [[0.01, 300, 300], []]}})
def test_random_specs_build_or_are_refused_by_field(top, vary):
    data = {"scenario": "paper", **top, "vary": vary}
    try:
        spec = spec_from_mapping(data)
        spec.check_draws()
    except ValueError as e:
        msg = str(e)
        assert re.match(rf"^({KEYS}|vary\.|params\.|settings\.|model\.|controller\.|"
                        r"track\.|vibration\.|name)", msg), msg
        assert "Traceback" not in msg
        return
    for i in range(spec.samples):
        sc = spec.scenario_for(i)
        assert sc.settings.duration > 0
        spec.design_params(i)
