"""Workspace map and inscribed cylinder: the cylinder really is inside the
reachable set, and the CLI writes its figure and report."""

import json
import math

import numpy as np

import deltaquad as dq
from deltaquad import delta
from deltaquad.analysis.workspace import _largest_cylinder, workspace
from deltaquad.cli import main


def test_cylinder_is_reachable_and_maximal(geom):
    ws = workspace(geom, spacing=0.008)
    c = ws.cylinder
    assert c.radius > 0.05 and c.height > 0.03
    rng = np.random.default_rng(5)
    n = 20000
    r = c.radius * np.sqrt(rng.uniform(size=n))
    a = rng.uniform(0, 2 * math.pi, n)
    z = rng.uniform(c.z_min, c.z_max, n)
    pts = np.stack([r * np.cos(a), r * np.sin(a), z], axis=1)
    # Sampled on rings every 1 mm and 120 directions: interior points reachable
    # (a point between samples may fall out only within a sample's spacing).
    assert (delta.reachability(geom, pts) == 0).mean() > 0.999
    # Any slightly larger cylinder over the same heights is not fully reachable.
    bigger = np.stack([(c.radius + 0.005) * np.cos(a), (c.radius + 0.005) * np.sin(a), z], axis=1)
    assert (delta.reachability(geom, bigger) != 0).any()
    # The grid's reachable volume is consistent with the cylinder it contains.
    assert ws.volume > c.volume


def test_largest_cylinder_closed_form():
    # A cone-like profile r(z) = z for z in [0, 1]: the best cylinder with
    # r = z_min over [z_min, 1] maximises z^2 (1 - z) -> z = 2/3.
    z = np.linspace(0.0, 1.0, 3001)
    c = _largest_cylinder(z, z.copy())
    assert abs(c.radius - 2 / 3) < 1e-3 and abs(c.z_max - 1.0) < 1e-12


def test_tighter_passive_joints_shrink_workspace(geom):
    wide = workspace(geom, spacing=0.01)
    narrow = workspace(dq.DeltaGeometry(passive_max=math.radians(21)), spacing=0.01)
    assert narrow.volume < 0.8 * wide.volume
    assert (narrow.codes == 4).any()


def test_cli_workspace_writes_figure_and_report(tmp_path):
    assert main(["workspace", "--out", str(tmp_path), "--spacing", "0.01"]) == 0
    rep = json.loads((tmp_path / "workspace.json").read_text())
    assert rep["cylinder"]["radius_m"] > 0.05
    assert (tmp_path / "workspace.png").stat().st_size > 10000
    assert (tmp_path / "workspace.svg").exists()
    assert rep["thesis_move"]["max_passive_deg"] < 81
