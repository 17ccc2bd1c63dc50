"""The paper's published figures, quoted (never measured here), for the report's "paper"
columns. Source: the LaTeX of "A Two-Stage Neural Network for End-to-end Path Planning"
(Tables I–V, the captions of Fig. 1, 5 and 6, and the text). Times in seconds unless named
otherwise. ``tests/test_paper_figures.py`` checks every number here against that LaTeX.
"""

from __future__ import annotations

# Table I: encoders with PUP-512 (params M, GFLOPs, IoU %)
TABLE1 = {
    "ViT": (98.2, 57.23, 54.72),
    "Swin": (102.1, 55.21, 53.67),
    "NAT": (104.1, 53.47, 61.89),
    "DiNAT": (104.1, 57.62, 0.0),
}

# Table II: decoders on NAT (params M, GFLOPs, IoU %)
TABLE2 = {
    "PUP-512": (104.1, 53.47, 61.89),
    "UPerHead-512": (123.2, 54.16, 64.15),
    "UPerHead-256": (100.1, 24.00, 63.91),
    "UPerHead-128": (93.4, 16.38, 63.41),
    "UPerHead-64": (91.2, 14.44, 63.53),
}

# Table III: generation time "solutions (+ formatting)" as printed, the text's ratios to
# EDaGe-PP (solutions, whole generation), PPNet trained on each dataset: cost mean, std, success %
TABLE3 = {
    "RRT*": ("25.6 min (+14.2 h)", 27, 33, 37.3, 9.44, 40.80),
    "IRRT*": ("10.1 min (+14.1 h)", 10, 33, 37.8, 8.20, 48.84),
    "BIT*": ("5.96 min (+16.3 h)", 6, 38, 37.8, 8.19, 45.21),
    "ABIT*": ("5.86 min (+16.0 h)", 6, 38, 37.9, 8.04, 40.92),
    "EDaGe-PP": ("0.963 min (+0.425 h)", 1, 1, 39.0, 7.39, 94.47),
}

# Table IV: time mean, std (s), cost mean, std, success %
TABLE4 = {
    "MPNetPath-RRT*": (0.110, 0.123, 43.8, 10.8, 29.75),
    "MPNetPath-IRRT*": (0.137, 0.131, 52.7, 16.1, 53.68),
    "MPNetPath-BIT*": (0.131, 0.141, 48.3, 13.7, 40.90),
    "MPNetPath-ABIT*": (0.126, 0.139, 47.3, 13.4, 40.35),
    "MPNetPath-EDaGe-PP": (0.115, 0.156, 42.8, 10.7, 24.48),
    "PPNet": (0.015, None, 39.3, 7.30, 94.68),
}

# Table V: time (mean, std) to reach +0 / +2 / +5 % of PPNet's cost
TABLE5 = {
    "RRT*": ((0.219, 0.278), (0.159, 0.226), (0.119, 0.181)),
    "IRRT*": ((0.116, 0.152), (0.099, 0.141), (0.082, 0.116)),
    "BIT*": ((0.118, 1.088), (0.046, 0.113), (0.031, 0.035)),
    "ABIT*": ((0.116, 1.042), (0.045, 0.063), (0.031, 0.060)),
}
PPNET_TIME_S = 0.015  # Table V's PPNet cell (the text says "within a specific planning time, which is 15.3ms")
PPNET_TEXT_TIME_S = 0.0153  # that sentence of Section V

# Fig. 1: PPNet t = 0.015 s, cost 31.49; RRT* at 15 / 30 / 60 s: costs 30.69 / 30.41 / 30.48
FIG1 = {"PPNet": (0.015, 31.49), "RRT* 15 s": (15.002, 30.69), "RRT* 30 s": (30.001, 30.41),
        "RRT* 60 s": (60.004, 30.48)}

# Fig. 5 (a random world, PPNet's cost c = 31.49) and Fig. 6 (a u-turn world, c = 50.03): time for
# each planner to an equivalent solution to PPNet's (s), from the captions
FIG5 = {"PPNet": 0.015, "RRT*": 2.452, "IRRT*": 0.580, "BIT*": 60.001, "ABIT*": 9.564}
FIG5_COST = 31.49
FIG6 = {"PPNet": 0.015, "RRT*": 0.539, "IRRT*": 0.503, "BIT*": 0.220, "ABIT*": 0.104}
FIG6_COST = 50.03

# names used here for the paper's planners
PLANNER_NAMES = {"rrtstar": "RRT*", "informed_rrtstar": "IRRT*", "bitstar": "BIT*", "abitstar": "ABIT*",
                 "edage": "EDaGe-PP"}
