"""The GREE as built (sampled LQG, full model, physical sensor, hybrid bearing,
1 cm off the elevation axis) embedded in the antenna example, 4 s.

``python benchmarks/antenna_sampled.py``: for the servo on the GREE's readout
and on the gimbal encoder, the pointing error and the readout error (rms and
peak after the first second, mdeg) under the example's gravity sag and 2 Hz
flexible mode. The README's figures for the embedded GREE are this script's
(``tests/test_antenna.py`` runs 1.5 s of the first).
"""
import sys

from gree_drake.analysis.lqg_design import design_lqg
from gree_drake.design_report import lqg_params
from gree_drake.examples.antenna_loop import example_pointing_run


def main() -> int:
    p = lqg_params()
    design = design_lqg(p)
    for feedback in ("gree", "gimbal"):
        r = example_pointing_run(feedback, gree_params=p, gree_controller=design)
        print(f"servo on {feedback}: " + ", ".join(f"{k} {v:.3g}" for k, v in r.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
