"""``deltaquad export-mcap RUN_DIR --out run.mcap``: a run as MCAP with Foxglove's
well-known schemas, so Foxglove opens it with a 3D view and plots and no configuration.

Written with Foxglove's own SDK (``foxglove-sdk``): it carries the well-known schemas
(protobuf ``foxglove.FrameTransforms``, ``foxglove.SceneUpdate``) and the MCAP writer
(chunked, zstd, summary with message counts) in one maintained package, so no schema is
copied here and the file is what Foxglove's own tools write.

Topics (log time = simulated time, ns from 0):

* ``/tf`` (``foxglove.FrameTransforms``): one message per truth sample with the
  transform of every frame of :mod:`deltaquad.viz.poses` to its parent (world ->
  airframe is the logged pose exactly; the arm's links come from the logged joints).
* ``/scene`` (``foxglove.SceneUpdate``): one message at the first sample; one
  frame-locked entity per body (its shapes in its own frame, so they follow ``/tf``)
  and the world's shapes in ``world``.
* ``/log/<stream>`` (protobuf ``deltaquad.log.<Stream>``, one ``double`` field per
  column, schema generated from the log's columns): one message per row of every
  logged stream (truth, motors, battery, air, imu, mocap, estimate, control, radio,
  servo, telemetry, arm): attitude and its command, rates, motor commands, servo
  angles, reaction torque, battery, flags, ... each column a plottable field, the
  log's float64 values exactly (NaN included), SI units as in the log. Encoded with
  numpy (:func:`encode_rows`): formatting 500,000 rows as JSON text took most of an
  export's time.
* metadata ``scenario`` (every top-level field of the run's scenario as JSON text) and
  ``run`` (metrics.json's fields).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .poses import RunView, load_run

STREAM_ORDER = ("truth", "motors", "battery", "air", "imu", "mocap", "estimate", "control", "radio", "servo",
                "telemetry", "arm")


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def _stamp(t: float):
    from foxglove.messages import Timestamp

    ns = _ns(t)
    return Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _pose(pos, quat):
    from foxglove.messages import Pose, Quaternion, Vector3

    return Pose(position=Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                orientation=Quaternion(x=float(quat[1]), y=float(quat[2]), z=float(quat[3]), w=float(quat[0])))


def _primitives(shapes) -> dict:
    from foxglove.messages import Color, CubePrimitive, CylinderPrimitive, SpherePrimitive, Vector3

    out = {"cubes": [], "cylinders": [], "spheres": []}
    for s in shapes:
        d = s if isinstance(s, dict) else s.to_dict()
        size = Vector3(x=float(d["size"][0]), y=float(d["size"][1]), z=float(d["size"][2]))
        r, g, b, a = (float(v) for v in d["rgba"])
        kw = dict(pose=_pose(d["pos"], d["quat"]), size=size, color=Color(r=r, g=g, b=b, a=a))
        if d["kind"] == "box":
            out["cubes"].append(CubePrimitive(**kw))
        elif d["kind"] == "sphere":
            out["spheres"].append(SpherePrimitive(**kw))
        else:
            out["cylinders"].append(CylinderPrimitive(bottom_scale=1.0, top_scale=1.0, **kw))
    return out


def _varint(v: int) -> bytes:
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        out.append(b | (0x80 if v else 0))
        if not v:
            return bytes(out)


def stream_schema(stream: str, columns: list[str]) -> tuple[str, bytes]:
    """Protobuf schema of a log stream: message ``deltaquad.log.<Stream>`` with one
    ``double`` field per column (field numbers 1, 2, ... in column order), as the
    serialised FileDescriptorSet MCAP carries."""
    from google.protobuf import descriptor_pb2

    msg_name = "".join(w.capitalize() for w in stream.split("_"))
    fdp = descriptor_pb2.FileDescriptorProto(name=f"deltaquad/log/{stream}.proto", package="deltaquad.log",
                                             syntax="proto3")
    m = fdp.message_type.add(name=msg_name)
    for i, c in enumerate(columns):
        m.field.add(name=c, number=i + 1, type=descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE,
                    label=descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL)
    return f"deltaquad.log.{msg_name}", descriptor_pb2.FileDescriptorSet(file=[fdp]).SerializeToString()


def encode_rows(rows: np.ndarray) -> np.ndarray:
    """Protobuf encoding of each row (N, k) float64 as the message of :func:`stream_schema`:
    per field its tag (field number, wire type 1 = 64-bit) and the little-endian double.
    Returns (N, L) bytes, one message per row (vectorised: no per-value Python work)."""
    rows = np.asarray(rows, dtype="<f8")
    n, k = rows.shape
    tags = [_varint(((i + 1) << 3) | 1) for i in range(k)]
    L = sum(len(tg) + 8 for tg in tags)
    out = np.empty((n, L), dtype=np.uint8)
    vals = rows.view(np.uint8).reshape(n, k, 8)
    off = 0
    for i, tg in enumerate(tags):
        out[:, off:off + len(tg)] = np.frombuffer(tg, dtype=np.uint8)
        off += len(tg)
        out[:, off:off + 8] = vals[:, i]
        off += 8
    return out


def export_mcap(run_dir: str | Path, out: str | Path) -> tuple[Path, dict[str, int]]:
    """Write ``run_dir`` as MCAP to ``out`` (replaced if present); returns the path and the
    message count per topic."""
    import foxglove
    from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
    from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, SceneEntity, SceneUpdate, Vector3

    run = load_run(run_dir)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(out, allow_overwrite=True, context=ctx)
    counts: dict[str, int] = {}
    try:
        tf = FrameTransformsChannel("/tf", context=ctx)
        scene = SceneUpdateChannel("/scene", context=ctx)
        t = run.track("airframe").t
        # scene: frame-locked shapes per body, world shapes in 'world'
        entities = [SceneEntity(timestamp=_stamp(t[0]), frame_id=name, id=name, frame_locked=True,
                                **_primitives(shapes)) for name, shapes in run.shapes.items() if shapes]
        entities.append(SceneEntity(timestamp=_stamp(t[0]), frame_id="world", id="world", frame_locked=True,
                                    **_primitives(run.world)))
        scene.log(SceneUpdate(entities=entities), log_time=_ns(t[0]))
        counts["/scene"] = 1
        # transforms: every frame at every truth sample
        tracks = [(tr.name, tr.parent, tr.p.tolist(), tr.q.tolist()) for tr in run.tracks]
        for k in range(len(t)):
            ts = _stamp(t[k])
            msgs = []
            for name, parent, p, q in tracks:
                pk, qk = p[k], q[k]
                msgs.append(FrameTransform(timestamp=ts, parent_frame_id=parent, child_frame_id=name,
                                           translation=Vector3(x=pk[0], y=pk[1], z=pk[2]),
                                           rotation=Quaternion(x=qk[1], y=qk[2], z=qk[3], w=qk[0])))
            tf.log(FrameTransforms(transforms=msgs), log_time=_ns(t[k]))
        counts["/tf"] = len(t)
        # every logged stream, one message per row
        for name in STREAM_ORDER:
            st = run.streams.get(name)
            if st is None:
                continue
            cols = list(st)
            sname, sdata = stream_schema(name, cols)
            schema = foxglove.Schema(name=sname, encoding="protobuf", data=sdata)
            ch = foxglove.Channel(f"/log/{name}", message_encoding="protobuf", schema=schema, context=ctx)
            rows = np.column_stack([np.asarray(st[c], dtype=float) for c in cols])
            enc = encode_rows(rows)
            ts = np.round(rows[:, 0] * 1e9).astype(np.int64).tolist()
            for k in range(len(rows)):
                ch.log(enc[k].tobytes(), log_time=ts[k])
            counts[f"/log/{name}"] = len(rows)
        writer.write_metadata("scenario", {k: json.dumps(v) for k, v in run.scenario.items()})
        run_meta = {"run_dir": str(run.run_dir), "arm": run.arm, "frames": ",".join(tr.name for tr in run.tracks)}
        mp = run.run_dir / "metrics.json"
        if mp.is_file():
            try:
                for k, v in json.loads(mp.read_text()).items():
                    run_meta[f"metrics.{k}"] = json.dumps(v)
            except (OSError, json.JSONDecodeError):
                run_meta["metrics"] = "unreadable"
        writer.write_metadata("run", run_meta)
    finally:
        writer.close()
    return out, counts


def expected_topics(run: RunView) -> dict[str, int]:
    """Topic -> message count that :func:`export_mcap` writes for ``run`` (for checks)."""
    out = {"/scene": 1, "/tf": len(run.track("airframe").t)}
    for name in STREAM_ORDER:
        if name in run.streams:
            out[f"/log/{name}"] = len(run.streams[name]["t"])
    return out


__all__ = ["export_mcap", "expected_topics", "STREAM_ORDER"]
