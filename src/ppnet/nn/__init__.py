"""PPNet networks: SpaceSegNet (stage 1), WaypointGenNet (stage 2), the MPNet baseline, their
runtimes, checkpoints, shipped weights and training. The planners that use them live in
:mod:`ppnet.planners` (nothing here imports from there: what training needs of a planner, it is
passed).

Import the submodules directly (``from ppnet.nn.segnet import SpaceSegNet``); this package
imports nothing on its own so that ``import ppnet`` stays free of torch.
"""
