"""The report's media hook: a GIF and a replay page per run, a missing run named."""

from deltaquad.analysis.report import Section
from deltaquad.studies.reproduce import visual_experiment
from viz_helpers import write_run


def test_visual_section_from_the_runs_present(tmp_path):
    write_run(tmp_path / "run", duration=0.6)  # where the shelf pick's flight writes its log
    sec, m = visual_experiment(tmp_path, quick=True)
    assert isinstance(sec, Section) and sec.figures == ["anim_pick_shelf.gif"]
    assert (tmp_path / "anim_pick_shelf.gif").stat().st_size > 1000
    assert (tmp_path / "anim_pick_shelf.html").stat().st_size > 100_000
    assert "[3D replay](anim_pick_shelf.html)" in sec.text
    assert "6.5 (CTF + L1): no run in ch6/6.5-ctf_l1" in sec.text
    assert m["visual"]["anim_pick_shelf"]["frames"] >= 2
