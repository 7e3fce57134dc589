"""Reproduction of the paper's studies (and the ones it could not do); not part of the library.

``reproduce_paper.py`` is the entry script (``python scripts/paper/reproduce_paper.py``,
writes ``docs/results.md`` and its figures). The modules, in the order data flows:

- :mod:`.cases`: the traverse cases, mass ratios, spacings, layouts and run sizes
  (also the nine 6-bar traverses that ``tests/`` and ``scripts/benchmark.py`` use);
- :mod:`.metrics`: table values of a planned traverse and of the cost study;
- :mod:`.studies`: the study runners (plan every case, keep failures);
- :mod:`.figures`, :mod:`.tables`, :mod:`.claims`: figures, markdown tables and the
  paper's claims checked against the measured numbers;
- :mod:`.report`: ``results.md``.

The modules import each other relatively and the library absolutely, so the package
imports as ``scripts.paper`` (repository root on ``sys.path``) or as ``paper`` (from a
script in ``scripts/``).
"""
