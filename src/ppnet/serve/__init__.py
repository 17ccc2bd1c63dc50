"""``ppnet serve``: a planner playground in the browser (the optional extra ``ppnet[serve]``).

One home for the integration:

* :mod:`ppnet.serve.pool`: planner worker processes, kept warm, one run at a time each, with a
  time limit per run (a run past it is killed with its worker, which is replaced);
* :mod:`ppnet.serve.handlers`: the request handlers as plain functions (worlds, uploads, plans,
  loading a saved case), testable without a server; bad input is a ``ValueError`` with one line;
* :mod:`ppnet.serve.app`: the FastAPI app serving ``static/`` (one page, no build step, nothing
  fetched from elsewhere) and the JSON API over the handlers.
"""
