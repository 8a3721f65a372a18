"""The package's house rules, read from its source with ``ast`` (issue 11).

- Layers: each module imports only modules of its own layer or below
  (docs/layout.md); imports inside functions count too.
- No import cycles between the package's modules.
- No function over 80 lines of code, docstrings, comments and nested
  definitions aside.
"""
import ast
import os

import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..", "gree_drake")

#: Layer of each top-level module or subpackage (a module may import its own
#: layer and those below). The base is ordered within itself.
LAYERS = {
    "units": 0.0, "requirements": 0.0, "geometry": 0.0, "holds": 0.0, "statespace": 0.0, "lazy": 0.0, "validation": 0.0, "scalar": 0.0, "ports": 0.0, "files": 0.0,
    "figures": 0.05, "config": 0.1,
    "params": 0.2,
    "blocks": 1, "controllers": 2, "diagram": 3, "analysis": 4, "simulation": 5,
    "error_budget": 6, "plots": 7, "sweeps": 8.5, "design_summary": 8.8, "lqg_summary": 8.85,
    "pointing": 8.9, "examples": 8.92, "startup": 8.95, "cli": 9, "simulate": 9.1, "budget": 9.1, "design_report": 9.1,
    "sweep": 9.1, "pointing_study": 9.1, "pointing_uncertainty": 9.1,
    "__init__": 9.1,
}
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 500


def _modules():
    """``{dotted name: path}`` of every module in the package."""
    out = {}
    for folder, _, files in os.walk(ROOT):
        for f in files:
            if f.endswith(".py"):
                rel = os.path.relpath(os.path.join(folder, f), ROOT)[:-3].split(os.sep)
                if rel[-1] == "__init__":
                    rel = rel[:-1]
                out[".".join(["gree_drake"] + rel)] = os.path.join(folder, f)
    return out


MODULES = _modules()


def _layer(module: str) -> float:
    parts = module.split(".")
    return LAYERS["__init__" if len(parts) == 1 else parts[1]]


def _imports(module: str, path: str, source: str | None = None):
    """``[(imported module, line)]``: every import of the package's own
    modules in ``path`` (or ``source``), at any depth (functions included)."""
    if source is None:
        source = open(path, encoding="utf-8").read()
    tree = ast.parse(source, path)
    package = module if path.endswith("__init__.py") else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names
                      if a.name.split(".")[0] == "gree_drake"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "gree_drake":
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.append((sub if sub in MODULES else target, node.lineno))
    return [(m, line) for m, line in found if m != module]


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def test_every_module_has_a_layer():
    for m in MODULES:
        _layer(m)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_run_down_the_layers(module):
    up = [(target, line) for target, line in GRAPH[module]
          if _layer(target) > _layer(module)]
    assert not up, f"{module} imports up the layers: {up}"


def _find_cycle(graph):
    """An import cycle of ``graph`` (``{module: [(target, line)]}``) as a list
    of modules, or None."""
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for target, _ in graph.get(m, []):
            if state.get(target) == "open":
                return stack[stack.index(target):] + [target]
            if target not in state:
                found = visit(target)
                if found:
                    return found
        stack.pop()
        state[m] = "done"
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_no_import_cycles():
    cycle = _find_cycle(GRAPH)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_layer_rule_can_fail():
    """The checker sees an upward import inside a function, and a cycle."""
    assert _layer("gree_drake.blocks.rotor") < _layer("gree_drake.simulation.run")
    src = "def f():\n    from ..simulation.run import simulate\n"
    probe = os.path.join(ROOT, "blocks", "probe.py")          # never written
    assert _imports("gree_drake.blocks.probe", probe, src) == [
        ("gree_drake.simulation.run", 2)]
    assert _find_cycle({"a": [("b", 1)], "b": [("c", 1)], "c": [("a", 1)]}) == [
        "a", "b", "c", "a"]
    assert _find_cycle({"a": [("b", 1)], "b": [], "c": [("a", 1)]}) is None


def _code_lines(fn: ast.AST, source_lines) -> int:
    """Lines of code of ``fn`` itself: no docstring, blank or comment lines,
    nor the lines of functions and classes defined inside it."""
    lines = set(range(fn.body[0].lineno, fn.end_lineno + 1))
    first = fn.body[0]
    if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        lines -= set(range(first.lineno, first.end_lineno + 1))
    for node in ast.walk(fn):
        if node is not fn and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                ast.ClassDef)):
            lines -= set(range(node.lineno, node.end_lineno + 1))
    return sum(1 for n in lines
               if source_lines[n - 1].strip() and not source_lines[n - 1].strip().startswith("#"))


def test_no_long_functions():
    long = []
    for m, path in MODULES.items():
        text = open(path, encoding="utf-8").read()
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text, path)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _code_lines(node, lines)
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{m}.{node.name}: {n} lines")
    assert not long, long


def test_the_lazy_namespaces_resolve_every_public_name_and_refuse_others():
    import importlib
    for name in ("gree_drake", "gree_drake.simulation"):
        mod = importlib.import_module(name)
        for public in mod.__all__:
            assert getattr(mod, public) is not None, (name, public)
        assert not hasattr(mod, "no_such_name")
        assert set(mod.__all__) <= set(dir(mod))


def _defined_classes(folder: str) -> dict:
    """``{class name: module}`` of every class (and TemplateSystem) defined in
    the modules of ``folder``, with the names they are bound to (``Motor`` for
    ``Motor_[None]``)."""
    out = {}
    for m, path in MODULES.items():
        if m.split(".")[1:2] != [folder]:
            continue
        tree = ast.parse(open(path, encoding="utf-8").read())
        for node in tree.body:
            if isinstance(node, ast.ClassDef):
                out[node.name] = m
            elif isinstance(node, ast.FunctionDef) and any(
                    "TemplateSystem" in ast.unparse(d) for d in node.decorator_list):
                out[node.name] = m
            elif isinstance(node, ast.Assign) and isinstance(node.value, ast.Subscript):
                for t in node.targets:
                    if isinstance(t, ast.Name):
                        out[t.id] = m
    return out


CONTROLLER_AND_BLOCK_TYPES = {**_defined_classes("controllers"), **_defined_classes("blocks")}


def _isinstance_of_others(module: str, path: str):
    """``isinstance`` calls in ``module`` on a controller or block type that
    another module defines: ``[(type name, line)]``."""
    found = []
    for node in ast.walk(ast.parse(open(path, encoding="utf-8").read())):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id == "isinstance" and len(node.args) == 2):
            types = node.args[1].elts if isinstance(node.args[1], ast.Tuple) else [node.args[1]]
            for t in types:
                name = t.id if isinstance(t, ast.Name) else getattr(t, "attr", None)
                home = CONTROLLER_AND_BLOCK_TYPES.get(name)
                if home is not None and home != module:
                    found.append((name, node.lineno))
    return found


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_isinstance_on_a_controller_or_block_type_outside_its_module(module):
    """A controller is asked (``realize``, ``describe``, ``kind``), a block
    offers hooks (``input_limit``): no ladder of types elsewhere."""
    assert not _isinstance_of_others(module, MODULES[module])


def test_the_isinstance_rule_can_fail():
    src = "from gree_drake.controllers.pid import Pid\nx = isinstance(y, Pid)\n"
    import tempfile
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(src)
    assert _isinstance_of_others("gree_drake.simulation.run", f.name) == [("Pid", 2)]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_is_imported_from_another_module(module):
    """A name with a leading underscore is its module's own."""
    tree = ast.parse(open(MODULES[module], encoding="utf-8").read())
    private = [(a.name, node.lineno) for node in ast.walk(tree)
               if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "")
                                                        .startswith("gree_drake"))
               for a in node.names if a.name.startswith("_") and a.name != "__future__"
               and node.module != "__future__"]
    assert not private, private


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_is_over_500_lines(module):
    """A module holds one concept; past 500 lines (docstrings included) it
    holds several: split it by job."""
    with open(MODULES[module], encoding="utf-8") as f:
        n = sum(1 for _ in f)
    assert n <= MAX_MODULE_LINES, f"{module}: {n} lines"


def test_nothing_imports_the_examples():
    """The examples are the top of the library: a model the studies use
    lives in its layer (the antenna's axis and servo in ``pointing.axis``)."""
    bad = [(m, imp, line) for m, path in _modules().items()
           if not m.startswith("gree_drake.examples")
           for imp, line in _imports(m, path) if imp.startswith("gree_drake.examples")]
    assert not bad, bad


def _same_file_names(paths):
    """``{file name: [path, ...]}`` of the names more than one module has
    (``__init__.py`` and ``__main__.py`` aside)."""
    by_name = {}
    for path in paths:
        name = os.path.basename(path)
        if name not in ("__init__.py", "__main__.py"):
            by_name.setdefault(name, []).append(os.path.relpath(path, ROOT))
    return {n: p for n, p in by_name.items() if len(p) > 1}


def test_no_two_modules_share_a_file_name():
    """One name, one module: a traceback's or an import's file name says
    which module it is (``plant.py`` was two)."""
    twins = _same_file_names(MODULES.values())
    assert not twins, twins


def test_the_file_name_rule_can_fail():
    paths = [os.path.join(ROOT, "analysis", "plant.py"), os.path.join(ROOT, "pointing", "plant.py"),
             os.path.join(ROOT, "pointing", "__init__.py"), os.path.join(ROOT, "__init__.py")]
    assert list(_same_file_names(paths)) == ["plant.py"]


def _unused_imports(module: str, path: str, source: str | None = None) -> list:
    """The package's names ``module`` imports and never uses: a re-export,
    which would make a second home for the name (``__init__`` namespaces aside)."""
    source = open(path, encoding="utf-8").read() if source is None else source
    tree = ast.parse(source, path)
    used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    used |= {n.value.id for n in ast.walk(tree)
             if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith(
                "gree_drake")):
            out += [f"{a.asname or a.name} (line {node.lineno})" for a in node.names
                    if (a.asname or a.name) not in used]
    return out


@pytest.mark.parametrize("module", [m for m, p in MODULES.items()
                                    if not p.endswith("__init__.py")])
def test_no_module_re_exports_a_name(module):
    """Each name has one home: a module imports what it uses, and a user
    imports a name from where it is defined."""
    unused = _unused_imports(module, MODULES[module])
    assert not unused, f"{module} imports and does not use: {', '.join(unused)}"


def test_the_re_export_rule_can_fail():
    src = "from .elevation import connect_elevation  # noqa: F401\nx = 1\n"
    assert _unused_imports("gree_drake.diagram.build", "build.py", src) == [
        "connect_elevation (line 1)"]


def _public_twins(paths):
    """``{name: [module, ...]}`` of the public top-level functions and classes
    defined in more than one module (the commands' ``main`` aside)."""
    by_name = {}
    for path in paths:
        if path.endswith("__init__.py"):
            continue
        for node in ast.parse(open(path, encoding="utf-8").read(), path).body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not (
                    node.name.startswith("_") or node.name == "main"):
                by_name.setdefault(node.name, []).append(os.path.relpath(path, ROOT))
    return {n: p for n, p in by_name.items() if len(p) > 1}


def test_no_two_modules_define_one_public_name():
    """One name, one thing: ``design_model`` was the LQG's and the fused
    readouts' models, ``pointing_run`` the study's and the example's."""
    assert not _public_twins(MODULES.values())


def test_the_public_name_rule_can_fail(tmp_path):
    for name in ("a.py", "b.py"):
        (tmp_path / name).write_text("def design_model():\n    pass\n\ndef main():\n    pass\n")
    assert list(_public_twins([str(tmp_path / "a.py"), str(tmp_path / "b.py")])) == [
        "design_model"]
