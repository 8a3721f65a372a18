"""The sampled LQG's acquisition over 2 s: estimator started from the reading or at zero, with and without anti-windup.

``python benchmarks/acquisition.py``: the rotor starts off level (1 deg, and
10 deg from the reading) under the hybrid bearing and the 48 V drive, at rest
with its sensor settled (as ``tests/test_lqg.py``, which runs 1.2 s); prints,
for each case, the overshoot, the largest |theta1| after 1 s, theta1 at the
end, the peak drive and the share of the time the drive sat at its limit.
The README's figures for the acquisition are this script's.
"""
import math
import sys

import numpy as np

from gree_drake.analysis.lqg_design import design_lqg
from gree_drake.design_report import lqg_params
from gree_drake.simulation.acquisition import acquisition

CASES = [("reading", True, 1.0), ("reading", False, 1.0), ("zero", True, 1.0),
         ("zero", False, 1.0), ("reading", True, 10.0), ("reading", False, 10.0)]


def run(start: str, anti_windup: bool, offset_deg: float, duration: float = 2.0):
    p = lqg_params()
    t, th, v = acquisition(p, design_lqg(p), anti_windup=anti_windup, duration=duration,
                           start=start, offset_deg=offset_deg)
    return {"overshoot_deg": math.degrees(-np.min(th)),
            "max_abs_theta1_after_1s_mdeg": 1e3 * math.degrees(np.max(np.abs(th[t >= 1.0]))),
            "theta1_end_mdeg": 1e3 * math.degrees(th[-1]),
            "peak_drive_V": float(np.max(np.abs(v))),
            "saturated_share": float(np.mean(np.abs(v) >= 0.999 * p.motor.voltage_limit))}


def main() -> int:
    for start, aw, off in CASES:
        r = run(start, aw, off)
        print(f"{off:g} deg, start={start}, anti_windup={aw}: "
              + ", ".join(f"{k} {v:.3g}" for k, v in r.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
