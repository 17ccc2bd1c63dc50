"""PPNet, the learned planner (the paper's two stages, then a checked path extraction).

* :mod:`ppnet.planners.ppnet.planner`  ``PPNetPlanner`` (one model), ``AutoPPNetPlanner`` (the
  shipped models chosen per problem), the fallback to grid A*
* :mod:`ppnet.planners.ppnet.extract`  from the predicted path space and waypoint map to a checked path
* :mod:`ppnet.planners.ppnet.cascade`  which shipped model plans which problem

The networks themselves, their runtimes and their training live in :mod:`ppnet.nn`.
"""
