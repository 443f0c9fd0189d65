"""Studies: each paper's scenarios, metrics and report, and the textbook baseline.

One package per study, two modules each, the dependency running one way:

- ``scenarios.py`` defines the study's configurations and builders and exports
  ``SCENARIOS`` (``{name: Scenario}``);
- ``report.py`` imports them, defines the study's metrics and figures, and exports
  ``GROUP``, its reproduce group.

The catalog (:mod:`forcelab.scenarios`) finds both; a study never imports the catalog, and
reusable parts (controllers, estimators, environments, plants, synthesis) never import a
study.
"""
