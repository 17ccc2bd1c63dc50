"""What an exported ONNX graph of ppnet takes: the contract between the exporter
(:mod:`ppnet.nn.export`, torch) and the runtime (:mod:`ppnet.nn.runtime`, onnxruntime only)."""

SIDE_STEP = 16  # a dynamic-side graph takes sides that are multiples of this (WaypointGenNet's 1/16 token grid)
MAX_SIDE = 4096  # and at most this
