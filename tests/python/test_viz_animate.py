"""``deltaquad animate`` and the visualisation commands' errors: MuJoCo's offscreen
renderer (EGL on this kind of machine, set up by scripts/setup.sh), the matplotlib
fallback, frames that are not blank, clear errors for bad input."""

import numpy as np
import pytest
from PIL import Image

from deltaquad.viz.animate import animate, frame_times
from viz_helpers import write_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return write_run(tmp_path_factory.mktemp("viz_anim") / "run", duration=0.4)


def _frames(path):
    out = []
    with Image.open(path) as im:
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("L"), dtype=float))
    return out


@pytest.mark.parametrize("renderer", ["mujoco", "matplotlib"])
def test_animate_gif(run_dir, tmp_path, renderer):
    res = animate(run_dir, tmp_path / "a.gif", fps=10, width=160, height=120, renderer=renderer)
    assert res.renderer.startswith(renderer)
    frames = _frames(res.path)
    assert len(frames) == res.frames == 4  # 0.0, 0.1, 0.2, 0.3 s (the last row is at 0.399 s)
    assert frames[0].shape == (120, 160)
    assert min(f.std() for f in frames) > 5.0  # not blank


def test_animate_mp4(run_dir, tmp_path):
    res = animate(run_dir, tmp_path / "a.mp4", fps=10, width=160, height=120, renderer="mujoco")
    head = res.path.read_bytes()[:64]
    assert b"ftyp" in head and res.frames == 4 and res.pixel_std > 5.0


def test_frame_times():
    t = np.arange(0, 2.0005, 0.001)
    idx = frame_times(t, fps=25, speed=2.0, start=0.5, end=1.5)
    np.testing.assert_allclose(t[idx], np.arange(0.5, 1.5 + 1e-9, 0.08), atol=1e-9)
    with pytest.raises(ValueError, match="start/end"):
        frame_times(t, 25, 1.0, 1.5, 0.5)


@pytest.mark.parametrize("args, message", [
    (["replay", "{missing}", "--out", "{tmp}/r.html"], "does not exist"),
    (["export-mcap", "{tmp}", "--out", "{tmp}/r.mcap"], "meta.json is missing"),
    (["animate", "{run}", "--out", "{tmp}/r.avi"], "must end in .mp4 or .gif"),
    (["animate", "{run}", "--out", "{tmp}/r.gif", "--fps", "0"], "fps = 0.0 is invalid"),
])
def test_cli_errors_name_the_value(run_dir, tmp_path, capsys, args, message):
    from deltaquad.cli import main

    a = [x.format(missing=tmp_path / "nope", tmp=tmp_path, run=run_dir) for x in args]
    assert main(a) == 2
    assert message in capsys.readouterr().err
