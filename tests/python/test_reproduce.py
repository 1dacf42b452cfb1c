import json

from deltaquad.cli import main


def test_reproduce_quick_writes_report(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path), "--quick", "--no-progress"]) == 0
    index = (tmp_path / "index.md").read_text()
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert "Delta workspace" in index and "workspace.png" in index
    assert metrics["workspace"]["cylinder_radius_m"] > 0.05
    assert metrics["_run"]["quick"] is True
    assert (tmp_path / "workspace.svg").exists()
