import json

import pytest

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


def test_reproduce_refuses_a_non_empty_out_before_running(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["reproduce", "--out", str(tmp_path), "--quick", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "holds no reproduction" in err and "choose another directory" in err and "Traceback" not in err
    # not cleared, even with --overwrite
    assert main(["reproduce", "--out", str(tmp_path), "--quick", "--no-progress", "--overwrite"]) == 2
    assert "holds no reproduction" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]
    (tmp_path / "notes.txt").unlink()
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reproduce", "--out", str(f), "--quick", "--no-progress"]) == 2
    assert "is a file" in capsys.readouterr().err


def test_prepare_report_out_replaces_an_earlier_reproduction(tmp_path):
    from deltaquad.sim.outcome import OutputDirError
    from deltaquad.studies.reproduce import MARKER, prepare_report_out

    out = tmp_path / "r"
    prepare_report_out(out)
    assert [p.name for p in out.iterdir()] == [MARKER]
    (out / "ch6").mkdir()
    (out / "ch6" / "old.png").write_bytes(b"1")  # an interrupted reproduction: marker, no index
    with pytest.raises(OutputDirError, match="holds an earlier reproduction: give --overwrite"):
        prepare_report_out(out)
    (out / "link").symlink_to(tmp_path / "kept", target_is_directory=True)  # a link is removed, not followed
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "data").write_text("mine")
    prepare_report_out(out, overwrite=True)
    assert (tmp_path / "kept" / "data").read_text() == "mine"
    assert [p.name for p in out.iterdir()] == [MARKER]
    # a finished reproduction without the marker (index.md and metrics.json) is one too
    (out / MARKER).unlink()
    (out / "index.md").write_text("#")
    (out / "metrics.json").write_text("{}")
    prepare_report_out(out, overwrite=True)
    assert [p.name for p in out.iterdir()] == [MARKER]
