"""The MCAP export read back with the ``mcap`` reader (protobuf messages decoded from the
schemas in the file): every topic, one message per log sample, monotonic timestamps,
transforms equal to the logged and computed poses, the scenario as metadata."""

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from deltaquad.sim.logio import read_stream_numpy
from deltaquad.viz.mcap_export import STREAM_ORDER, export_mcap
from deltaquad.viz.poses import load_run
from viz_helpers import write_run


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = write_run(tmp_path_factory.mktemp("viz_mcap") / "run", duration=0.4)
    out, counts = export_mcap(d, d / "run.mcap")
    return d, out, counts


def test_topics_counts_and_timestamps(exported):
    run_dir, path, counts = exported
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        schema = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        n_msgs = {topics_id.topic: summary.statistics.channel_message_counts[cid]
                  for cid, topics_id in summary.channels.items()}
        times: dict[str, list[int]] = {}
        for _, ch, msg in reader.iter_messages(log_time_order=False):
            times.setdefault(ch.topic, []).append(msg.log_time)
    truth = read_stream_numpy(run_dir, "truth")
    expected = {"/tf": len(truth["t"]), "/scene": 1}
    for name in STREAM_ORDER:
        expected[f"/log/{name}"] = len(read_stream_numpy(run_dir, name)["t"])
    assert set(topics) == set(expected)
    assert n_msgs == expected and counts == expected
    assert {k: len(v) for k, v in times.items()} == expected
    assert schema["/tf"] == "foxglove.FrameTransforms" and schema["/scene"] == "foxglove.SceneUpdate"
    for topic, ts in times.items():
        assert np.all(np.diff(ts) >= 0), topic
    assert np.all(np.diff(times["/tf"]) > 0)
    np.testing.assert_array_equal(np.asarray(times["/tf"]), np.round(truth["t"] * 1e9).astype(np.int64))


def test_transforms_equal_the_poses(exported):
    run_dir, path, _ = exported
    run = load_run(run_dir)
    truth = read_stream_numpy(run_dir, "truth")
    got: dict[str, list] = {}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=["/tf"], log_time_order=True):
            for tf in msg.transforms:
                got.setdefault(tf.child_frame_id, []).append(
                    (tf.parent_frame_id, tf.translation.x, tf.translation.y, tf.translation.z,
                     tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z))
    assert set(got) == {t.name for t in run.tracks}
    air = np.array([r[1:] for r in got["airframe"]])
    logged = np.column_stack([truth[c] for c in ("px", "py", "pz", "qw", "qx", "qy", "qz")])
    np.testing.assert_array_equal(air, logged)  # doubles in protobuf: the log's values exactly
    for tr in run.tracks:
        rows = got[tr.name]
        assert {r[0] for r in rows} == {tr.parent}
        a = np.array([r[1:] for r in rows])
        np.testing.assert_allclose(a, np.column_stack([tr.p, tr.q]), rtol=0, atol=1e-12)


def test_scene_and_metadata(exported):
    run_dir, path, _ = exported
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        scenes = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/scene"])]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    ents = {e.id: e for e in scenes[0].entities}
    for body in ("airframe", "upper_arm_0", "lower_link_2", "platform", "payload", "world"):
        assert ents[body].frame_locked and ents[body].frame_id == body
    assert len(ents["lower_link_0"].cylinders) == 2  # the parallelogram's two rods
    assert any(c.size.x > 0 and c.size.y > 0 and c.size.z > 0 for c in ents["world"].cubes)
    logged = json.loads((run_dir / "log" / "meta.json").read_text())["scenario"]
    assert {k: json.loads(v) for k, v in meta["scenario"].items()} == logged
    assert json.loads(meta["run"]["metrics.termination"]) == "completed"


def test_signals_decode_to_the_logged_values(exported):
    run_dir, path, _ = exported
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for stream in ("telemetry", "arm", "servo", "battery"):
            logged = read_stream_numpy(run_dir, stream)
            msgs = [m for _, _, _, m in reader.iter_decoded_messages(topics=[f"/log/{stream}"])]
            for col, vals in logged.items():  # every column, NaN included, bit for bit
                np.testing.assert_array_equal(np.array([getattr(m, col) for m in msgs]), vals)


def test_row_encoding_round_trip():
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    from deltaquad.viz.mcap_export import encode_rows, stream_schema

    cols = [f"c{i}" for i in range(20)]  # field numbers past 15 take two-byte tags
    name, data = stream_schema("some_stream", cols)
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(data).file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(name))
    rows = np.random.default_rng(3).normal(size=(7, 20)) * 10.0 ** np.arange(-10, 10)
    rows[2, 4], rows[3, 17], rows[4, 0] = np.nan, np.inf, -0.0
    enc = encode_rows(rows)
    back = np.array([[getattr(cls.FromString(enc[k].tobytes()), c) for c in cols] for k in range(7)])
    np.testing.assert_array_equal(back, rows)
