#!/usr/bin/env bash
# The long fuzzing run: every target of tests/python/test_fuzz.py with
# DQ_FUZZ_EXAMPLES examples (default 100000), one after another, at low priority
# (niceness 5 unless the script already runs at a lower priority: `nice -n 15 bash
# scripts/fuzz_long.sh` keeps 15).
# Writes, per target, its hypothesis statistics (examples run, time) to
# ${OUT:-out/fuzz}/<target>.txt; docs/robustness.md carries the figures.
#   bash scripts/fuzz_long.sh                 # all targets, 1e5 examples each
#   DQ_FUZZ_EXAMPLES=20000 bash scripts/fuzz_long.sh test_fuzz_fk
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
OUT=${OUT:-out/fuzz}
mkdir -p "$OUT"
export DQ_FUZZ_EXAMPLES=${DQ_FUZZ_EXAMPLES:-100000}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(test_fuzz_fk test_fuzz_ik test_fuzz_serial_arm test_fuzz_scenario_loader test_fuzz_base_reaction
           test_fuzz_controller_step test_fuzz_jacobian test_fuzz_planner_step test_fuzz_controller_port)
fi
for t in "${targets[@]}"; do
  echo "fuzz: $t with $DQ_FUZZ_EXAMPLES examples -> $OUT/$t.txt"
  start=$(date +%s)
  status=0
  MPLBACKEND=Agg nice -n $(( $(nice) < 5 ? 5 - $(nice) : 0 )) .venv/bin/python -m pytest -q -p no:cacheprovider "tests/python/test_fuzz.py::$t" \
    --hypothesis-show-statistics > "$OUT/$t.txt" 2>&1 || status=$?
  echo "exit $status, wall $(( $(date +%s) - start )) s" >> "$OUT/$t.txt"
  grep -E "passing examples|exit" "$OUT/$t.txt" | sed "s/^/fuzz: $t: /"
done
