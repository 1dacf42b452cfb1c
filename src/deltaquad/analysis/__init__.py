"""Analysis: workspace maps, metrics, figures and reports."""
