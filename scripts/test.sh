#!/usr/bin/env bash
# The whole test suite: set up, build and run the C++ core tests for both
# precisions (double: host, float: microcontroller) through ctest, then pytest.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
cmake -S . -B build/cpp -G Ninja -DDQ_BUILD_TESTS=ON -DDQ_BUILD_PYTHON=OFF \
  -DPython_EXECUTABLE="$PWD/.venv/bin/python" >/dev/null
cmake --build build/cpp -j2
ctest --test-dir build/cpp --output-on-failure -j2
MPLBACKEND=Agg .venv/bin/python -m pytest -q -p no:cacheprovider tests
