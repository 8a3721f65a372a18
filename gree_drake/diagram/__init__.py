"""The GREE diagram: its build (``ModelOptions``), its compiled fast path, its drawing."""
from .build import ModelOptions, build_gree_diagram
from .options import OPTION_VALUES
from .elevation import connect_elevation, stacked_elevation
from .compile import compiled, elevation_source, monolithic
from .render import render_png
from .rest import RestStateWarning, set_rest_state

__all__ = ["OPTION_VALUES", "ModelOptions", "build_gree_diagram", "connect_elevation",
           "stacked_elevation", "compiled",
           "elevation_source", "monolithic", "render_png", "RestStateWarning", "set_rest_state"]
