"""The GREE as built over its parts' tolerances: ``python benchmarks/tolerance_sweep.py``.

Runs ``docs/sweep_tolerance.yaml`` (the realistic scenario without vibration,
every Table 1-2 parameter uniform within +/-10 %, 60 samples of 1 s) twice on
a LocalCluster: the controller designed on the nominal parts (``design:
nominal``, what a built GREE has) and on each sample's own parts (``design:
drawn``, a design that knows its parts exactly). Writes
``benchmarks/tolerance_sweep.json``: for each, the counts by status, the
readout error's percentiles, the yield against the spec's threshold, and the
fields with the largest effect. The README's tolerance figures are this
script's.
"""
import argparse
import json
import os
import sys
import tempfile

from gree_drake.files import write_json
from gree_drake.sweeps.engine import run_sweep
from gree_drake.sweeps.spec import load_spec, spec_from_mapping

HERE = os.path.dirname(os.path.abspath(__file__))
SPEC = os.path.join(HERE, "..", "docs", "sweep_tolerance.yaml")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=None)
    ap.add_argument("--out", default=os.path.join(HERE, "tolerance_sweep.json"))
    a = ap.parse_args(argv)
    base = load_spec(SPEC).to_plain()
    if a.samples is not None:
        base["samples"] = a.samples
    out, tmp = {}, tempfile.mkdtemp()
    for design in ("nominal", "drawn"):
        s = run_sweep(spec_from_mapping(dict(base, design=design)), os.path.join(tmp, design))
        sens = s["sensitivity"]
        top = sorted((f for f in sens if sens[f]["effect_mdeg"] is not None),
                     key=lambda f: -abs(sens[f]["effect_mdeg"]))[:4]
        out[design] = {"count_by_status": s["count_by_status"],
                       "readout_error_peak_mdeg": s["percentiles"]["readout_error_peak_mdeg"],
                       "readout_error_rms_mdeg": s["percentiles"]["readout_error_rms_mdeg"],
                       "peak_motor_voltage_V": s["percentiles"]["peak_motor_voltage_V"],
                       "yield": s["yield"],
                       "largest_effects": {f: sens[f] for f in top}}
    write_json(a.out, out)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
