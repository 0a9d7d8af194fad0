"""The Hypothesis settings of the adversarial tests: few examples by default, more under CI.

``FUZZ`` is derandomized and keeps no example database (the same examples on every run, nothing
written into the working folder); CI (``CI=true``) draws four times as many."""
import os

from hypothesis import HealthCheck, settings

#: examples per fuzz test: the default run, and the CI run
EXAMPLES = 100 if os.environ.get("CI") else 25

FUZZ = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
