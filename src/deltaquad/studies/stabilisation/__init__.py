"""Thesis 6.1 (fig. 6.2-6.10): the stabilisation experiments in the full simulator.

:mod:`.runs` defines and flies the runs, :mod:`.metrics` computes their numbers from the
logs, :mod:`.figures` draws them, :mod:`.serial_vs_parallel` compares the Delta with a
serial arm, :mod:`.report` writes the section of the reproduction report.
"""
