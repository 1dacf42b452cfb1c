"""Studies: the experiments built on the library.

Each study uses only the library's public API (:mod:`deltaquad`, :mod:`deltaquad.sim`,
:mod:`deltaquad.control`, :mod:`deltaquad.plan`, :mod:`deltaquad.analysis`); no library
module imports a study (``tests/python/test_imports.py`` checks both, and that no import
cycle exists).

* :mod:`~deltaquad.studies.stabilisation` - thesis 6.1 (fig. 6.2-6.10): the stabilisation
  runs in the full simulator, their metrics, figures and the serial-vs-parallel comparison.
* :mod:`~deltaquad.studies.planar` - thesis 6.2 (fig. 6.11-6.15): the planar quad + 2-link
  arm missions of the redundancy-resolution planner.
* :mod:`~deltaquad.studies.shelf_pick` - the 3-D shelf pick, planned and flown.
* :mod:`~deltaquad.studies.dynamics` - the analytic arm models against MuJoCo on a test stand.
* :mod:`~deltaquad.studies.step_torque` - the step-torque response of the baseline and the L1.
* :mod:`~deltaquad.studies.reproduce` - ``deltaquad reproduce``: the studies in one report.
"""
