"""``deltaquad summary RUN_DIR``: the metrics of a run read back from its log, for a run
that finished (its ``metrics.json``) or one cut short (killed, crashed machine): then
they are computed from the log parts on disk and marked ``"partial": true``.

A killed run leaves every part renamed into place (logio writes each part under a
temporary dot-name first); temporary leftovers are ignored by every reader (the
``part-*.parquet`` glob, and pyarrow skips dot-files) and removed here with
``clean=True``. Streams may end at different times (parts of the last chunk are written
one stream after another); the partial metrics cover the time every stream reached.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .logio import read_stream_numpy, stream_path
from .outcome import dumps, strict_json


class RunDirError(ValueError):
    """The directory is not a run (no log) or its log cannot be read."""


def temp_leftovers(run_dir: str | Path) -> list[Path]:
    """Temporary part files a killed writer left behind (never read as data)."""
    log = Path(run_dir) / "log"
    return sorted(log.glob("*/.*.tmp")) if log.is_dir() else []


def reference_position(meta: dict, t: np.ndarray) -> np.ndarray:
    """The position reference at sim times t: the plant's setpoint table (``reference`` in the
    log's meta.json: sim time and position in W) interpolated as the plant does, held outside it."""
    ref = np.asarray(meta["reference"], dtype=float).reshape(-1, 4)
    return np.stack([np.interp(t, ref[:, 0], ref[:, 1 + i]) for i in range(3)], axis=1)


def _settle(scen: dict) -> float:
    traj = scen.get("trajectory")
    return float(traj.get("settle", 0.0)) if isinstance(traj, dict) else 0.0


def planned_sim_time(meta: dict) -> float | None:
    """The sim time the run was to fly [s]: the settle hover and the experiment (the
    ``planned_sim_time_s`` the runner records in meta.json; a log without it: the
    scenario's ``trajectory.settle`` + ``duration``). Comparable with ``sim_time_s``."""
    if isinstance(meta.get("planned_sim_time_s"), (int, float)):
        return float(meta["planned_sim_time_s"])
    scen = meta.get("scenario", {})
    dur = scen.get("duration")
    return _settle(scen) + float(dur) if isinstance(dur, (int, float)) else None


def summarise(run_dir: str | Path, *, clean: bool = False, write: bool = False) -> dict:
    """Metrics of the run in ``run_dir``: its metrics.json when the run finished, else
    computed from the log (``partial: true``). ``clean``: delete temporary leftovers.
    ``write``: save the partial metrics as metrics.json (a finished run's is never replaced)."""
    root = Path(run_dir)
    if not (root / "log").is_dir():
        raise RunDirError(f"{str(root)!r} is not a run directory (no log/)")
    if clean:
        for p in temp_leftovers(root):
            p.unlink(missing_ok=True)
    done = root / "metrics.json"
    if done.is_file():
        try:
            m = json.loads(done.read_text())
        except (OSError, ValueError) as e:
            raise RunDirError(f"{str(done)!r} cannot be read: {e}") from None
        if not isinstance(m, dict):
            raise RunDirError(f"{str(done)!r} is not a run's metrics (a JSON object)")
        m.setdefault("partial", False)
        return m
    try:
        meta = json.loads((root / "log" / "meta.json").read_text())
    except (OSError, ValueError) as e:
        raise RunDirError(f"{str(root / 'log' / 'meta.json')!r} cannot be read: {e}") from None
    if not (isinstance(meta, dict) and isinstance(meta.get("scenario"), dict)
            and isinstance(meta.get("reference"), list)):
        raise RunDirError(f"{str(root / 'log' / 'meta.json')!r} is not a run's metadata "
                          "(a table with 'scenario' and 'reference')")
    scen = meta["scenario"]
    try:
        truth = read_stream_numpy(root, "truth")
        streams = {"truth": truth}
        for name in ("battery", "radio"):
            if any(stream_path(root, name).glob("part-*.parquet")):
                streams[name] = read_stream_numpy(root, name)
    except FileNotFoundError:
        raise RunDirError(f"{str(root)!r}: the run wrote no complete log part yet (nothing to summarise)") from None
    except (ValueError, KeyError) as e:  # a damaged part, or one without the stream's columns
        raise RunDirError(f"{str(root)!r}: the log cannot be read: {e}") from None
    missing = [f"{k}.{c}" for k, cols in (("truth", ("t", "px", "py", "pz", "qx", "qy")),
                                          ("battery", ("t", "voltage", "soc", "energy_J", "charge_C")),
                                          ("radio", ("t", "lost"))) if k in streams
               for c in cols if c not in streams[k]]
    if missing:
        raise RunDirError(f"{str(root)!r}: the log lacks the columns {', '.join(missing)}")
    ends = {k: float(v["t"][-1]) if len(v["t"]) else 0.0 for k, v in streams.items()}
    t_end = min(ends.values())
    tr = {k: v[truth["t"] <= t_end] for k, v in truth.items()}
    pos = np.stack([tr["px"], tr["py"], tr["pz"]], axis=1)
    err = np.linalg.norm(pos - reference_position(meta, tr["t"]), axis=1)
    # tilt from the quaternion: cos(tilt) = 1 - 2 (qx^2 + qy^2)
    cos_tilt = np.clip(1 - 2 * (tr["qx"] ** 2 + tr["qy"] ** 2), -1, 1)
    m = {
        "scenario": scen.get("name"),
        "seed": scen.get("seed"),
        "termination": "incomplete",
        "partial": True,
        "sim_time_s": t_end,
        "planned_duration_s": planned_sim_time(meta),
        "settle_s": _settle(scen),
        "max_position_error_m": float(err.max()) if len(err) else math.nan,
        "max_tilt_deg": float(np.degrees(np.arccos(cos_tilt)).max()) if len(cos_tilt) else math.nan,
        "log_rows": {"truth": int(len(tr["t"]))},
        "temp_leftovers": [str(p.relative_to(root)) for p in temp_leftovers(root)],
    }
    if "battery" in streams:
        b = {k: v[streams["battery"]["t"] <= t_end] for k, v in streams["battery"].items()}
        if len(b["t"]):
            m.update({"battery_voltage_min_V": float(b["voltage"].min()),
                      "battery_voltage_end_V": float(b["voltage"][-1]),
                      "soc_end": float(b["soc"][-1]), "energy_used_J": float(b["energy_J"][-1]),
                      "charge_used_C": float(b["charge_C"][-1])})
            m["log_rows"]["battery"] = int(len(b["t"]))
    if "radio" in streams:
        r = {k: v[streams["radio"]["t"] <= t_end] for k, v in streams["radio"].items()}
        m.update({"radio_packets_sent": int(len(r["t"])), "radio_packets_lost": int(r["lost"].sum())})
        m["log_rows"]["radio"] = int(len(r["t"]))
    m = strict_json(m)
    if write:
        done.write_text(dumps(m))
    return m


def add_parser(sub) -> None:
    """Register ``summary`` on the CLI's subparsers."""
    p = sub.add_parser("summary", help="metrics of a run directory, finished or cut short (partial)")
    p.add_argument("run_dir", help="a run's --out directory")
    p.add_argument("--clean", action="store_true", help="delete temporary part files a killed run left")
    p.add_argument("--write", action="store_true", help="save partial metrics as RUN_DIR/metrics.json")
    p.set_defaults(func=_cmd_summary)


def _cmd_summary(args) -> int:
    import sys

    try:
        m = summarise(args.run_dir, clean=args.clean, write=args.write)
    except RunDirError as e:
        print(f"deltaquad summary: {e}", file=sys.stderr)
        return 2
    print(json.dumps(m, indent=2))
    return 0


__all__ = ["summarise", "temp_leftovers", "reference_position", "RunDirError", "add_parser"]
