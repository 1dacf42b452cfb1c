"""Monte Carlo campaigns on Dask: a TOML spec sweeps and samples scenario fields, every
run is one Parquet row under a hash of its resolved scenario (resumable), and a report
of robustness maps sits beside the table. ``deltaquad campaign SPEC --out DIR``;
docs/campaigns.md."""

from .engine import CampaignResult, run_campaign
from .spec import SHORTHANDS, CampaignSpec, SpecError, load_spec

__all__ = ["CampaignResult", "CampaignSpec", "SHORTHANDS", "SpecError", "load_spec", "run_campaign"]
