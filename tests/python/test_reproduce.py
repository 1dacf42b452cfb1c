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
    # thesis 6.2: the five missions' outcomes land in the report
    assert [metrics[k]["reached"] for k in ("6.11", "6.12", "6.13", "6.14", "6.15")] == [True, True, True, False,
                                                                                          True]
    assert metrics["6.14"]["status"] == "relaxed"
    assert metrics["6.12"]["arm_joint_travel_rad"] <= 0.1 * metrics["6.11"]["arm_joint_travel_rad"]
    assert metrics["pick_shelf"]["reached"] and metrics["pick_shelf"]["min_clearance_m"] >= 0.05
    fl = metrics["pick_shelf_flight"]
    assert fl["ee_goal_error_max_m"] <= 0.005 and fl["contacts"] == 0 and fl["min_clearance_m"] >= 0.05
    for stem in ("fig6_11", "fig6_15"):
        assert f"{stem}.png" in index and (tmp_path / f"{stem}.svg").exists()
    # animations of the 6.5 run and of the pick, linked replay pages
    for stem in ("anim_6_5", "anim_pick_shelf"):
        assert f"{stem}.gif" in index and f"({stem}.html)" in index
        assert (tmp_path / f"{stem}.gif").stat().st_size > 1000 and (tmp_path / f"{stem}.html").exists()
