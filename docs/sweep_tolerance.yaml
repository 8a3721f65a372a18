# The GREE as built (the realistic scenario's sampled LQG, hybrid bearing, physical
# sensor), its 16 Table 1-2 parameters each uniform within +/-10 % of nominal (as
# analysis.lqg_studies.robustness draws them), the vibration off so that what varies is
# the parts. The controller is designed once on the nominal parts (design: nominal);
# `python benchmarks/tolerance_sweep.py` runs it both ways, nominal and drawn.
scenario: realistic
samples: 60
seed: 7
threshold_mdeg: 0.5
metric: readout_error_peak_mdeg
design: nominal
settings: {duration: 1.0}
vibration: {kind: none}
vary:
  params.mass.I1: {relative_uniform: 0.1}
  params.mass.I2: {relative_uniform: 0.1}
  params.mass.m1: {relative_uniform: 0.1}
  params.mass.m2: {relative_uniform: 0.1}
  params.mass.l1: {relative_uniform: 0.1}
  params.mass.l2: {relative_uniform: 0.1}
  params.mass.k1: {relative_uniform: 0.1}
  params.mass.l0: {relative_uniform: 0.1}
  params.motor.k_tau: {relative_uniform: 0.1}
  params.motor.L: {relative_uniform: 0.1}
  params.motor.R: {relative_uniform: 0.1}
  params.motor.k_v: {relative_uniform: 0.1}
  params.accelerometer.SF: {relative_uniform: 0.1}
  params.accelerometer.f_break_hz: {relative_uniform: 0.1}
  params.friction.Tc: {relative_uniform: 0.1}
  params.friction.tau_c: {relative_uniform: 0.1}
