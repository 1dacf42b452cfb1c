#!/usr/bin/env bash
# The main job: set up, then reproduce the thesis' results into out/
# (out/index.md with figures and tables, out/metrics.json).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
.venv/bin/deltaquad reproduce --out out "$@"
