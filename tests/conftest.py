"""Test-suite settings.

Hypothesis runs derandomized by default, so a CI run is reproducible and a red
run can be re-run to the same example. To search fresh examples locally::

    pytest --hypothesis-profile=explore tests/test_loader_properties.py
"""
from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("default")
