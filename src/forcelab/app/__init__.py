"""The application layer: what runs catalog entries by name and judges or times them.

``faults.py`` (the fault matrix, ``forcelab faults``), ``bench.py`` (``forcelab bench``) and
``estimation.py`` (the force-estimation benchmark, ``forcelab compare --estimators``) and
``compare.py`` (``forcelab compare NAME ...``: catalog names as rows of the comparison) sit
above the catalog (:mod:`forcelab.scenarios`), which sits above the studies, the comparison
registry and the generic report; nothing below imports this package
(``docs/architecture.md``, ``tests/test_architecture.py``).
"""
