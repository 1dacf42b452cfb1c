"""The campaign's results on disk: one Parquet file per run, ``DIR/runs/<run_id>.parquet``
(one row), written atomically (a temporary file in the same folder, flushed to disk,
then renamed over the final name), so a file that exists is a finished run and a
campaign killed at any instant leaves only whole rows and stray temporary files (removed
on the next start). ``DIR/results.parquet`` is the table of the spec's runs, sorted by
run id, rebuilt from the run files at the end of every campaign.
"""

from __future__ import annotations

import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

TMP_SUFFIX = ".tmp"


class Store:
    def __init__(self, out: str | Path):
        self.out = Path(out)
        self.runs_dir = self.out / "runs"
        self.runs_dir.mkdir(parents=True, exist_ok=True)

    def path(self, run_id: str) -> Path:
        return self.runs_dir / f"{run_id}.parquet"

    def done(self) -> set[str]:
        """Run ids with a finished row on disk."""
        return {p.name[:-len(".parquet")] for p in self.runs_dir.glob("*.parquet")}

    def remove_stray_temporaries(self) -> int:
        """Delete temporary files a killed campaign left behind; how many."""
        n = 0
        for p in list(self.runs_dir.glob(f".*{TMP_SUFFIX}")) + list(self.out.glob(f".*{TMP_SUFFIX}")):
            pid = p.name[:-len(TMP_SUFFIX)].rsplit(".", 1)[-1]
            if pid.isdigit() and int(pid) != os.getpid() and _alive(int(pid)):
                continue  # another campaign writing into the same folder right now
            p.unlink(missing_ok=True)
            n += 1
        return n

    def write(self, row: dict) -> Path:
        """Write one run's row atomically under its run id."""
        table = pa.Table.from_pylist([row])
        final = self.path(row["run_id"])
        _atomic_write_table(table, final)
        return final

    def read(self, run_ids: list[str]) -> pa.Table:
        """The rows of ``run_ids`` (each must be on disk), sorted by run id; columns are
        the union over the rows (a failed run's metrics are null)."""
        tables = [pq.read_table(self.path(r)) for r in sorted(run_ids)]
        if not tables:
            return pa.table({})
        return pa.concat_tables(tables, promote_options="permissive")

    def write_results(self, table: pa.Table) -> Path:
        """Write the campaign's table, ``DIR/results.parquet`` (atomically)."""
        path = self.out / "results.parquet"
        _atomic_write_table(table, path)
        return path


def _atomic_write_table(table: pa.Table, final: Path) -> None:
    tmp = final.parent / f".{final.name}.{os.getpid()}{TMP_SUFFIX}"
    with open(tmp, "wb") as f:
        pq.write_table(table, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, final)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
