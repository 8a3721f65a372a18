"""The sampled LQG's 1 deg acquisition over 2 s, with and without anti-windup.

``python benchmarks/acquisition.py``: the rotor starts 1 deg off level under the
hybrid bearing and the 48 V drive (as ``tests/test_lqg.py``, which runs 0.5 s);
prints, for each realization, the largest |theta1| after 1 s, theta1 at the end
and the share of the time the drive sat at its limit. The README's figures for
the acquisition are this script's.
"""
import math
import sys

import numpy as np

from gree_drake.analysis.sampled import design_lqg
from gree_drake.design_report import lqg_params
from gree_drake.simulation.acquisition import acquisition


def run(anti_windup: bool, duration: float = 2.0):
    p = lqg_params()
    t, th, v = acquisition(p, design_lqg(p), anti_windup=anti_windup, duration=duration)
    return {"max_abs_theta1_after_1s_deg": math.degrees(np.max(np.abs(th[t >= 1.0]))),
            "theta1_end_deg": math.degrees(th[-1]),
            "saturated_share": float(np.mean(np.abs(v) >= 0.999 * p.motor.voltage_limit))}


def main() -> int:
    for aw in (True, False):
        r = run(aw)
        print(f"anti_windup={aw}: " + ", ".join(f"{k} {v:.3g}" for k, v in r.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
