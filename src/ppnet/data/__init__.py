"""Problems and training data (the layer above geometry, below the planners).

* :mod:`ppnet.data.sample`   the sample type, ``labelled_sample`` and the one writer of a sample's files
* :mod:`ppnet.data.edage`    EDaGe-PP, the paper's generator, and ``EdageConfig`` (settings of every generator)
* :mod:`ppnet.data.mapmakers`   map makers (mazes, bug traps, rooms, forests, ...), the grid-A* label, ``draw_ends``
* :mod:`ppnet.data.mapsuites`   the held-out map suite and the scaling benchmark's maps
* :mod:`ppnet.data.maptraining` map-kind and clearance-view (cspace) training samples
* :mod:`ppnet.data.planned`  planner-labelled datasets (the paper's Table III): ``PlannerJob``
* :mod:`ppnet.data.registry` ``GENERATORS``: every generator by name; ``generate_sample`` of a config
* :mod:`ppnet.data.dataset`  dataset folders: resumable, sharded generation, manifest, merge, verify, reading

Imports nothing on its own: import the module you need.
"""
