"""Thesis 6.2 (fig. 6.11-6.15): the planar quad + 2-link arm missions of the planner
(:mod:`.experiment` runs them, :mod:`.figures` draws them)."""
