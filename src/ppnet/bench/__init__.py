"""The benchmark layer, above the planners: see every planner only through the planner
contract (``plan(problem) -> PlanResult``).

Running planners over problems, one module per concern:

* :mod:`ppnet.bench.run`: the driver, :func:`~ppnet.bench.run.run_planner` (one planner over a
  run's problems into rows);
* :mod:`ppnet.bench.settings`: :class:`~ppnet.bench.settings.RunConfig` (time limits, workers,
  options, variants) and the ``--option`` / ``--variant`` parsers;
* :mod:`ppnet.bench.rows`: the typed row (``BenchRow``) and results ``.jsonl`` files;
* :mod:`ppnet.bench.problems`: a benchmark's problems (``.jsonl``, ``.scen``, targets);
* :mod:`ppnet.bench.polish`: the bench's own post-processing (``polish=true``);
* :mod:`ppnet.bench.inprocess`: planning in this process (warm-up, one chunk);
* :mod:`ppnet.bench.interpreters`: this interpreter or the ompl 1.7.0 venv's, and which
  OMPL planners each binds;
* :mod:`ppnet.bench.workers`: isolated worker processes (a crash or a hang is a failure row);
* :mod:`ppnet.bench.remote`: chunks on a Ray executor (:mod:`ppnet.distributed`);
* :mod:`ppnet.bench.labels`: the planner ``solve`` that planner-labelled datasets take.

Reading the results:

* :mod:`ppnet.bench.stats`: ratios to the optimum, quantiles, the per-planner summary;
* :mod:`ppnet.bench.report`: the benchmark's files (rows, summary.json, summary.md, figure)
  and single-result figures;
* :mod:`ppnet.bench.scaling`: the scaling benchmark's table, crossings, markdown and figure
  (time and success vs map side);
* :mod:`ppnet.bench.evaluate`: a model's held-out figures with every decoder (``ppnet model-eval``);
* :mod:`ppnet.bench.experiments`: the paper's report and the network studies.

This file imports nothing: worker processes (``python -m ppnet.bench.workers``) start light.
"""
