"""``deltaquad faults --out DIR``: fly every fault scenario (``scenarios/faults/*.toml``)
and write ``DIR/faults.json``: fault name -> ``{"outcome", "detected_at_s",
"max_tilt_deg", "max_position_error_m", ...}``, each run's log under ``DIR/<name>/``.

Outcome, from the truth and telemetry logs:

- ``lost``: the run crashed (or went non-finite), or the tilt reached
  :data:`LOST_TILT_DEG`, or the airframe strayed :data:`LOST_ERROR_M` from its reference
  before any landing, or the battery died in the air;
- ``landed``: the health monitor flew a landing (telemetry flag) and the vehicle came
  to rest on its arm or feet: below :data:`LANDED_HEIGHT_M` and slower than
  :data:`LANDED_SPEED_MS` at the end;
- ``survived``: the scenario flown to its end, none of the above.

``detected_at_s``: the first control period at or after the fault's onset whose
telemetry flags carry a detection (the health monitor's bits 23..26, 28, 30, 31, the controller's
sensor hold / failsafe), or None when the flight code did not notice.
``max_position_error_m``: truth against the ground's reference over the whole run (a
landing counts its descent; the start's settling sag too), ``max_position_error_after_fault_m``
from the onset on; ``max_tilt_deg`` over the whole run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .logio import read_stream_numpy
from .scenario import ScenarioError, load_scenario
from .summary import reference_position

LOST_TILT_DEG = 60.0
LOST_ERROR_M = 1.0
LANDED_HEIGHT_M = 0.35
LANDED_SPEED_MS = 0.2

#: Telemetry flag bits that mean "the flight code noticed": sensor hold, failsafe
#: (core FcFlag) and the health monitor's detections (dq/health.hpp).
DETECTION_BITS = ((1 << 0) | (1 << 1) | (1 << 23) | (1 << 24) | (1 << 25) | (1 << 26) | (1 << 28) | (1 << 30)
                  | (1 << 31))
LANDING_BIT = 1 << 29


def default_dir() -> Path:
    """The shipped fault scenarios (``scenarios/faults``, package data)."""
    from ..scenarios import find

    return find("faults")


def classify(metrics: dict, run_dir: Path, fault_t: float) -> dict:
    """Outcome and figures of one finished fault run (see the module docstring)."""
    tr = read_stream_numpy(run_dir, "truth")
    tm = read_stream_numpy(run_dir, "telemetry")
    cos_tilt = np.clip(1 - 2 * (tr["qx"] ** 2 + tr["qy"] ** 2), -1, 1)
    tilt = np.degrees(np.arccos(cos_tilt))
    flags = np.nan_to_num(tm["flags"], nan=0.0).astype(np.int64)
    after = tm["t"] >= fault_t - 1e-9
    det = np.nonzero(after & ((flags & DETECTION_BITS) != 0))[0]
    detected = float(tm["t"][det[0]]) if len(det) else None
    landing = bool(np.any(flags & LANDING_BIT))
    speed_end = float(np.linalg.norm([tr["vx"][-1], tr["vy"][-1], tr["vz"][-1]]))
    z_end = float(tr["pz"][-1])
    err = metrics.get("max_position_error_m")
    meta = json.loads((run_dir / "log" / "meta.json").read_text())
    pos = np.stack([tr["px"], tr["py"], tr["pz"]], axis=1)
    after_t = tr["t"] >= fault_t - 1e-9
    e_after = np.linalg.norm(pos - reference_position(meta, tr["t"]), axis=1)[after_t]
    term = metrics["termination"]
    if (term in ("crashed", "nonfinite", "mujoco_warning") or tilt.max() >= LOST_TILT_DEG
            or (not landing and err is not None and err >= LOST_ERROR_M)):
        outcome = "lost"
    elif landing and z_end < LANDED_HEIGHT_M and speed_end < LANDED_SPEED_MS:
        outcome = "landed"
    elif term == "battery_empty" or landing:
        outcome = "lost"  # the pack died, or the landing did not end at rest on the floor
    else:
        outcome = "survived"
    return {"outcome": outcome, "detected_at_s": detected, "max_tilt_deg": float(tilt.max()),
            "max_position_error_m": err,
            "max_position_error_after_fault_m": float(e_after.max()) if len(e_after) else None,
            "fault_t_s": fault_t, "termination": term,
            "end_height_m": z_end, "end_speed_ms": speed_end}


def run_faults(out: str | Path, scenario_dir: str | Path | None = None, *, overwrite: bool = False,
               only: list[str] | None = None) -> dict:
    """Fly every fault scenario of ``scenario_dir``; write and return ``out``/faults.json's mapping."""
    from .outcome import dumps, prepare_out
    from .runner import run_scenario

    src = Path(scenario_dir) if scenario_dir is not None else default_dir()
    files = sorted(f for f in src.glob("*.toml") if not f.name.startswith("_"))  # _*: base files
    if not files:
        raise ScenarioError(f"no fault scenarios (*.toml) in {str(src)!r}")
    scenarios = [load_scenario(f) for f in files]
    unknown = sorted(set(only or ()) - {s.name for s in scenarios})
    if unknown:
        raise ScenarioError(f"--only {', '.join(unknown)} is invalid: no such fault scenario in {str(src)!r} "
                            f"(known: {', '.join(s.name for s in scenarios)})")
    for f, s in zip(files, scenarios):
        if not s.faults:
            raise ScenarioError(f"{str(f)!r} declares no [[faults]]")
    root = Path(out)
    if root.is_dir() and any(root.iterdir()) and not overwrite:
        raise ScenarioError(f"--out {str(root)!r} is not empty: give --overwrite to replace it")
    root.mkdir(parents=True, exist_ok=True)
    results = {}
    for f, s in zip(files, scenarios):
        if only and s.name not in only:
            continue
        run_dir = prepare_out(root / s.name, overwrite=True)
        m = run_scenario(s, run_dir, overwrite=True)
        results[s.name] = classify(m, run_dir, s.settle + min(x.t for x in s.faults))  # sim time
    (root / "faults.json").write_text(dumps(results))
    return results


def add_parser(sub) -> None:
    p = sub.add_parser("faults", help="fly every fault scenario; write DIR/faults.json (outcome per fault)")
    p.add_argument("--out", required=True, help="output directory (one run per fault under it)")
    p.add_argument("--scenarios", help="directory of fault scenarios (default: the shipped scenarios/faults)")
    p.add_argument("--only", action="append", help="fly only this fault (by scenario name); repeatable")
    p.add_argument("--overwrite", action="store_true", help="replace a previous faults run in --out")
    p.set_defaults(func=_cmd_faults)


def _cmd_faults(args) -> int:
    import sys

    try:
        res = run_faults(args.out, args.scenarios, overwrite=args.overwrite, only=args.only)
    except ScenarioError as e:
        print(f"deltaquad faults: {e}", file=sys.stderr)
        return 2
    for name, r in res.items():
        det = "not detected" if r["detected_at_s"] is None else f"detected at {r['detected_at_s']:.3f} s"
        err = r["max_position_error_m"]
        print(f"faults: {name:24s} {r['outcome']:9s} {det:22s} max tilt {r['max_tilt_deg']:5.1f} deg, "
              f"max position error {('n/a' if err is None else f'{err:.3f}')} m")
    print(f"faults: wrote {Path(args.out) / 'faults.json'}")
    return 0 if all(r["outcome"] != "lost" for r in res.values()) else 1


__all__ = ["run_faults", "classify", "add_parser"]
