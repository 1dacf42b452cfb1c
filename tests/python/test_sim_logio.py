"""The Parquet log writer: background and in-line writing give the same parts; a
failure in the background thread surfaces in the caller."""

import numpy as np
import pytest

from deltaquad.sim.logio import LogWriter, read_stream_numpy


def test_background_writer_matches_inline_and_keeps_part_order(tmp_path):
    rng = np.random.default_rng(3)
    chunks = [rng.normal(size=(n, 3)) for n in (5, 0, 7, 2)]
    for bg in (True, False):
        w = LogWriter(tmp_path / str(bg), background=bg, queue_parts=1)
        for c in chunks:
            w.append("s", ["t", "a", "b"], c)
        w.close()
        assert w.rows["s"] == 14 and w.parts["s"] == 3
    a = read_stream_numpy(tmp_path / "True", "s")
    b = read_stream_numpy(tmp_path / "False", "s")
    for k in ("t", "a", "b"):
        np.testing.assert_array_equal(a[k], b[k])
    np.testing.assert_array_equal(a["a"], np.concatenate(chunks)[:, 1])


def test_background_write_error_is_raised_in_the_caller(tmp_path, monkeypatch):
    from deltaquad.sim import logio

    def disk_full(path, columns, rows):
        raise OSError("disk full")

    monkeypatch.setattr(logio, "_write_part", disk_full)
    w = LogWriter(tmp_path, background=True)
    w.append("s", ["t", "a"], np.zeros((3, 2)))
    with pytest.raises(OSError, match="disk full"):
        w.close()
