"""The named-signal linear model: its interconnections against
python-control's, its round trips through Drake and python-control, and its
refusals."""
import numpy as np
import pytest

from gree_drake.statespace import StateSpace

control = pytest.importorskip("control")


def _random(rng, n, m, p, dt=None, prefix=""):
    A = rng.normal(size=(n, n)) - 3 * np.eye(n)
    return StateSpace(A, rng.normal(size=(n, m)), rng.normal(size=(p, n)),
                      0.3 * rng.normal(size=(p, m)), dt,
                      tuple(f"{prefix}x{i}" for i in range(n)),
                      tuple(f"u{i}" for i in range(m)), tuple(f"y{i}" for i in range(p)))


def _same_response(ours, theirs, f=(0.0, 0.1, 1.0, 7.0)):
    for fi in f:
        s = 2j * np.pi * fi if ours.dt is None else np.exp(2j * np.pi * fi * ours.dt)
        np.testing.assert_allclose(ours.transfer(s), theirs(s), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("dt", [None, 0.01])
@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_feedback_is_python_controls(dt, sign):
    rng = np.random.default_rng(1)
    plant = _random(rng, 3, 2, 2, dt)
    ctrl = StateSpace(*(_random(rng, 2, 2, 2, dt).A, rng.normal(size=(2, 2)),
                        rng.normal(size=(2, 2)), 0.2 * rng.normal(size=(2, 2))),
                      dt=dt, states=("c0", "c1"), inputs=("y0", "y1"), outputs=("u0", "u1"))
    ours = plant.feedback(ctrl, sign)
    theirs = control.feedback(plant.to_control(), ctrl.to_control(), sign=sign)
    _same_response(ours, theirs)
    assert ours.states == ("x0", "x1", "x2", "c0", "c1")
    assert ours.inputs == plant.inputs and ours.outputs == plant.outputs


def test_feedback_routes_by_name():
    """A controller reading one output of two and driving one input of two
    is the same loop as the full-width one with zeros elsewhere."""
    rng = np.random.default_rng(2)
    plant = _random(rng, 3, 2, 2)
    k = StateSpace.gain([[2.0]], inputs=("y1",), outputs=("u0",))
    wide = StateSpace.gain([[0.0, 2.0], [0.0, 0.0]], inputs=("y0", "y1"), outputs=("u0", "u1"))
    _same_response(plant.feedback(k), lambda s: plant.feedback(wide).transfer(s))


def test_series_is_python_controls():
    rng = np.random.default_rng(3)
    first = _random(rng, 2, 1, 2)
    second = StateSpace(-np.eye(2), rng.normal(size=(2, 2)), rng.normal(size=(1, 2)),
                        rng.normal(size=(1, 2)), states=("x0", "s"), inputs=("y1", "y0"),
                        outputs=("z",))
    ours = first.series(second)
    # python-control is positional: order the first's outputs as the second reads them
    theirs = control.series(first.select(outputs=("y1", "y0")).to_control(),
                            second.to_control())
    _same_response(ours, theirs)
    assert ours.states == ("1:x0", "x1", "2:x0", "s") and ours.outputs == ("z",)


@pytest.mark.parametrize("dt", [None, 0.005])
def test_drake_and_python_control_round_trips(dt):
    rng = np.random.default_rng(4)
    model = _random(rng, 3, 2, 1, dt)
    back = StateSpace.from_linear_system(model.to_linear_system(), model.states, model.inputs,
                                         model.outputs)
    for key in "ABCD":
        np.testing.assert_array_equal(getattr(back, key), getattr(model, key))
    assert back.dt == dt
    c = model.to_control()
    assert c.input_labels == list(model.inputs) and c.state_labels == list(model.states)
    f = [0.0, 0.5, 3.0]
    fr = c.frequency_response(2 * np.pi * np.array(f))
    np.testing.assert_allclose(model.response(f, "u1", "y0"),
                               np.asarray(fr.complex)[0, 1], rtol=1e-10)


def test_lookup_by_name_and_its_errors():
    m = StateSpace(-np.eye(2), np.eye(2), [[1.0, 2.0]], [[0.0, 0.0]], states=("p", "v"),
                   inputs=("f", "g"), outputs=("y",))
    np.testing.assert_array_equal(m.output_row("y"), [1.0, 2.0])
    np.testing.assert_array_equal(m.input_column("g"), [0.0, 1.0])
    assert m.state_index("v") == 1 and m.input_index(1) == 1
    with pytest.raises(ValueError, match=r"output: 'z' is not one of this model's outputs \(y\)"):
        m.output_index("z")
    with pytest.raises(ValueError, match="input: index 2 outside 0..1"):
        m.input_index(2)
    assert m.select(inputs=("g",)).B.shape == (2, 1)


@pytest.mark.parametrize("kwargs, message", [
    (dict(states=("a", "a")), "states: each name once"),
    (dict(inputs=("f",)), "inputs: 1 names for 2 signals"),
    (dict(C=[[1.0]]), r"C: shape \(1, 1\)"),
    (dict(dt=0.0), "dt: a sample period > 0 s"),
    (dict(dt=float("nan")), "dt: a sample period > 0 s"),
])
def test_bad_models_are_refused_by_field(kwargs, message):
    args = dict(A=-np.eye(2), B=np.eye(2), C=[[1.0, 0.0]], D=[[0.0, 0.0]])
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        StateSpace(**args)


def test_interconnections_refuse_what_does_not_fit():
    a = StateSpace.gain([[1.0]], inputs=("u",), outputs=("y",))
    with pytest.raises(ValueError, match="other: its inputs w are not among"):
        a.series(StateSpace.gain([[1.0]], inputs=("w",), outputs=("z",)))
    with pytest.raises(ValueError, match="other: sampled every 0.1 s where this model is continuous"):
        a.feedback(StateSpace.gain([[1.0]], inputs=("y",), outputs=("u",), dt=0.1))
    with pytest.raises(ValueError, match="singular"):
        a.feedback(StateSpace.gain([[1.0]], inputs=("y",), outputs=("u",)), sign=1.0)
