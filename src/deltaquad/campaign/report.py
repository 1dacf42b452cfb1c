"""The campaign report beside the table: robustness maps (PNG and SVG in ``figures/``) and
``index.md`` (counts, each map with its numbers, the failed runs).

A map shows one metric over one axis (a line per percentile) or two axes (a heatmap per
percentile), the percentiles taken over the runs that share a cell (seeds, random draws,
axes not on the map). A boolean metric (``success``) is shown as its rate over every run
of the cell, failed runs counted as failures; other metrics use the runs that flew
(status ``ok``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa

from .spec import CampaignSpec, MapSpec


def _label(v) -> str:
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_label(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _order(values: list, hint: list | None = None) -> list:
    """Distinct values: in the order of ``hint`` (the spec's grid values) where given,
    else numbers ascending and others in first-seen order."""
    keys, out = set(), []
    for v in list(hint or []) + list(values):
        k = json.dumps(v, sort_keys=True)
        if k not in keys:
            keys.add(k)
            out.append(v)
    present = {json.dumps(v, sort_keys=True) for v in values}
    out = [v for v in out if json.dumps(v, sort_keys=True) in present]
    if not hint and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in out):
        out.sort()
    return out


class MapError(ValueError):
    """A map's metric is not a numeric or boolean column of the table."""


def numeric_columns(table: pa.Table) -> list[str]:
    return [f.name for f in table.schema if pa.types.is_integer(f.type) or pa.types.is_floating(f.type)
            or pa.types.is_boolean(f.type)]


def cells(table: pa.Table, m: MapSpec, order: dict | None = None) -> tuple[list, list, dict]:
    """(x values, y values, {(ix, iy): values of the metric}); y = [None] without y. For
    a boolean metric the values are 0/1 over every run, else the metric over the runs
    with status ok. ``order``: axis -> values in the order to show them (the spec's grid)."""
    order = order or {}
    cols = table.column_names
    if m.metric not in cols:
        raise MapError(f"no run has the metric `{m.metric}` (every run failed, or it is not a column; numeric "
                       f"columns: {', '.join(numeric_columns(table))})")
    typ = table.schema.field(m.metric).type
    if not (pa.types.is_integer(typ) or pa.types.is_floating(typ) or pa.types.is_boolean(typ)):
        raise MapError(f"`{m.metric}` is not a number or a boolean (a {typ}); numeric columns: "
                       f"{', '.join(numeric_columns(table))}")
    xs = table.column(m.x).to_pylist()
    ys = table.column(m.y).to_pylist() if m.y else [None] * table.num_rows
    vals = table.column(m.metric).to_pylist()
    status = table.column("status").to_pylist()
    boolean = pa.types.is_boolean(table.schema.field(m.metric).type)
    xo, yo = _order(xs, order.get(m.x)), _order(ys, order.get(m.y) if m.y else None)
    xi = {json.dumps(v, sort_keys=True): i for i, v in enumerate(xo)}
    yi = {json.dumps(v, sort_keys=True): i for i, v in enumerate(yo)}
    out: dict = {}
    for x, y, v, s in zip(xs, ys, vals, status):
        if boolean:
            v = 1.0 if v else 0.0
        elif s != "ok" or v is None or not math.isfinite(float(v)):
            continue
        out.setdefault((xi[json.dumps(x, sort_keys=True)], yi[json.dumps(y, sort_keys=True)]), []).append(float(v))
    return xo, yo, out


def _stats(m: MapSpec, boolean: bool) -> list[tuple[str, object]]:
    if boolean:
        return [("rate", lambda v: float(np.mean(v)))]
    return [(f"p{q:g}", (lambda q: lambda v: float(np.percentile(v, q)))(q)) for q in m.percentiles]


def _slug(m: MapSpec) -> str:
    s = f"{m.metric}__{m.x}" + (f"__{m.y}" if m.y else "")
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in s)


def plot_map(table: pa.Table, m: MapSpec, out_dir: Path, order: dict | None = None) -> tuple[list[Path], str]:
    """Draw map ``m``; (figure files, its markdown table)."""
    import matplotlib.pyplot as plt  # the backend is the caller's (the CLI picks Agg)

    boolean = pa.types.is_boolean(table.schema.field(m.metric).type)
    xo, yo, cell = cells(table, m, order)
    stats = _stats(m, boolean)
    what = "rate" if boolean else m.metric
    title = m.title or (f"{m.metric} over {m.x}" + (f" x {m.y}" if m.y else ""))
    grids = []
    for name, f in stats:
        g = np.full((len(yo), len(xo)), np.nan)
        for (i, j), v in cell.items():
            g[j, i] = f(v)
        grids.append((name, g))
    counts = np.zeros((len(yo), len(xo)), int)
    for (i, j), v in cell.items():
        counts[j, i] = len(v)
    xl, yl = [_label(v) for v in xo], [_label(v) for v in yo]
    if m.y:
        fig, axs = plt.subplots(1, len(grids), figsize=(1.2 + 0.9 * len(xo) * len(grids) + 1.5 * len(grids),
                                                       1.2 + 0.55 * len(yo) + 0.8), squeeze=False,
                                layout="constrained")
        finite = np.concatenate([g[np.isfinite(g)] for _, g in grids]) if grids else np.array([])
        vmin, vmax = (0.0, 1.0) if boolean else ((finite.min(), finite.max()) if finite.size else (0.0, 1.0))
        for ax, (name, g) in zip(axs[0], grids):
            im = ax.imshow(g, origin="lower", aspect="auto", vmin=vmin, vmax=vmax,
                           cmap="RdYlGn" if boolean else "viridis")
            for j in range(len(yo)):
                for i in range(len(xo)):
                    if np.isfinite(g[j, i]):
                        ax.text(i, j, f"{g[j, i]:.3g}", ha="center", va="center", fontsize=7,
                                color="black" if boolean or g[j, i] > (vmin + vmax) / 2 else "white")
            ax.set_xticks(range(len(xo)), xl, rotation=45 if len(xo) > 6 else 0, fontsize=8)
            ax.set_yticks(range(len(yo)), yl, fontsize=8)
            ax.set_xlabel(m.x)
            ax.set_title(name, fontsize=9)
        axs[0][0].set_ylabel(m.y)
        fig.colorbar(im, ax=axs[0].tolist(), label=what, shrink=0.9)
    else:
        fig, ax = plt.subplots(figsize=(6.0, 3.6), layout="constrained")
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xo)
        xpos = np.asarray(xo, float) if numeric else np.arange(len(xo))
        for name, g in grids:
            ax.plot(xpos, g[0], marker="o", label=name)
        if not numeric:
            ax.set_xticks(xpos, xl)
        ax.set_xlabel(m.x)
        ax.set_ylabel(what)
        if boolean:
            ax.set_ylim(-0.05, 1.05)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for ext in ("png", "svg"):
        p = out_dir / f"{_slug(m)}.{ext}"
        fig.savefig(p, dpi=120, metadata={"Date": None} if ext == "svg" else None)
        files.append(p)
    plt.close(fig)
    # markdown: one row per (y, x) cell
    head = ([m.y] if m.y else []) + [m.x, "runs"] + [n for n, _ in grids]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for j in range(len(yo)):
        for i in range(len(xo)):
            vals = [f"{g[j, i]:.4g}" if np.isfinite(g[j, i]) else "-" for _, g in grids]
            lines.append("| " + " | ".join(([yl[j]] if m.y else []) + [xl[i], str(counts[j, i])] + vals) + " |")
    return files, "\n".join(lines)


def write_report(table: pa.Table, spec: CampaignSpec, out: Path) -> Path:
    """``out``/index.md and ``out``/figures/*; the index's path."""
    n = table.num_rows
    status = table.column("status").to_pylist() if n else []
    success = table.column("success").to_pylist() if n else []
    failed = [i for i, s in enumerate(status) if s != "ok"]
    wall = [w for w in (table.column("wall_time_s").to_pylist() if n else []) if w is not None and math.isfinite(w)]
    term = table.column("termination").to_pylist() if "termination" in table.column_names else [None] * n
    lines = [f"# Campaign {spec.name}", ""]
    if spec.description:
        lines += [spec.description, ""]
    axes = ", ".join(f"{a} ({len(v)} values)" for a, v in spec.grid.items())
    samp = ", ".join(f"{a} ~ {d[0]}{d[1]}" for a, d in spec.sample.items())
    lines += [f"Base scenario `{spec.scenario.name}`; grid: {axes or '-'}; sampled ({spec.sample_count} draws, "
              f"seed {spec.sample_seed}): {samp or '-'}; fixed: {', '.join(f'`{s}`' for s in spec.fixed) or '-'}.",
              "",
              f"- runs: {n}; flew (status ok): {n - len(failed)}; failed (raised): {len(failed)}",
              f"- terminations: " + (", ".join(f"{t} {term.count(t)}" for t in sorted({t for t in term if t}))
                                      or "-"),
              f"- success (completed" + "".join(f", {k} <= {v:g}" for k, v in spec.success.items())
              + f"): {sum(bool(s) for s in success)} of {n}",
              f"- wall time per run: median {np.median(wall):.2f} s, sum {sum(wall):.1f} s" if wall else
              "- wall time per run: -",
              "", "Table: `results.parquet` (one row per run; `runs/` holds each run's row).", ""]
    for m in spec.maps:
        lines.append(f"## {m.title or m.metric + ' over ' + m.x + (' x ' + m.y if m.y else '')}")
        lines.append("")
        try:
            files, md = plot_map(table, m, out / "figures", spec.grid)
        except MapError as e:
            lines += [f"No map: {e}.", ""]
            continue
        png = files[0].relative_to(out)
        svg = files[1].relative_to(out)
        lines += [f"![{m.metric}]({png.as_posix()})", "", f"[SVG]({svg.as_posix()})", "", md, ""]
    if failed:
        lines += ["## Failed runs", "", "| run_id | error (last line) |", "|---|---|"]
        errs = table.column("error").to_pylist()
        ids = table.column("run_id").to_pylist()
        for i in failed[:50]:
            last = (errs[i] or "").strip().splitlines()[-1:] or [""]
            lines.append(f"| {ids[i]} | {last[0].replace('|', '/')} |")
        if len(failed) > 50:
            lines.append(f"| ... | {len(failed) - 50} more in results.parquet |")
        lines.append("")
    p = out / "index.md"
    p.write_text("\n".join(lines))
    return p
