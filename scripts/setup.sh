#!/usr/bin/env bash
# Set up a machine for deltaquad: system packages (apt, only what is missing),
# a virtual environment in .venv with the pinned Python dependencies, and the
# package itself (C++ core + nanobind extension) installed editable.
# Idempotent: a second run only checks. Used by scripts/test.sh and
# scripts/reproduce.sh; run it alone to get a development environment.
# Every version is pinned in pyproject.toml (build requirements and dependencies);
# this script reads them from there.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

T0=$SECONDS
stage_start=$SECONDS
stage() {  # stage "message": print the stage with the time since the start
  stage_start=$SECONDS
  echo "setup [$((SECONDS - T0)) s]: $*"
}
done_stage() {
  echo "setup [$((SECONDS - T0)) s]: ... done in $((SECONDS - stage_start)) s"
}

# gcc-arm-none-eabi + newlib + libstdc++ and qemu-system-arm: the Cortex-M4F build of the
# flight core and its emulated test (firmware/, tests/python/test_firmware.py).
# chromium: the replay page's browser test (driven by Playwright, which downloads no
# browser of its own); libegl1 + libegl-mesa0 + libgl1-mesa-dri: MuJoCo's offscreen
# renderer (MUJOCO_GL=egl, Mesa's llvmpipe without a GPU) for `deltaquad animate`;
# npm: fetches the pinned three.js that the replay page inlines.
APT_PACKAGES=(build-essential cmake ninja-build libgtest-dev libsleef-dev git
              gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
              libegl1 libegl-mesa0 libgl1-mesa-dri)
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
# commands that may come from outside apt (a Node.js install brings its own npm): by name
for cmd in chromium npm; do
  command -v "$cmd" >/dev/null 2>&1 || missing+=("$cmd")
done
if [ ${#missing[@]} -gt 0 ]; then
  stage "1/4 installing system packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
  done_stage
else
  echo "setup [$((SECONDS - T0)) s]: 1/4 system packages present (${APT_PACKAGES[*]})"
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  stage "2/4 creating .venv with $($PY --version)"
  if ! $PY -m venv .venv 2>/dev/null; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
    rm -rf .venv && $PY -m venv .venv
  fi
  .venv/bin/python -m pip install -q --upgrade pip
  done_stage
else
  echo "setup [$((SECONDS - T0)) s]: 2/4 .venv present ($(.venv/bin/python --version))"
fi

# Build requirements in the venv too (pyproject's [build-system] requires): the C++
# test build takes Eigen from cmeel-eigen, the plant links libmujoco from the
# mujoco wheel, and the non-isolated editable build below reuses them.
mapfile -t BUILD_REQS < <(.venv/bin/python -c '
import tomllib
with open("pyproject.toml", "rb") as fh:
    print("\n".join(tomllib.load(fh)["build-system"]["requires"]))')
stage "3/4 build requirements from pyproject.toml: ${BUILD_REQS[*]}"
.venv/bin/python -m pip install -q "${BUILD_REQS[@]}"
done_stage

stage "4/4 building and installing deltaquad (editable, with [test]): the C++ core, plant and bindings compile here; a first build takes about 5 min on 2 free cores (longer on a busy machine), a rebuild only what changed"
.venv/bin/python -m pip install -q --no-build-isolation -e ".[test]"
done_stage
# three.js for `deltaquad replay`: the pinned npm package, checksummed, into build/cache (not in git)
stage "three.js for the replay page (npm package 'three', pinned and checksummed)"
.venv/bin/python -m deltaquad.viz.assets
done_stage
echo "setup [$((SECONDS - T0)) s]: ready ($(.venv/bin/python -c 'import deltaquad; print("deltaquad", deltaquad.__version__)'))"
