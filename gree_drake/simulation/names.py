"""The names the commands offer before anything heavy is imported: the
built-in scenarios, the units of a vibration record and how a short record is
played past its ends. Their homes (:mod:`.scenarios`, :mod:`.vibration`) use
these; ``--help`` reads them without loading Drake."""
from ..units import STANDARD_GRAVITY

#: The built-in scenarios (:data:`gree_drake.simulation.scenarios.SCENARIOS`).
SCENARIO_NAMES = ("paper", "physical", "realistic")

#: A vibration record's units of acceleration, and their size in m/s^2.
UNITS = {"m/s^2": 1.0, "g": STANDARD_GRAVITY}

#: How a record shorter than the run is played past its ends: ``refuse`` (an
#: error before the run), ``zero`` (no vibration outside the record: a step if
#: it does not start and end at zero) or ``hold`` (its first and last samples).
EXTEND_MODES = ("refuse", "zero", "hold")
