"""Monte-Carlo and parameter sweeps of scenarios on dask.distributed.

:mod:`.spec` reads and checks a sweep's description and draws its samples
(each reproducible alone); :mod:`.engine` runs them on a cluster, writing
rows as they finish; :mod:`.results` reads the rows back and summarizes them.
"""
from .engine import run_sample, run_sweep
from .results import SweepResults
from .spec import SweepSpec, load_spec, spec_from_mapping

__all__ = ["SweepResults", "SweepSpec", "load_spec", "spec_from_mapping", "run_sample", "run_sweep"]
