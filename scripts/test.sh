#!/usr/bin/env bash
# The whole test suite: set up, build and run the C++ core tests for both
# precisions (double: host, float: microcontroller) through ctest, then pytest.
# Each stage prints the time since the start.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
T0=$SECONDS
bash scripts/setup.sh
echo "test [$((SECONDS - T0)) s]: building the C++ tests (double and float; the first build takes a few minutes)"
cmake -S . -B build/cpp -G Ninja -DDQ_BUILD_TESTS=ON -DDQ_BUILD_PYTHON=OFF \
  -DPython_EXECUTABLE="$PWD/.venv/bin/python" >/dev/null
cmake --build build/cpp -j2
echo "test [$((SECONDS - T0)) s]: C++ tests"
ctest --test-dir build/cpp --output-on-failure -j2
echo "test [$((SECONDS - T0)) s]: Python tests"
.venv/bin/python -m pytest -q -p no:cacheprovider tests
echo "test [$((SECONDS - T0)) s]: done"
