import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# ONNX exports made by the tests (the planner's default backend) go to a throw-away cache,
# not the user's ~/.cache/ppnet
if "PPNET_CACHE" not in os.environ:
    import tempfile

    os.environ["PPNET_CACHE"] = tempfile.mkdtemp(prefix="ppnet-test-cache-")
