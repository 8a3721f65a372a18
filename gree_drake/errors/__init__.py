"""The GREE's errors: accelerometer noise, bias drift, mounting calibration, the budget."""
