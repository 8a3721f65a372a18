# The sweep of docs/sweeps.md: `python -m gree_drake.sweep docs/sweep_example.yaml --out sweep_out`
scenario: paper
samples: 40
seed: 11
threshold_mdeg: 1.0
settings: {duration: 1.0}
vary:
  params.mass.I1: {relative_normal: 0.05}
  params.friction.Tc: {relative_uniform: 0.2}
  vibration.synthetic.seed: {integers: [0, 1000]}
  controller.f_hz: {grid: [[0.01, 300, 300], [0.01, 500, 500]]}
