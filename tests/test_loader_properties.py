"""Random malformed configs and vibration files (part of issue 13): the only
outcomes are a valid result or a ``ValueError`` naming a field or the file."""
import os
import re
import tempfile

import numpy as np
from hypothesis import HealthCheck, example, given, settings, strategies as st

from gree_drake.config import to_plain
from gree_drake.simulation import scenarios
from gree_drake.simulation.vibration import VibrationRecord, load_vibration

BASE = to_plain(scenarios.scenario("paper"))


def _paths(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _paths(v, prefix + k + ".")
        else:
            yield prefix + k


PATHS = sorted(_paths(BASE)) + ["params.motor.Rr", "model.fidelty", "nope", "settings.x"]
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10, 10),
                   st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=6), st.lists(st.integers(-3, 3), max_size=3),
                   st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


def _nest(path, value):
    out = value
    for key in reversed(path.split(".")):
        out = {key: out}
    return out


def _yaml(obj):
    from pydrake.common.yaml import yaml_dump
    return yaml_dump(obj)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), VALUES), min_size=1, max_size=4))
@example([("name", [])])                         # once a TypeError (unhashable name)
@example([("name", {"a": 1})])
@example([("name", 3)])
def test_malformed_configs_are_refused_by_field(entries):
    data = {}
    for path, value in entries:
        top = _nest(path, value)
        data = scenarios.merge_mappings(data, top)
    try:
        text = _yaml(data)
    except Exception:
        return                                   # not representable as YAML
    try:
        sc = scenarios.from_yaml_string(text)
    except ValueError as e:
        assert re.match(r"^[A-Za-z_][\w.\[\]]*: ", str(e)), str(e)
        return
    sc.validate()


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=200), st.sampled_from([".csv", ".npz"]))
def test_random_files_are_records_or_refused(content, suffix):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "vib" + suffix)
        with open(path, "wb") as f:
            f.write(content)
        try:
            rec = load_vibration(path)
        except ValueError as e:
            assert str(e).startswith(path), str(e)
            return
        except UnicodeDecodeError:
            raise AssertionError("a non-UTF-8 file must be refused by name")
        assert isinstance(rec, VibrationRecord) and np.all(np.diff(rec.t) > 0)
