"""A sweep's description: the base scenario, its overrides, and what varies.

YAML (``python -m gree_drake.sweep SPEC.yaml``)::

    scenario: paper            # the base (a built-in scenario)
    samples: 200
    seed: 11
    threshold_mdeg: 1.0        # the yield's threshold on `metric` (default 1)
    metric: readout_error_peak_mdeg
    settings: {duration: 3.0}  # any other key: an override of the scenario
    vary:
      params.mass.I1: {relative_normal: 0.05}      # N(1, 0.05) x the base value
      params.friction.Tc: {relative_uniform: 0.2}  # U(0.8, 1.2) x the base value
      vibration.synthetic.seed: {integers: [0, 1000]}   # lo <= n < hi
      controller.f_hz: {grid: [[0.01, 300, 300], [0.01, 500, 500]]}

Also ``normal: [mean, std]``, ``uniform: [lo, hi]``, ``choice: [...]``.

``design: nominal`` (the default): the controller is designed on the base
scenario's parameters with the sample's grid entries, not its random draws
(``choice`` included): the parts vary within their tolerances, the design
made from their nominal values does not, while a grid over ``params.*`` is a
set of design alternatives, each designed for. ``design: drawn``: designed on
each sample's own parameters (the design knows the parts exactly: optimistic
for a tolerance study).
Grid fields form a Cartesian product; sample ``i`` takes its combination
``i mod (number of combinations)``, in the order the fields are listed.
Random draws for sample ``i`` come from ``numpy.random.default_rng([seed,
i])``, field by field in sorted order: a sample is the same drawn alone
(``--only I``) or in any sweep, on any number of workers.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from ..config import load_yaml_mapping, to_plain, yaml_number
from ..config import from_mapping
from ..params import GreeParams
from ..validation import POSITIVE, check_value
from ..simulation.scenarios import SCENARIOS, Scenario, merge_mappings, scenario

DISTRIBUTIONS = ("relative_normal", "relative_uniform", "normal", "uniform", "integers",
                 "choice", "grid")
#: The most samples one sweep runs (and so the most grid entries).
MAX_SAMPLES = 100_000

#: Keys of a spec that are not scenario overrides.
SPEC_KEYS = ("scenario", "samples", "seed", "vary", "threshold_mdeg", "metric", "design")
#: What the controller is designed on (the module docstring).
DESIGNS = ("nominal", "drawn")
#: Row columns a yield can be taken on (mdeg).
METRICS = ("peak_error_mdeg", "rms_error_mdeg", "readout_error_peak_mdeg",
           "readout_error_rms_mdeg")


@dataclass
class SweepSpec:
    """A checked sweep (see the module docstring); ``overrides`` the scenario
    keys on top of ``scenario``, ``vary`` ``{dotted field: {kind: args}}``.

    Attributes
    ----------
    scenario : str
        The base scenario's name.
    samples : int
        How many.
    seed : int
        The sweep's seed (each sample's draw depends on it and its index alone).
    vary : dict
        ``{dotted field: {distribution or grid: args}}``.
    overrides : dict
        Scenario keys on top of ``scenario``.
    threshold_mdeg : float
        The yield's threshold, mdeg.
    metric : str
        The summary column the yield scores.
    design : {'nominal', 'drawn'}
        The controller designed on the nominal parts or on each sample's own.
    """

    scenario: str = "paper"
    samples: int = 1
    seed: int = 0
    vary: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)
    threshold_mdeg: float = 1.0
    metric: str = "readout_error_peak_mdeg"
    design: str = "nominal"
    _base: dict = field(default=None, init=False, repr=False, compare=False)

    def to_plain(self) -> dict:
        """The spec as YAML-ready data (what the workers receive)."""
        return {"scenario": self.scenario, "samples": self.samples, "seed": self.seed,
                "threshold_mdeg": self.threshold_mdeg, "metric": self.metric,
                "design": self.design, "vary": copy.deepcopy(self.vary), **copy.deepcopy(self.overrides)}

    def base(self) -> dict:
        """The base scenario with the overrides, as plain data (a fresh copy)."""
        if self._base is None:
            self._base = merge_mappings(to_plain(scenario(self.scenario)), self.overrides)
        return _copy_plain(self._base)

    def grid_size(self) -> int:
        return math.prod(len(v["grid"]) for v in self.vary.values() if "grid" in v)

    def draw(self, index: int) -> dict:
        """``{field: value}`` of sample ``index`` (reproducible alone)."""
        if not 0 <= index < self.samples:
            raise ValueError(f"index: must be in 0..{self.samples - 1} (got {index})")
        self.base()                       # built once; read, not changed, here
        base = self._base
        grids = [(k, v["grid"]) for k, v in self.vary.items() if "grid" in v]
        out = {}
        k = index % self.grid_size()          # itertools.product's order: last field fastest
        for key, g in reversed(grids):
            k, r = divmod(k, len(g))
            out[key] = copy.deepcopy(g[r])
        rng = np.random.default_rng([self.seed, index])
        for key in sorted(k for k, v in self.vary.items() if "grid" not in v):
            out[key] = _draw(self.vary[key], _get(base, key), rng)
        return out

    def scenario_data(self, index: int) -> dict:
        """Sample ``index``'s scenario as plain data (its drawn values set)."""
        data = self.base()
        for key, value in self.draw(index).items():
            _set(data, key, value)
        return data

    def design_params(self, index: int) -> GreeParams | None:
        """The parameters sample ``index``'s controller is designed on: None
        (its own) with ``design: drawn``; else the base's with the sample's
        grid entries (the module docstring)."""
        if self.design == "drawn":
            return None
        data = self.base()
        for key, value in self.draw(index).items():
            if "grid" in self.vary[key]:
                _set(data, key, value)
        return from_mapping(Scenario, data, "").params

    def scenario_for(self, index: int) -> Scenario:
        """Sample ``index``'s scenario, validated (``ValueError`` naming the field)."""
        s = from_mapping(Scenario, self.scenario_data(index), "")
        s.validate()
        return s

    def check_draws(self, indices=None) -> None:
        """Every sample in ``indices`` (default all) draws a valid scenario,
        checked before anything runs (no Drake: ``benchmarks/sweep.py`` times it). A draw
        the scenario refuses (a negative inertia from ``normal``, a grid
        combination) is bad input, not a failed sample: ``ValueError``
        naming the varied field, the sample and the value."""
        for i in range(self.samples) if indices is None else indices:
            try:
                self.scenario_for(i)
            except ValueError as e:
                drawn = self.draw(i)
                culprit = str(e).split(":", 1)[0]
                key = next((k for k in drawn if k == culprit or culprit.startswith(k + ".")),
                           None)
                what = (f"vary.{key}: sample {i} draws {drawn[key]!r}" if key else
                        f"vary: sample {i} draws {drawn}")
                raise ValueError(f"{what}, which the scenario refuses ({e}); narrow the "
                                 "distribution or bound the field") from None


def _copy_plain(data):
    """A copy of plain data (dicts and lists of numbers and strings), as
    ``copy.deepcopy`` makes it, in a fifth of its time."""
    if isinstance(data, dict):
        return {k: _copy_plain(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy_plain(v) for v in data]
    return data


def _draw(dist: dict, base, rng):
    (kind, arg), = dist.items()
    if kind == "relative_normal":
        return float(base) * float(rng.normal(1.0, arg))
    if kind == "relative_uniform":
        return float(base) * float(rng.uniform(1.0 - arg, 1.0 + arg))
    if kind == "normal":
        return float(rng.normal(arg[0], arg[1]))
    if kind == "uniform":
        return float(rng.uniform(arg[0], arg[1]))
    if kind == "integers":
        return int(rng.integers(int(arg[0]), int(arg[1])))
    return copy.deepcopy(arg[int(rng.integers(0, len(arg)))])        # choice


def _get(data: dict, dotted: str):
    node = data
    for part in dotted.split("."):
        node = node[part]
    return node


def _set(data: dict, dotted: str, value) -> None:
    *head, last = dotted.split(".")
    node = data
    for part in head:
        node = node[part]
    node[last] = value


def _leaves(data, prefix=""):
    for k, v in data.items():
        if isinstance(v, dict) and v:
            yield from _leaves(v, prefix + k + ".")
        else:
            yield prefix + k


# ------------------------------------------------------------------ checks
def load_spec(path: str) -> SweepSpec:
    """The spec in the YAML file ``path``, checked.

    Parameters
    ----------
    path : str
        A spec YAML file.
    """
    from ..files import read_text
    return spec_from_mapping(load_yaml_mapping(read_text(path, "spec"), path))


def spec_from_mapping(data: dict) -> SweepSpec:
    """A :class:`SweepSpec` from plain data, every rule checked before
    anything runs: ``ValueError("<field>: ...")`` otherwise.

    Parameters
    ----------
    data : dict
        A spec as plain data (a parsed YAML).

    Returns
    -------
    SweepSpec
        Checked.
    """
    if not isinstance(data, dict):
        raise ValueError("spec: must be a mapping")
    name = data.get("scenario", "paper")
    if not isinstance(name, str) or name not in SCENARIOS:
        raise ValueError(f"scenario: unknown {name!r} (one of {', '.join(SCENARIOS)})")
    samples, seed = data.get("samples", 1), data.get("seed", 0)
    for key, value, low in (("samples", samples, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{key}: must be a whole number >= {low} (got {value!r})")
    if samples > MAX_SAMPLES:
        raise ValueError(f"samples: {samples} is over the {MAX_SAMPLES} one sweep runs "
                         "(split it into sweeps of fewer samples)")
    threshold = check_value("threshold_mdeg", data.get("threshold_mdeg", 1.0), POSITIVE)
    metric = data.get("metric", "readout_error_peak_mdeg")
    if metric not in METRICS:
        raise ValueError(f"metric: unknown {metric!r} (one of {', '.join(METRICS)})")
    design = data.get("design", "nominal")
    if design not in DESIGNS:
        raise ValueError(f"design: unknown {design!r} (one of {', '.join(DESIGNS)})")
    vary = data.get("vary", {}) or {}
    if not isinstance(vary, dict):
        raise ValueError("vary: must be a mapping of dotted fields to distributions")
    vary = {k: _numbers_read(v) for k, v in vary.items()}
    spec = SweepSpec(scenario=name, samples=samples, seed=seed, vary=copy.deepcopy(vary),
                     overrides={k: v for k, v in data.items() if k not in SPEC_KEYS},
                     threshold_mdeg=float(threshold), metric=metric, design=design)
    for key, dist in vary.items():
        grid = dist.get("grid", dist.get("choice")) if isinstance(dist, dict) else None
        if isinstance(grid, list) and len(grid) > MAX_SAMPLES:
            raise ValueError(f"vary.{key}: {len(grid)} entries, over the {MAX_SAMPLES} "
                             "samples one sweep runs")
    base = spec.base()
    from_mapping(Scenario, base, "").validate()
    for key, dist in vary.items():
        _check_field(key, base)
        _check_distribution(key, dist, _get(base, key))
    _check_grid(spec)
    g = spec.grid_size()
    if samples < g:
        raise ValueError(f"samples: {samples} is fewer than the {g} combinations of the "
                         f"grids ({', '.join(k for k, v in vary.items() if 'grid' in v)}): "
                         f"{g - samples} would never run; give samples >= {g} (a multiple "
                         f"of {g} runs each combination equally often)")
    return spec


def _check_field(key, base) -> None:
    leaves = list(_leaves(base))
    if not isinstance(key, str) or key not in leaves:
        head = key.split(".")[0] if isinstance(key, str) else ""
        near = [k for k in leaves if k.split(".")[0] == head] or \
            sorted({k.split(".")[0] for k in leaves})
        raise ValueError(f"vary.{key}: unknown field (allowed: {', '.join(near)})")


def _numbers_read(dist):
    """A numeric distribution's arguments read as a config's are: YAML 1.1
    reads ``1e-2`` (no dot) as text, which :func:`~gree_drake.config.
    yaml_number` takes as the number (grid and choice entries are values,
    read by the scenario's own loader)."""
    if not isinstance(dist, dict) or len(dist) != 1:
        return dist
    (kind, arg), = dist.items()
    if kind in ("grid", "choice"):
        return dist
    if isinstance(arg, list):
        return {kind: [yaml_number(a) for a in arg]}
    return {kind: yaml_number(arg)}


def _number(x) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)


def _check_distribution(key, dist, base) -> None:
    where = f"vary.{key}"
    if not isinstance(dist, dict) or len(dist) != 1:
        raise ValueError(f"{where}: must be one of {{{', '.join(DISTRIBUTIONS)}}}: ...")
    (kind, arg), = dist.items()
    if kind not in DISTRIBUTIONS:
        raise ValueError(f"{where}: unknown distribution {kind!r} "
                         f"(one of {', '.join(DISTRIBUTIONS)})")
    if kind in ("relative_normal", "relative_uniform"):
        if not _number(arg) or arg < 0:
            raise ValueError(f"{where}.{kind}: the spread must be a number >= 0 (got {arg!r})")
        if kind == "relative_uniform" and arg > 1:
            raise ValueError(f"{where}.{kind}: the spread must be <= 1 (got {arg!r})")
        if not _number(base):
            raise ValueError(f"{where}.{kind}: the base value {base!r} is not a number")
    elif kind in ("normal", "uniform", "integers"):
        if not (isinstance(arg, list) and len(arg) == 2 and all(_number(a) for a in arg)):
            raise ValueError(f"{where}.{kind}: must be [a, b], two numbers (got {arg!r})")
        if kind == "normal" and arg[1] < 0:
            raise ValueError(f"{where}.normal: the std must be >= 0 (got {arg[1]!r})")
        if kind in ("uniform", "integers") and not arg[0] < arg[1]:
            raise ValueError(f"{where}.{kind}: needs lo < hi (got {arg!r})")
        if kind == "integers" and not all(float(a).is_integer() and abs(a) < 2 ** 63
                                          for a in arg):
            raise ValueError(f"{where}.integers: lo and hi must be whole numbers within "
                             f"+/-2^63 (got {arg!r})")
    elif not isinstance(arg, list) or not arg:
        raise ValueError(f"{where}.{kind}: must be a non-empty list (got {arg!r})")


def _check_grid(spec: SweepSpec) -> None:
    """Every grid and choice entry builds a valid scenario, checked alone on
    the base (named ``vary.<field>.grid[k]``)."""
    for key, dist in spec.vary.items():
        (kind, arg), = dist.items()
        if kind not in ("grid", "choice"):
            continue
        for k, value in enumerate(arg):
            data = spec.base()
            _set(data, key, copy.deepcopy(value))
            try:
                from_mapping(Scenario, data, "").validate()
            except ValueError as e:
                raise ValueError(f"vary.{key}.{kind}[{k}]: {e}") from None
