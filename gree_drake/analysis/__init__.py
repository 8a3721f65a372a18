"""Linear analysis of GREE diagrams, the report's derivation, and the design studies.

The linear API is re-exported here: ``from gree_drake.analysis import
linearize, frequency_response, closed_loop_poles, margins, ...``.
"""
from .analytic import analytic_error_response
from ..holds import balance
from .linear import (DERIVATIVE_STACKED_INPUTS, LinearModel, closed_loop_poles,
                     damping_ratios, frequency_response, linearize, log_grid)
from .response import FrequencyResponse
from .loop import Margins, loop_transfer, margins

__all__ = ["DERIVATIVE_STACKED_INPUTS", "FrequencyResponse", "LinearModel",
           "analytic_error_response", "balance", "closed_loop_poles", "damping_ratios",
           "frequency_response", "linearize", "log_grid", "Margins", "loop_transfer",
           "margins"]
