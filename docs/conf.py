"""Sphinx configuration of gree-drake's documentation site.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (the ``docs``
extra installs what it needs). The notebooks are shown as committed, not
executed (``nb_execution_mode = "off"``); the figures are ``docs/figures``,
which ``python -m gree_drake.design_report --plots docs/figures`` writes.
"""
import os
import sys

from docutils import nodes
from docutils.parsers.rst import Directive

sys.path.insert(0, os.path.abspath(".."))

project = "gree-drake"
author = "gree-drake developers"
copyright = "2026, gree-drake developers"
release = version = "0.1.0"

extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc", "myst_nb"]
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "pointing/*/*.md", "**.ipynb_checkpoints", "sweep_example.yaml",
                    "sweep_tolerance.yaml"]
nb_execution_mode = "off"
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False,
                           "exclude-members": "set"}   # matplotlib's generated Figure.set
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


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystem)
