"""Every public function and class documents each of its parameters in a
numpydoc section (after python-control's ``docstrings_test.py``): the
``Parameters`` (or ``Other Parameters``) section of a function or a
constructor, the ``Attributes`` section of a dataclass. A parameter named only
in the prose does not count.
"""
import importlib
import inspect
import os
import warnings

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

ROOT = os.path.join(os.path.dirname(__file__), "..", "gree_drake")
SKIP_PARAMS = {"self", "cls", "converter"}
#: Command modules: their ``main(argv)`` is documented by ``--help``.
COMMANDS = {"gree_drake.simulate", "gree_drake.budget", "gree_drake.design_report",
            "gree_drake.sweep", "gree_drake.pointing_study", "gree_drake.pointing_uncertainty"}


def _modules():
    out = []
    for folder, _, files in os.walk(ROOT):
        for f in sorted(files):
            if f.endswith(".py") and f != "__main__.py":
                rel = os.path.relpath(os.path.join(folder, f), os.path.dirname(ROOT))
                name = rel[:-3].replace(os.sep, ".")
                out.append(name[:-len(".__init__")] if name.endswith(".__init__") else name)
    return sorted(out)


def _public():
    """``[(qualified name, object, the callable whose parameters it documents)]``."""
    seen, out = set(), []
    for m in _modules():
        mod = importlib.import_module(m)
        for name, obj in sorted(vars(mod).items()):
            if name.startswith("_") or not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", None) != m or id(obj) in seen:
                continue
            if m in COMMANDS and name == "main":
                continue
            seen.add(id(obj))
            if inspect.isclass(obj):
                init = obj.__dict__.get("_construct") or obj.__dict__.get("__init__")
                out.append((f"{m}.{name}", obj, init))
            else:
                out.append((f"{m}.{name}", obj, obj))
    return out


def _parameters(fn):
    if fn is None:
        return []
    params = inspect.signature(fn).parameters.values()
    return [p.name for p in params if p.name not in SKIP_PARAMS and not p.name.startswith("_")]


def _sections(obj):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        doc = ClassDoc(obj) if inspect.isclass(obj) else FunctionDoc(obj)
    names = set()
    for sec in ("Parameters", "Other Parameters") + (("Attributes",) if
                                                     inspect.isclass(obj) else ()):
        for p in doc[sec]:
            names |= {n.strip().lstrip("*") for n in p.name.split(",")}
    return names


def _audit():
    """``{qualified name: [parameters no section lists]}``."""
    out = {}
    for qual, obj, fn in _public():
        if not inspect.getdoc(obj):
            out[qual] = ["(no docstring)"]
            continue
        listed = _sections(obj)
        missing = [p for p in _parameters(fn) if p not in listed]
        if missing:
            out[qual] = missing
    return out


def test_every_public_parameter_is_documented_in_a_section():
    missing = _audit()
    assert not missing, "\n".join(f"{k}: {', '.join(v)}" for k, v in sorted(missing.items()))


def test_the_audit_can_fail():
    """A function whose parameter is only in the prose is caught."""
    def f(x, y):
        """``x`` and ``y`` in prose.

        Parameters
        ----------
        x : float
            Named.
        """
    assert "y" not in _sections(f) and "x" in _sections(f)


@pytest.mark.parametrize("cls", ["MassProperties", "MotorParams", "AccelerometerParams",
                                 "FrictionParams", "GreeParams"])
def test_parameter_classes_give_each_fields_unit_and_symbol(cls):
    import dataclasses
    from gree_drake import params
    obj = getattr(params, cls)
    attrs = {p.name: " ".join(p.desc) for p in ClassDoc(obj)["Attributes"]}
    for f in dataclasses.fields(obj):
        assert f.name in attrs, (cls, f.name)
        if not dataclasses.is_dataclass(f.type if isinstance(f.type, type) else None):
            desc = attrs[f.name]
            if "metadata" in dir(f) and f.metadata:
                assert ", " in f.metadata["doc"] and "default" in desc, (cls, f.name)
                assert "``" in desc or desc.startswith("Not in the tables"), (cls, f.name)
