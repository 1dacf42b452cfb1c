"""Controller factories for the campaign tests (``controller.entry = "campaign_helpers:..."``)."""

import os


def die(context):
    """Kill the process that flies the run (a worker dying under a run)."""
    os._exit(3)
