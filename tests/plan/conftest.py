"""Planner tests: non-interactive plots."""

import matplotlib

matplotlib.use("Agg")
