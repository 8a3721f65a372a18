"""The error budget: accelerometer noise, its path to the reading, bias drift, mounting calibration, the budget."""
