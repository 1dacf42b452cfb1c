"""Is the oracle the limit? Variants of 6.5/oracle_preview flown side by side.

The report's oracle (``oracle.py``) feeds the first run's true reaction 45 ms ahead,
low-passed at 20 Hz. If another way of feeding the same truth did better, the oracle would
understate what feedforward can do. Flown here, from the same first run (6.5/ctf_l1_preview):

- the report's oracle (lead 45 ms, 20 Hz);
- iterated: each oracle fed the truth of the previous oracle's run, so that the feedforward is
  the reaction of an arm moving as it moves under that feedforward (the servos' compliance makes
  the reaction depend on the airframe's motion);
- the rotor lag inverted, (1 + 35 ms s), with only the path's delay as lead (10 ms);
- a 40 Hz low-pass instead of 20 Hz.

    python -m deltaquad.studies.stabilisation.oracle_check --out out/oracle_check [--quick]

prints one row per variant (peak and rms excited-axis error) and writes ``oracle_check.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from . import metrics as ch6_metrics
from . import oracle, runs

FIRST_KEY = "6.5/ctf_l1_preview"
ITERATIONS = 3


def check(out: Path, quick: bool = False) -> list[dict]:
    """Fly the first run and every variant under ``out``; one row per variant."""
    from deltaquad.sim.runner import run_scenario

    out = Path(out)
    run = runs.RUN_BY_KEY[FIRST_KEY]
    first = out / "first"
    runs.fly_run(run, first, quick=quick)
    rows = []

    def fly(name, src, **kw):
        d = out / name
        r = run_scenario(oracle.oracle_scenario(run, src, quick=quick, **kw), d, overwrite=True)
        m = ch6_metrics.run_metrics(run, d)
        rows.append({"variant": name, "termination": r["termination"], "lead_s": kw["lead"],
                     "peak_excited_axis_error_deg": m["peak_excited_axis_error_deg"],
                     "rms_excited_axis_error_deg": m["rms_excited_axis_error_deg"]})
        return d

    src = fly("oracle", first, lead=oracle.ORACLE_LEAD)
    for k in range(1, ITERATIONS + 1):
        src = fly(f"iterated_{k}", src, lead=oracle.ORACLE_LEAD)
    fly("lag_inverse", first, lead=0.010, lag_inverse=0.035)
    fly("cutoff_40Hz", first, lead=oracle.ORACLE_LEAD, cutoff_hz=40.0)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="directory for the runs and oracle_check.json")
    ap.add_argument("--quick", action="store_true", help="4 s experiments instead of 6 s (same peaks)")
    a = ap.parse_args(argv)
    rows = check(Path(a.out), a.quick)
    Path(a.out, "oracle_check.json").write_text(json.dumps(rows, indent=2))
    for r in rows:
        print(f"{r['variant']:14s} {r['termination']:10s} peak {r['peak_excited_axis_error_deg']:.4f} deg  "
              f"rms {r['rms_excited_axis_error_deg']:.4f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
