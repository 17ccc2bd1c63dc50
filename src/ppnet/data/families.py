"""The obstacle families of generated problems (``EdageConfig.obstacles``, ``ppnet generate
--obstacles``); :mod:`ppnet.data.registry` names the generator of each."""

OBSTACLES = ("circles", "mixed", "maps", "cspace")
