"""The package stands alone: a wheel built from this tree, installed with its dependencies
into a fresh virtual environment, reproduces the thesis (quick) and runs a shipped scenario
by name from an empty directory, with no source tree, no PYTHONPATH and no MPLBACKEND.

Cost: slow (about 3-4 min on 2 cores): the wheel build reuses the editable build's CMake
directory (build/<wheel tag>), so it compiles only what changed; installing the dependencies
comes from pip's cache (PyPI when the cache is cold); the quick reproduction takes ~100 s.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow


def _run(cmd, cwd, env, timeout=900):
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv bin directory, clean environment, empty working directory)."""
    base = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MPLBACKEND", "VIRTUAL_ENV")}
    _run([sys.executable, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps", "-q", "-w", base / "dist", "."],
         ROOT, env)
    (wheel,) = (base / "dist").glob("deltaquad-*.whl")
    _run([sys.executable, "-m", "venv", base / "venv"], base, env)
    bin_dir = base / "venv" / "bin"
    _run([bin_dir / "python", "-m", "pip", "install", "-q", wheel], base, env)
    work = base / "empty"
    work.mkdir()
    return bin_dir, env, work


def test_wheel_holds_the_scenarios(installed):
    bin_dir, env, work = installed
    r = _run([bin_dir / "python", "-c",
              "import deltaquad, deltaquad.scenarios as s; print(deltaquad.__file__); print(len(s.names())); "
              "print(s.find('hover'))"], work, env)
    where, n, hover = r.stdout.split()
    venv = str(bin_dir.parent)
    assert where.startswith(venv) and hover.startswith(venv), r.stdout  # the installed copy, not the tree
    shipped = sorted(str(p.relative_to(ROOT / "scenarios")) for p in (ROOT / "scenarios").rglob("*.toml")
                     if not p.name.startswith("_"))  # base files (_*.toml) ship too but are not scenarios
    assert int(n) == len(shipped) > 0


def test_reproduce_quick_from_the_wheel(installed):
    bin_dir, env, work = installed
    _run([bin_dir / "deltaquad", "reproduce", "--quick", "--out", "r", "--no-progress"], work, env, timeout=1800)
    index = (work / "r" / "index.md").read_text()
    metrics = json.loads((work / "r" / "metrics.json").read_text())
    assert "Delta workspace" in index
    assert metrics["_run"]["quick"] is True
    for key in ("workspace", "6.11", "6.15", "pick_shelf", "pick_shelf_flight", "6.5/ctf_l1"):
        assert key in metrics, key
    assert metrics["pick_shelf_flight"]["termination"] == "completed"


def test_run_a_shipped_scenario_by_name(installed):
    bin_dir, env, work = installed
    r = _run([bin_dir / "deltaquad", "run", "hover", "--duration", "0.5", "--out", "h", "--no-progress"], work, env)
    m = json.loads((work / "h" / "metrics.json").read_text())
    assert m["termination"] == "completed" and m["sim_time_s"] == pytest.approx(0.5, abs=0.01), r.stdout
    bad = subprocess.run([str(bin_dir / "deltaquad"), "run", "no_such_scenario", "--out", "x"], cwd=work, env=env,
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "no_such_scenario" in bad.stderr and "Traceback" not in bad.stderr
