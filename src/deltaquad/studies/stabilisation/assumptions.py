"""The thesis' 0.005 deg (fig. 6.8, parallel arm) approached one assumption at a time.

6.5/ctf_l1_ideal is the thesis' controller with ideal servos, its evident assumption. Its
simulation also leaves out what the rest of our vehicle model has, so :data:`LADDER` takes
those away too, cumulatively, each rung the previous one with one more of them gone:

1. ideal servos (6.5/ctf_l1_ideal as it is);
2. instantaneous rotors: ``vehicle.motor_tau`` 35 ms -> 1 ms (the thesis' loop has no rotor lag);
3. no payload (the 25 g the controller does not know);
4. setpoints at the control rate, lossless and without jitter: the radio's 100 Hz staircase
   moves the ideal servo's goal in 10 ms steps, and the arm's accelerations, so its reaction,
   carry the staircase.

A last row flies the oracle (``oracle.py``) of the last rung: MuJoCo's true reaction from that
run's log fed :data:`ORACLE_LEAD` ahead in place of the CTF, the limit of feedforward there.

Per rung: the peak and rms excited-axis error, the position loop's attitude command and the
drift (the arm's momentum pushes the vehicle, and the position loop answers with tilt), and how well the CTF's torque matches the truth,
the residual tau_m + torque_ff (MuJoCo's reaction at the arm's base against the controller's
feedforward), low-passed at :data:`RESIDUAL_CUTOFF_HZ`, over the move window, as its rms and
relative to the reaction's change over the move. What is left at the last rung is the
controller's model against MuJoCo's, and the feedback's answer to it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import metrics as ch6_metrics
from . import runs

BASE_KEY = "6.5/ctf_l1_ideal"
LADDER = (
    ("ideal servos (6.5/ctf_l1_ideal)", ()),
    ("+ instantaneous rotors (motor_tau 1 ms)", ("vehicle.motor_tau=0.001",)),
    ("+ no payload", ("payload.mass=0.0",)),
    ("+ setpoints at the control rate (500 Hz, no loss, no jitter)",
     ("radio.rate_hz=500.0", "radio.loss=0.0", "radio.jitter=0.0")),
)
THESIS_DEG = 0.005          # the thesis' stated peak for the parallel arm (fig. 6.8)
RESIDUAL_CUTOFF_HZ = 20.0   # Hz: what the rotors can follow (the same cut as the oracle's)
WINDOW_AFTER_S = 0.3        # s after the move's end kept in the residual's window
ORACLE_LEAD = 0.005         # s: the oracle's lead at the last rung (instantaneous rotors; the
                            # best of 0 / 2 / 5 / 10 ms there: 0.087 / 0.082 / 0.076 / 0.077 deg)


def ctf_residual(run_dir: Path) -> dict:
    """The CTF's torque against the truth over the move window: rms of the low-passed residual
    tau_m + torque_ff about the excited axis (body x) [mN m] and that over the truth's change."""
    arm = ch6_metrics._stream(Path(run_dir), "arm")
    tel = ch6_metrics._stream(Path(run_dir), "telemetry")
    t = arm["t"]
    dt = float(np.median(np.diff(t)))
    tau = ch6_metrics.lowpass(arm["tau_m_x"][:, None], dt, RESIDUAL_CUTOFF_HZ)[:, 0]
    ff = ch6_metrics.lowpass(np.interp(t, tel["t"], tel["torque_ff_x"])[:, None], dt, RESIDUAL_CUTOFF_HZ)[:, 0]
    w = (t >= runs.MOVE_T0) & (t <= runs.MOVE_T0 + runs.MOVE_DURATION + WINDOW_AFTER_S)
    r = (tau + ff)[w]
    change = float(np.ptp(tau[w]))
    rms = float(np.sqrt(np.mean(r ** 2)))
    return {"ctf_residual_rms_mNm": 1e3 * rms, "tau_m_change_mNm": 1e3 * change,
            "ctf_residual_relative": rms / change if change > 0 else float("nan")}


def fly_ladder(runs_dir: Path, quick: bool = False) -> list[dict]:
    """Fly every rung of :data:`LADDER` into ``runs_dir/6.5-assumptions-<k>``; one row per rung."""
    from deltaquad.sim.runner import run_scenario

    from . import oracle

    run = runs.RUN_BY_KEY[BASE_KEY]
    rows, overrides = [], []

    def row(k, label, d, termination, residual):
        m = ch6_metrics.run_metrics(run, d)
        return {"rung": k, "assumption": label, "overrides": list(overrides), "termination": termination,
                **{c: m[c] for c in ("peak_excited_axis_error_deg", "rms_excited_axis_error_deg",
                                     "peak_excited_axis_command_deg", "max_position_drift_mm")},
                "peak_over_thesis": m["peak_excited_axis_error_deg"] / THESIS_DEG, **residual}

    for k, (label, extra) in enumerate(LADDER):
        overrides += extra
        d = Path(runs_dir) / f"6.5-assumptions-{k}"
        out = run_scenario(runs.scenario(run, quick, tuple(overrides)), d, overwrite=True)
        rows.append(row(k, label, d, out["termination"], ctf_residual(d)))
    last = d
    d = Path(runs_dir) / "6.5-assumptions-oracle"
    out = run_scenario(oracle.oracle_scenario(run, last, lead=ORACLE_LEAD, quick=quick,
                                              overrides=tuple(overrides)), d, overwrite=True)
    rows.append(row(len(LADDER), f"the same with the true reaction fed {1e3 * ORACLE_LEAD:g} ms ahead "
                    "instead of the CTF (oracle)", d, out["termination"],
                    {"ctf_residual_rms_mNm": None, "tau_m_change_mNm": None, "ctf_residual_relative": None}))
    return rows
