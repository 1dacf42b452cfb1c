#!/usr/bin/env bash
# The main job: set up, then reproduce the thesis' results into report/
# (report/index.md with figures and tables, report/metrics.json); an earlier reproduction
# there is replaced whole (a report/ that holds no reproduction is refused and left as it is).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
.venv/bin/deltaquad reproduce --out report --overwrite "$@"
