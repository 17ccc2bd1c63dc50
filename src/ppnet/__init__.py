"""ppnet: PPNet end-to-end 2D path planning with clearance."""

__version__ = "0.1.0"

from ppnet.problem import Problem, ProblemError, read_problems, write_problems  # noqa: E402,F401
