"""Suite-wide settings: hypothesis profiles (quick by default, ``--hypothesis-profile=long``) and
the HIL fixtures of :mod:`hil.testing`."""

from hypothesis import HealthCheck, settings

pytest_plugins = ["hil.testing"]

settings.register_profile("quick", max_examples=60, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=5000, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("quick")
