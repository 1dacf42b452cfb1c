#!/usr/bin/env bash
# The main job: set up, then reproduce the thesis' results into out/
# (for now the Delta workspace and kinematics report).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
.venv/bin/deltaquad workspace --out out/workspace "$@"
