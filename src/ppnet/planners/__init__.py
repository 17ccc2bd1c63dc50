"""Every planner, classical and learned, behind one contract (:mod:`ppnet.planners.base`).

* :mod:`ppnet.planners.registry`  ``PLANNERS``: every planner by name (re-exported here)
* :mod:`ppnet.planners.astar`     grid A* (and ``astar_cpp``, its search by pyastar2d)
* :mod:`ppnet.planners.optimum`   the reference optimum
* :mod:`ppnet.planners.ompl_planners`  OMPL's RRT*, Informed RRT*, BIT*, ABIT*, AIT*, EIT*, AORRTC
* :mod:`ppnet.planners.ppnet`     PPNet: the learned planner, its path extraction and model cascade
* :mod:`ppnet.planners.mpnet`     MPNet, the learned baseline
"""

from ppnet.planners.registry import (  # noqa: F401
    DEFAULT_PLANNER, OMPL_METHODS, OMPL_OPTIONS, PLANNERS, PPNET_PLANNERS, PlannerSpec, check_options, get_spec,
    make_planner_local,
)
