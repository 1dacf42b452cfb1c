"""The Parquet log writer: background and in-line writing give the same parts; the rows
between two cuts make one part per stream; a failure in the background thread surfaces
in the caller and stops the whole log (no gap in any stream); the runner cuts a part every ``logging.part_s`` of simulated time (whole
chunks), sooner after ``logging.part_wall_s`` of wall time, and at the end."""

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from deltaquad.sim.logio import LogWriter, read_stream_numpy

ROOT = Path(__file__).resolve().parents[2]


def test_background_writer_matches_inline_and_keeps_part_order(tmp_path):
    rng = np.random.default_rng(3)
    chunks = [rng.normal(size=(n, 3)) for n in (5, 0, 7, 2)]
    for bg in (True, False):
        w = LogWriter(tmp_path / str(bg), background=bg, queue_parts=1)
        for c in chunks:
            w.append("s", ["t", "a", "b"], c)
            w.cut()
        w.close()
        assert w.rows["s"] == 14 and w.parts["s"] == 3  # the empty chunk makes no part
    a = read_stream_numpy(tmp_path / "True", "s")
    b = read_stream_numpy(tmp_path / "False", "s")
    for k in ("t", "a", "b"):
        np.testing.assert_array_equal(a[k], b[k])
    np.testing.assert_array_equal(a["a"], np.concatenate(chunks)[:, 1])


def test_rows_between_cuts_make_one_part_per_stream(tmp_path):
    rng = np.random.default_rng(5)
    a = [rng.normal(size=(n, 2)) for n in (4, 3, 6)]
    b = [rng.normal(size=(n, 4)) for n in (2, 2, 1)]
    w = LogWriter(tmp_path, background=True)
    for i in range(3):
        w.append("a", ["t", "x"], a[i])
        w.append("b", ["t", "x", "y", "z"], b[i])
        if i == 1:
            assert w.pending_rows("a") == 7 and w.pending_rows("b") == 4
            w.cut()
            assert w.pending_rows("a") == 0
    w.append("c", ["t", "q"], np.zeros((0, 2)))  # a stream that never gets a row
    w.close()  # the last part of each stream, written by the writer thread
    assert w.parts == {"a": 2, "b": 2}  # "c": only its empty part (close)
    for s, chunks, first in (("a", a, 7), ("b", b, 4)):
        parts = sorted((tmp_path / "log" / s).glob("part-*.parquet"))
        assert [p.name for p in parts] == ["part-00000.parquet", "part-00001.parquet"]
        assert pq.read_table(parts[0]).num_rows == first  # the first two appends, one part
        got = read_stream_numpy(tmp_path, s)
        np.testing.assert_array_equal(np.column_stack([got[c] for c in got]), np.concatenate(chunks))
    assert read_stream_numpy(tmp_path, "c")["q"].size == 0  # an empty part: it still reads as a table


def _record_writes(monkeypatch, fail: str | None = None) -> list:
    """Record every part written: (thread name, stream, part file); ``fail``: the stream
    whose last part (part 1) fails, a full disk."""
    import threading

    from deltaquad.sim import logio

    real, seen = logio._write_part, []

    def recorded(path, columns, rows):
        seen.append((threading.current_thread().name, path.parent.name, path.name))
        if path.parent.name == fail and path.name == "part-00001.parquet":
            raise OSError("disk full")
        real(path, columns, rows)

    monkeypatch.setattr(logio, "_write_part", recorded)
    return seen


def test_close_writes_the_last_parts_in_order_in_one_place(tmp_path, monkeypatch):
    """The last parts go where every other part goes: the background thread writes them behind
    the parts still queued, one stream after the other (the empty part of a stream without
    rows too); the caller writes none. A failed last part stops the streams after it."""
    seen = _record_writes(monkeypatch)
    w = LogWriter(tmp_path / "ok", background=True, queue_parts=1)
    for s, n in (("a", 9), ("b", 3), ("c", 0), ("d", 40)):
        w.append(s, ["t", "x"], np.ones((n, 2)))
    w.cut()
    for s, n in (("a", 2), ("b", 50), ("d", 1)):  # the last parts: sizes out of stream order
        w.append(s, ["t", "x"], np.ones((n, 2)))
    w.close()
    assert {t for t, _, _ in seen} == {"deltaquad-log"}  # one writer: the log's thread
    assert [(s, p[5:10]) for _, s, p in seen] == [("a", "00000"), ("b", "00000"), ("d", "00000"),
                                                  ("a", "00001"), ("b", "00001"), ("c", "00000"),
                                                  ("d", "00001")]
    assert read_stream_numpy(tmp_path / "ok", "b")["x"].size == 53
    assert read_stream_numpy(tmp_path / "ok", "c")["x"].size == 0  # the empty part reads as a table
    seen = _record_writes(monkeypatch, fail="b")
    w = LogWriter(tmp_path / "bad", background=True)
    for _ in range(2):
        for s in "abd":
            w.append(s, ["t", "x"], np.ones((4, 2)))
        w.append("c", ["t", "x"], np.ones((0, 2)))
        if not _:
            w.cut()
    with pytest.raises(OSError, match="disk full"):
        w.close()
    assert [(s, p[5:10]) for _, s, p in seen][3:] == [("a", "00001"), ("b", "00001")]  # then nothing
    for s, parts in (("a", [0, 1]), ("b", [0]), ("c", []), ("d", [0])):
        assert _part_numbers(tmp_path / "bad", s) == parts, s


def test_background_write_error_is_raised_in_the_caller(tmp_path, monkeypatch):
    from deltaquad.sim import logio

    def disk_full(path, columns, rows):
        raise OSError("disk full")

    monkeypatch.setattr(logio, "_write_part", disk_full)
    w = LogWriter(tmp_path, background=True)
    w.append("s", ["t", "a"], np.zeros((3, 2)))
    w.cut()
    with pytest.raises(OSError, match="disk full"):
        w.close()


def _part_numbers(root, stream):
    return sorted(int(p.stem.split("-")[1]) for p in (Path(root) / "log" / stream).glob("part-*.parquet"))


def _fail_part(monkeypatch, stream: str) -> None:
    """Make the writing of ``stream``'s part 1 fail (a full disk), every other part write."""
    from deltaquad.sim import logio

    real = logio._write_part

    def fails_once(path, columns, rows):
        if path.parent.name == stream and path.name == "part-00001.parquet":
            raise OSError("disk full")
        real(path, columns, rows)

    monkeypatch.setattr(logio, "_write_part", fails_once)


@pytest.mark.parametrize("bg", [True, False])
def test_a_failed_part_stops_every_stream_without_a_gap(tmp_path, monkeypatch, bg):
    """Stream a's part 1 fails; the caller goes on like the runner (its cuts raise, then
    close on the way out): nothing is written after the failure, in any stream, however
    often the caller calls again, and the error is raised every time."""
    _fail_part(monkeypatch, "a")
    w = LogWriter(tmp_path, background=bg, queue_parts=2)
    raised = 0
    for k in range(6):
        try:
            w.append("a", ["t", "x"], np.full((3, 2), float(k)))
            w.append("b", ["t", "y", "z"], np.full((2, 3), float(k)))
            w.cut()
        except OSError:
            raised += 1
    for _ in range(2):  # the runner's close, and a second close on the way out
        with pytest.raises(OSError, match="disk full"):
            w.close()
        raised += 1
    assert isinstance(w.failed, OSError)
    if not bg:
        assert raised == 5 + 2  # every cut from the failing one on, and each close
    for stream in ("a", "b"):
        got = _part_numbers(tmp_path, stream)
        assert got == list(range(len(got))), f"{stream}: parts {got} have a gap"
    assert _part_numbers(tmp_path, "a") == [0]  # part 1 failed: nothing after it
    assert _part_numbers(tmp_path, "b") == [0]  # b's part 1 comes after a's: not written either
    np.testing.assert_array_equal(read_stream_numpy(tmp_path, "a")["x"], np.zeros(3))


def test_a_failed_part_fails_the_run_and_leaves_no_gap(tmp_path, monkeypatch):
    """In the runner: truth's part 1 fails; the run raises the error (no metrics.json: the
    run did not finish), and no stream has a part after the failure's number."""
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario

    _fail_part(monkeypatch, "truth")
    s = load_scenario(ROOT / "scenarios" / "hover.toml",
                      ["duration=1.5", "trajectory.settle=0.0", "sensors.perfect=true", "logging.chunk_s=0.1",
                       "logging.part_s=0.1", "logging.part_wall_s=inf"])
    with pytest.raises(OSError, match="disk full"):
        run_scenario(s, tmp_path / "r")
    assert not (tmp_path / "r" / "metrics.json").exists()
    assert _part_numbers(tmp_path / "r", "truth") == [0]
    for stream in ("motors", "battery", "air"):
        got = _part_numbers(tmp_path / "r", stream)
        assert got == list(range(len(got))) and max(got, default=0) <= 1, f"{stream}: parts {got}"


def test_an_error_after_the_loop_still_writes_every_row(tmp_path, monkeypatch):
    """The metrics code fails after the loop: the error is raised and the log holds the whole
    run (the rows since the last part included), no metrics.json."""
    from deltaquad.sim import runner
    from deltaquad.sim.scenario import load_scenario

    def broken(*a, **k):
        raise ZeroDivisionError("metrics failed")

    monkeypatch.setattr(runner, "_window_metrics", broken)
    s = load_scenario(ROOT / "scenarios" / "hover.toml",
                      ["duration=1.0", "trajectory.settle=0.0", "sensors.perfect=true", "logging.chunk_s=0.1",
                       "logging.part_s=0.4", "logging.part_wall_s=inf"])
    with pytest.raises(ZeroDivisionError, match="metrics failed"):
        runner.run_scenario(s, tmp_path / "r")
    assert not (tmp_path / "r" / "metrics.json").exists()
    per_s = s.logging.truth_hz
    assert _part_rows(tmp_path / "r") == [round(0.4 * per_s), round(0.4 * per_s), round(0.2 * per_s)]


def _part_rows(out, stream="truth"):
    return [pq.read_table(p).num_rows for p in sorted((out / "log" / stream).glob("part-*.parquet"))]


def test_runner_cuts_parts_every_part_s_of_whole_chunks(tmp_path):
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario

    base = ["duration=1.1", "trajectory.settle=0.0", "sensors.perfect=true", "logging.chunk_s=0.1"]
    s = load_scenario(ROOT / "scenarios" / "hover.toml", [*base, "logging.part_s=0.4", "logging.part_wall_s=inf"])
    per_s = s.logging.truth_hz
    m = run_scenario(s, tmp_path / "a")
    assert m["termination"] == "completed"
    # 0.4 s = 4 chunks per part; the end's 0.3 s in the last part
    assert _part_rows(tmp_path / "a") == [round(0.4 * per_s), round(0.4 * per_s), round(0.3 * per_s)]
    assert _part_rows(tmp_path / "a", "air") == [40, 40, 30]  # every stream cut at the same times (100 Hz)
    # part_s below a chunk: a part per chunk
    run_scenario(load_scenario(ROOT / "scenarios" / "hover.toml", [*base, "logging.part_s=0.01"]), tmp_path / "b")
    assert _part_rows(tmp_path / "b") == [round(0.1 * per_s)] * 11
    # a wall time already past at every chunk: a part per chunk, whatever part_s says
    run_scenario(load_scenario(ROOT / "scenarios" / "hover.toml", [*base, "logging.part_s=60",
                                                                    "logging.part_wall_s=1e-9"]), tmp_path / "c")
    assert _part_rows(tmp_path / "c") == [round(0.1 * per_s)] * 11
    for d in "abc":  # the same log, cut differently
        got = read_stream_numpy(tmp_path / d, "truth")
        ref = read_stream_numpy(tmp_path / "a", "truth")
        for k in ref:
            np.testing.assert_array_equal(got[k], ref[k])


def test_part_settings_are_validated():
    from deltaquad.sim.scenario import ScenarioError, load_scenario

    for bad, msg in (("logging.part_s=0", "part_s = 0"), ("logging.part_wall_s=-1", "part_wall_s = -1"),
                     ("logging.part_s=inf", "part_s = inf"), ("logging.part_s=61", r"part_s = 61.*<= 60 s")):
        with pytest.raises((ScenarioError, ValueError), match=msg):
            load_scenario(ROOT / "scenarios" / "hover.toml", [bad])


def test_an_interrupted_run_writes_the_rows_taken(tmp_path):
    """A Python controller that raises mid-run: the error is raised and the log keeps every
    chunk taken before it (not only the parts already cut)."""
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.scenario import load_scenario

    class Fails:
        def __init__(self):
            self.n = 0

        def step(self, inp, out):
            self.n += 1
            if self.n > 260:  # in the third 0.25 s chunk (125 control steps each)
                raise RuntimeError("controller failed")
            out[:4] = 0.6

    s = load_scenario(ROOT / "scenarios" / "hover.toml",
                      ["duration=2", "trajectory.settle=0.0", "sensors.perfect=true", "logging.chunk_s=0.25",
                       "logging.part_s=10", "logging.part_wall_s=inf"])
    with pytest.raises(RuntimeError, match="controller failed"):
        run_scenario(s, tmp_path / "r", controller=Fails())
    assert _part_rows(tmp_path / "r") == [round(0.5 * s.logging.truth_hz)]  # the two whole chunks
    assert not (tmp_path / "r" / "metrics.json").exists()
