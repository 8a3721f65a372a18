"""Sphinx configuration of gree-drake's documentation site.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (the ``docs``
extra installs what it needs). The API pages leave out what every Drake
system inherits and name each TemplateSystem's default instantiation as its
module does. The notebooks are committed without outputs: the build runs
each (myst-nb's cached execution, in a temporary folder; a failing cell
fails the build) and shows its outputs, and runs it again only when its code
changes (the cache: ``docs/_build/.jupyter_cache``). The other figures are
``docs/figures``, which ``python -m gree_drake.design_report --plots
docs/figures`` writes.
"""
import os
import sys
import warnings

from docutils import nodes
from docutils.parsers.rst import Directive

sys.path.insert(0, os.path.abspath(".."))

# numpydoc reports a docstring it cannot parse as a Python warning, which
# -W does not catch: an error here, but for Drake's own DiagramBuilder,
# whose docstring (not the package's) has a section numpydoc does not know.
warnings.filterwarnings("error", module=r"numpydoc\.docscrape")
warnings.filterwarnings("ignore", message=r"Unknown section .* of DiagramBuilder$",
                        module=r"numpydoc\.docscrape")

project = "gree-drake"
author = "gree-drake developers"
copyright = "2026, gree-drake developers"
release = version = "0.1.0"

extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc", "myst_nb"]
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "pointing/*/*.md", "**.ipynb_checkpoints", "sweep_example.yaml",
                    "sweep_tolerance.yaml"]
nb_execution_mode = "cache"
nb_execution_in_temp = True
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False,
                           "exclude-members": "set",   # matplotlib's generated Figure.set
                           "ignore-module-all": True}  # a re-export is documented at home
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
html_theme = "pydata_sphinx_theme"
html_title = "gree-drake"
html_theme_options = {"navigation_depth": 2, "show_toc_level": 2}
suppress_warnings = ["myst.header"]


class PydrakeSystem(Directive):
    """Drake's ``.. pydrake_system::`` block (a system's name and ports in
    YAML), shown as the port list it describes."""

    has_content = True

    def run(self):
        text = "\n".join(self.content)
        return [nodes.literal_block(text, text, language="yaml")]


def _drake_members():
    """What every Drake system has (its scalar conversions, its hooks): the
    blocks' pages document what the package adds, not Drake's API again."""
    from pydrake.systems.framework import Diagram, LeafSystem
    return set(dir(LeafSystem)) | set(dir(Diagram))


def _name_instantiations():
    """A TemplateSystem's default instantiation (``Rotor = Rotor_[None]``)
    is a class named ``Rotor_𝓣float𝓤``: named here as the module names it,
    so that its page heading reads ``Rotor`` (for the docs build only)."""
    import importlib
    import pkgutil
    import gree_drake
    for info in pkgutil.walk_packages(gree_drake.__path__, "gree_drake."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for attr, value in list(vars(module).items()):
            if isinstance(value, type) and "𝓣" in value.__name__ and "𝓣" not in attr:
                value.__name__ = value.__qualname__ = attr


def _skip(app, what, name, obj, skip, options):
    """Leave out Drake's inherited API and the mangled template names."""
    if "𝓣" in name or (what == "class" and name in DRAKE_MEMBERS):
        return True
    return None


def setup(app):
    global DRAKE_MEMBERS
    DRAKE_MEMBERS = _drake_members()
    _name_instantiations()
    app.add_directive("pydrake_system", PydrakeSystem)
    app.connect("autodoc-skip-member", _skip)
