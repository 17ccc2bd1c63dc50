import os

from hypothesis import HealthCheck, settings

# derandomize: every run draws the same examples (a failure reproduces; CI cannot pass by luck).
# HYPOTHESIS_PROFILE=explore draws fresh random examples, more of them, to hunt for new failures.
settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# ONNX exports made by the tests (the planner's default backend) go to a throw-away cache,
# not the user's ~/.cache/ppnet
if "PPNET_CACHE" not in os.environ:
    import tempfile

    os.environ["PPNET_CACHE"] = tempfile.mkdtemp(prefix="ppnet-test-cache-")
