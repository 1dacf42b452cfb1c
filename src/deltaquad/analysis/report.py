"""A report a person can read: ``index.md`` with sections, figures and tables,
plus ``metrics.json``. Sections are added by the experiments as they finish;
the files are rewritten after each one, so an interrupted run leaves a valid
partial report."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "NaN"
        a = abs(v)
        return f"{v:.3g}" if (a >= 1e-3 and a < 1e5) or a == 0 else f"{v:.3e}"
    return str(v)


def markdown_table(rows: list[dict[str, Any]], columns: list[str] | None = None) -> str:
    """A GitHub-flavoured markdown table of ``rows`` (dicts), columns in order."""
    if not rows:
        return ""
    cols = columns or list(rows[0].keys())
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |")
    return "\n".join(out)


@dataclass
class Section:
    key: str
    title: str
    text: str = ""
    figures: list[str] = field(default_factory=list)  # file names relative to the report dir
    tables: list[str] = field(default_factory=list)   # markdown


@dataclass
class Report:
    """Accumulates sections and metrics; :meth:`write` (re)writes both files."""

    out_dir: Path
    title: str
    intro: str = ""
    sections: list[Section] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)

    def add(self, section: Section, metrics: dict[str, Any] | None = None) -> None:
        self.sections.append(section)
        if metrics:
            self.metrics.update(metrics)
        self.write()

    def write(self) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        lines = [f"# {self.title}", "", self.intro, ""]
        if self.sections:
            lines += ["Contents:", ""] + [f"- [{s.title}](#{s.key})" for s in self.sections] + [""]
        for s in self.sections:
            lines += [f'<a id="{s.key}"></a>', f"## {s.title}", "", s.text, ""]
            for t in s.tables:
                lines += [t, ""]
            for f in s.figures:
                if f.endswith(".svg"):
                    continue  # linked next to its PNG
                svg = f[:-4] + ".svg" if f.endswith(".png") else None
                link = f" ([SVG]({svg}))" if svg and svg in s.figures else ""
                lines += [f"![{f}]({f}){link}", ""]
        tmp = self.out_dir / "index.md.tmp"
        tmp.write_text("\n".join(lines))
        tmp.replace(self.out_dir / "index.md")
        tmpj = self.out_dir / "metrics.json.tmp"
        tmpj.write_text(json.dumps(self.metrics, indent=2, default=_json_default))
        tmpj.replace(self.out_dir / "metrics.json")


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
