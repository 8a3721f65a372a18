"""The sampled LQG by job, under one name: its design (:mod:`.lqg_design`), the
analysis of the loop it closes (:mod:`.sampled_loop`), the studies over its weights,
rates and parts (:mod:`.lqg_studies`), and the holds they discretize with
(:mod:`gree_drake.holds`). Import from here or from each.
"""
from ..holds import (zoh, foh)
from .lqg_design import (REPORT_NOISE_DENSITY, LqgWeights, DESIGN_EXTRA_STATES,
                         design_model, design_lqg, design_plants)
from .sampled_loop import (LOOP_INPUTS, SampledLoop, observer_slope, sampled_loop,
                           input_loop, InputMargins, input_margins, FIGURE_HZ, PEAK_BAND_HZ,
                           peak_response, figures_of_merit, evaluate_margins,
                           vibration_readout_rms)
from .lqg_studies import (TRADEOFF_TORQUE_NOISE, TRADEOFF_RHO, tradeoff, sample_rate_study,
                          LEVER_ARMS_M, WEIGHT_GRID, best_margins, lever_arm_study,
                          TOLERANCED, robustness, MOUNT_SIDES, mount_side_study)

__all__ = ['zoh', 'foh', 'REPORT_NOISE_DENSITY', 'LqgWeights', 'DESIGN_EXTRA_STATES',
           'design_model', 'design_lqg', 'design_plants', 'LOOP_INPUTS', 'SampledLoop',
           'observer_slope', 'sampled_loop', 'input_loop', 'InputMargins', 'input_margins',
           'FIGURE_HZ', 'PEAK_BAND_HZ', 'peak_response', 'figures_of_merit', 'evaluate_margins',
           'vibration_readout_rms', 'TRADEOFF_TORQUE_NOISE', 'TRADEOFF_RHO', 'tradeoff',
           'sample_rate_study', 'LEVER_ARMS_M', 'WEIGHT_GRID', 'best_margins',
           'lever_arm_study', 'TOLERANCED', 'robustness', 'MOUNT_SIDES',
           'mount_side_study']
