"""What a Dask worker runs: one flight from a job (plain data and the resolved, picklable
Scenario; the MuJoCo model is built here, inside the worker, since MuJoCo objects do not
pickle), returned as one results row. A run that raises is a row too (``status =
"failed"`` and the error text), never an exception out of the worker.
"""

from __future__ import annotations

import hashlib
import json
import math
import pickle
import time
import traceback
from importlib import resources
from pathlib import Path

from . import scenario_adapter as sa

# Package parts that cannot change a flight's result (left out of the code version).
_NOT_FLIGHT_CODE = ("campaign", "analysis", "plan", "studies", "cli.py", "reproduce.py")


def code_version() -> str:
    """SHA-256 (first 16 hex digits) of the code a flight runs: the deltaquad Python
    sources except the parts that cannot change a flight (:data:`_NOT_FLIGHT_CODE`),
    and the compiled extensions. Part of every run's identity, so new flight code reruns
    a campaign and anything else does not."""
    from .. import _core, _plant

    root = Path(str(resources.files("deltaquad")))
    h = hashlib.sha256()
    files = sorted(p for p in root.rglob("*.py") if p.relative_to(root).parts[0] not in _NOT_FLIGHT_CODE)
    files += sorted({Path(_core.__file__), Path(_plant.__file__)})
    for p in files:
        h.update(str(p.relative_to(root) if p.is_relative_to(root) else p.name).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def job(run, campaign: str, code: str) -> dict:
    """The job of a :class:`~deltaquad.campaign.spec.Run` (what crosses to the worker);
    ``ticks``, the physics steps it flies (its simulated time over the physics step), is
    the engine's estimate of its cost."""
    s = run.scenario
    return {"run_id": run.run_id, "campaign": campaign, "draw": run.draw, "params": dict(run.params),
            "seed": s.seed, "scenario": sa.portable(s), "plans": run.plans,
            "scenario_json": json.dumps(run.plain, sort_keys=True), "code": code,
            "ticks": int(round(s.sim_duration / s.physics.timestep))}


def base_row(j: dict) -> dict:
    """The row's identity and parameter columns (every axis, the seed, the whole resolved
    scenario as JSON)."""
    row = {"run_id": j["run_id"], "campaign": j["campaign"], "draw": j["draw"], "seed": j["seed"]}
    for k, v in j["params"].items():
        row[k] = list(v) if isinstance(v, tuple) else v
    row["scenario_json"] = j["scenario_json"]
    row["code_version"] = j["code"]
    return row


def failed_row(j: dict, error: str, wall: float = math.nan) -> dict:
    row = base_row(j)
    row.update(status="failed", error=error, wall_time_s=wall)
    return row


def run_one(j: dict) -> dict:
    """Fly one job; its row: parameters, every scalar metric of the runner, ``status``
    (``ok``: the flight ran, ``termination`` says how it ended; ``failed``: it raised),
    the error text, the wall time and the CPU time [s] of the thread that flew it (model
    build, flight and row; a Dask worker's own threads are not counted)."""
    t0, c0 = time.perf_counter(), time.thread_time()
    try:
        m = sa.fly(j["scenario"], j.get("plans"))
    except Exception:  # noqa: BLE001 - a failing run is a recorded row, never a crashed campaign
        row = failed_row(j, traceback.format_exc(limit=8), time.perf_counter() - t0)
        row["cpu_time_s"] = time.thread_time() - c0
        return row
    row = base_row(j)
    row.update(status="ok", error="")
    for k, v in m.items():
        if k in ("scenario", "seed") or isinstance(v, (dict, list, tuple)):
            continue
        row[k] = v
    row["wall_time_s"] = time.perf_counter() - t0
    row["cpu_time_s"] = time.thread_time() - c0  # the CPU time of this thread, which flew the run
    return row


def pack(jobs: list[dict]) -> bytes:
    """The jobs of one task as one pickle: Dask ships a bytes object as it is, where it
    would walk every value of the nested jobs looking for futures (1.4 ms of the client's
    CPU time per job)."""
    return pickle.dumps(jobs, protocol=pickle.HIGHEST_PROTOCOL)


def run_batch(jobs: bytes) -> list[dict]:
    """Fly the jobs of one task (:func:`pack`) one after the other; their rows."""
    return [run_one(j) for j in pickle.loads(jobs)]
