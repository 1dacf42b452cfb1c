#!/usr/bin/env bash
# The main job: set up, then reproduce the thesis' results into out/
# (out/index.md with figures and tables, out/metrics.json); an earlier reproduction in out/
# is replaced (a directory out/ holding anything else is refused and left as it is).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
.venv/bin/deltaquad reproduce --out out --overwrite "$@"
