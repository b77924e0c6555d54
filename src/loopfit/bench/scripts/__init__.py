"""The benchmark protocols' scripts, one module per protocol (``nfq-pole-balancing`` is
:mod:`loopfit.bench.scripts.nfq_pole_balancing`).

Each module has a ``main()`` (its command line: ``loopfit bench run NAME`` calls it, and
``python -m loopfit.bench.scripts.NAME`` runs it) and, where the protocol has a table, a
``render(results)`` that turns its stored results into Markdown (and may have a
``published_comparison(results)``, the rows of its figure beside the published one). Their
recorded settings live in the modules; ``bench/configs/`` in the repository keeps the same
settings with their reasons, and the variants run with ``--config``.
"""
