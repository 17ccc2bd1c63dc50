"""The benchmark layer, above the planners: see every planner only through the planner
contract (``plan(problem) -> PlanResult``).

* :mod:`ppnet.bench.run`: running planners over problems (in this process or in isolated
  worker processes, the ompl 1.7.0 interpreter, time limits) into typed rows (``BenchRow``);
* :mod:`ppnet.bench.stats`: ratios to the optimum, quantiles, the per-planner summary;
* :mod:`ppnet.bench.report`: the benchmark's files (rows, summary.json, summary.md, figure)
  and single-result figures;
* :mod:`ppnet.bench.scaling`: the scaling benchmark's table, crossings, markdown and figure
  (time and success vs map side);
* :mod:`ppnet.bench.evaluate`: a model's held-out figures with every decoder (``ppnet model-eval``);
* :mod:`ppnet.bench.experiments`: the paper's report and the network studies.

This file imports nothing: worker processes (``python -m ppnet.bench.run``) start light.
"""
