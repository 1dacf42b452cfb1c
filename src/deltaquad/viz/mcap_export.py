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
* ``/log/<stream>`` (JSON, with a JSON schema naming every column): one message per
  row of every logged stream (truth, motors, battery, air, imu, mocap, estimate,
  control, radio, servo, telemetry, arm): attitude and its command, rates, motor
  commands, servo angles, reaction torque, battery, flags, ... each column a plottable
  field, SI units as in the log; NaN and infinities become ``null``.
* metadata ``scenario`` (every top-level field of the run's scenario as JSON text) and
  ``run`` (metrics.json's fields).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from .poses import RunView, load_run

STREAM_ORDER = ("truth", "motors", "battery", "air", "imu", "mocap", "estimate", "control", "radio", "servo",
                "telemetry", "arm")
_NONFINITE = re.compile(r"(?<=:)(-?nan|-?inf)")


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


def _json_schema(stream: str, columns: list[str]) -> bytes:
    return json.dumps({"title": f"deltaquad.log.{stream}", "type": "object",
                       "properties": {c: {"type": ["number", "null"]} for c in columns}}).encode()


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
            schema = foxglove.Schema(name=f"deltaquad.log.{name}", encoding="jsonschema",
                                     data=_json_schema(name, cols))
            ch = foxglove.Channel(f"/log/{name}", message_encoding="json", schema=schema, context=ctx)
            fmt = "{" + ",".join(f'"{c}":%.17g' for c in cols) + "}"
            rows = np.column_stack([np.asarray(st[c], dtype=float) for c in cols])
            finite = np.isfinite(rows).all(axis=1)
            for k, row in enumerate(rows.tolist()):
                text = fmt % tuple(row)
                if not finite[k]:
                    text = _NONFINITE.sub("null", text)
                ch.log(text.encode(), log_time=_ns(row[0]))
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
