"""PPNet networks: SpaceSegNet (stage 1), WaypointGenNet (stage 2), extraction, training, planner.

Import the submodules directly (``from ppnet.nn.segnet import SpaceSegNet``); this package
imports nothing on its own so that ``import ppnet`` stays free of torch.
"""
