#!/usr/bin/env bash
# Set up a machine for deltaquad: system packages (apt, only what is missing),
# a virtual environment in .venv with the pinned Python dependencies, and the
# package itself (C++ core + nanobind extension) installed editable.
# Idempotent: a second run only checks. Used by scripts/test.sh and
# scripts/reproduce.sh; run it alone to get a development environment.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# chromium: the replay page's browser test (driven by Playwright, which downloads no
# browser of its own); libegl1 + libegl-mesa0 + libgl1-mesa-dri: MuJoCo's offscreen
# renderer (MUJOCO_GL=egl, Mesa's llvmpipe without a GPU) for `deltaquad animate`;
# npm: fetches the pinned three.js that the replay page inlines.
APT_PACKAGES=(build-essential cmake ninja-build libgtest-dev libsleef-dev git libegl1 libegl-mesa0 libgl1-mesa-dri)
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
# commands that may come from outside apt (a Node.js install brings its own npm): by name
for cmd in chromium npm; do
  command -v "$cmd" >/dev/null 2>&1 || missing+=("$cmd")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing system packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($PY --version)"
  if ! $PY -m venv .venv 2>/dev/null; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
    rm -rf .venv && $PY -m venv .venv
  fi
  .venv/bin/python -m pip install -q --upgrade pip
fi
# Build requirements in the venv too (pyproject's [build-system] list): the C++
# test build takes Eigen from cmeel-eigen, the plant links libmujoco from the
# mujoco wheel, and the non-isolated editable build below reuses them.
.venv/bin/python -m pip install -q "scikit-build-core==1.1.2" "nanobind==3.1.0" "cmeel-eigen==3.4.1" "mujoco==4.0.0"
.venv/bin/python -m pip install -q --no-build-isolation -e ".[test]"
# three.js for `deltaquad replay`: the pinned npm package, checksummed, into build/cache (not in git)
echo "setup: three.js for the replay page (npm, pinned and checksummed)"
.venv/bin/python -m deltaquad.viz.assets
echo "setup: ready ($(.venv/bin/python -c 'import deltaquad; print("deltaquad", deltaquad.__version__)'))"
