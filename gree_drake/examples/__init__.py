"""Examples that embed the GREE in a larger diagram."""
