"""Run the examples and write the report: ``report.html`` (self-contained), ``report.md``, ``results.json``, figures."""

from __future__ import annotations

import base64
import html
import io
import json
import math
import platform
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from frachybrid.errors import ReportError
from frachybrid.report.compare import RULE
from frachybrid.report.examples import EXAMPLES, ExampleResult

__all__ = ["FORMATS", "SCHEMA_VERSION", "reproduce"]

FORMATS = ("html", "md", "json")
SCHEMA_VERSION = 2


class _Bar:
    """A one-line text progress bar on stderr."""

    def __init__(self, name: str, steps: int) -> None:
        self.name, self.steps, self.k = name, steps, 0

    def __call__(self, what: str) -> None:
        self.k += 1
        done = min(self.k, self.steps)
        bar = "#" * done + "." * (self.steps - done)
        sys.stderr.write(f"\r[{self.name:<13}] [{bar}] {what[:50]:<50}")
        sys.stderr.flush()

    def close(self, elapsed: float) -> None:
        sys.stderr.write(f"\r[{self.name:<13}] [{'#' * self.steps}] done in {elapsed:.1f} s{' ' * 40}\n")


_STEPS = {"vehicle": 4, "microactuator": 8, "servo": 5}


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.5g}"
    return str(v)


def _md_cell(v: Any) -> str:
    return _fmt(v).replace("|", "\\|").replace("\n", " ")


def _table_md(tab: dict[str, Any]) -> str:
    cols = tab["columns"]
    lines = ["| " + " | ".join(_md_cell(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_md_cell(r[c]) for c in cols) + " |" for r in tab["rows"]]
    return "\n".join(lines)


def _table_html(tab: dict[str, Any]) -> str:
    cols = tab["columns"]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(r[c]))}</td>" for c in cols) + "</tr>" for r in tab["rows"]
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _tolerance_text(f: Any) -> str:
    if f.status == "close" and f.rel_tolerance is not None:
        return f"±{f.rel_tolerance:.1%} (relative)"
    if f.tolerance is not None:
        return f"±{f.tolerance:.3g}"
    return "—"


def _findings_rows(res: ExampleResult) -> dict[str, Any]:
    return {
        "columns": ["quantity", "computed", "paper", "unit", "tolerance", "status", "reason"],
        "rows": [
            {
                "quantity": f.quantity,
                "computed": f.computed,
                "paper": "—" if f.paper is None else f.paper,
                "unit": f.unit,
                "tolerance": _tolerance_text(f),
                "status": f.status,
                "reason": f.reason,
            }
            for f in res.findings
        ],
    }


def reproduce(
    out: str | Path = "frachybrid-report",
    only: Iterable[str] | None = None,
    formats: Iterable[str] = FORMATS,
    fast: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the paper's examples and write the report into ``out``.

    Parameters
    ----------
    out : path
        Output folder (created).
    only : iterable of {"vehicle", "microactuator", "servo"}, optional
    formats : iterable of {"html", "md", "json"}
    fast : bool
        Coarser time steps (for tests); the settings in the report say which were used.
    progress : bool
        Progress bars on stderr.

    Returns
    -------
    dict
        The JSON document (also written as ``results.json`` when asked).
    """
    from frachybrid import __version__
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.report.figures import example_figures

    names = list(EXAMPLES) if only is None else list(only)
    for n in names:
        if n not in EXAMPLES:
            raise ReportError(f"unknown example {n!r}; valid: {', '.join(EXAMPLES)}")
    fmts = list(formats)
    for f in fmts:
        if f not in FORMATS:
            raise ReportError(f"unknown format {f!r}; valid: {', '.join(FORMATS)}")
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    results: list[ExampleResult] = []
    fig_files: dict[str, list[tuple[str, str, str]]] = {}
    for n in names:
        bar = _Bar(n, _STEPS[n]) if progress else None
        res = EXAMPLES[n](fast=fast, progress=bar if bar is not None else (lambda _s: None))
        results.append(res)
        files = []
        with detached_figures():
            figures = example_figures(res)
        for stem, fig in figures.items():
            png = outdir / f"{stem}.png"
            fig.savefig(png, dpi=110)
            fig.savefig(outdir / f"{stem}.svg")
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=110)
            files.append((stem, png.name, base64.b64encode(buf.getvalue()).decode("ascii")))
        fig_files[n] = files
        if bar is not None:
            bar.close(res.elapsed)
    doc = {
        "schema_version": SCHEMA_VERSION,
        "frachybrid_version": __version__,
        "python": platform.python_version(),
        "fast": fast,
        "elapsed_s": time.perf_counter() - t_start,
        "rule": RULE,
        "examples": [
            {
                "name": r.name,
                "title": r.title,
                "elapsed_s": r.elapsed,
                "settings": r.settings,
                "notes": r.notes,
                "findings": [f.as_dict() for f in r.findings],
                "tables": {
                    k: {
                        "columns": v["columns"],
                        "rows": [{c: _json(row[c]) for c in v["columns"]} for row in v["rows"]],
                    }
                    for k, v in r.tables.items()
                },
                "figures": [png for _, png, _ in fig_files[r.name]],
            }
            for r in results
        ],
    }
    if "json" in fmts:
        (outdir / "results.json").write_text(json.dumps(doc, indent=2, ensure_ascii=False))
    if "md" in fmts:
        (outdir / "report.md").write_text(_markdown(results, fig_files, doc))
    if "html" in fmts:
        (outdir / "report.html").write_text(_html(results, fig_files, doc))
    return doc


def _json(v: Any) -> Any:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, (int, float)):
        return float(v) if math.isfinite(float(v)) else str(v)
    return str(v)


_INTRO = (
    "Every number below is computed from the models stated in HosseinNia, Tejado and Vinagre, *Hybrid Systems "
    "and Control With Fractional Dynamics (II): Control*; nothing is tuned toward a printed value."
)


def _summary_counts(results: list[ExampleResult]) -> str:
    n = {"match": 0, "close": 0, "differs": 0, "computed": 0}
    for r in results:
        for f in r.findings:
            n[f.status] = n.get(f.status, 0) + 1
    return (
        f"{n['match']} match, {n['close']} close, {n['differs']} differ, "
        f"{n['computed']} computed without a printed value"
    )


def _markdown(
    results: list[ExampleResult], figs: dict[str, list[tuple[str, str, str]]], doc: dict[str, Any]
) -> str:
    parts = [
        f"# The paper reproduced (frachybrid {doc['frachybrid_version']})",
        "",
        _INTRO,
        "",
        f"Rule: {RULE}",
        "",
        f"Summary: {_summary_counts(results)}. Total time {doc['elapsed_s']:.1f} s"
        + (" (fast settings)." if doc["fast"] else "."),
        "",
    ]
    for r in results:
        parts += [f"## {r.title}", "", "### Findings", "", _table_md(_findings_rows(r)), ""]
        for k, t in r.tables.items():
            parts += [f"### {k}", "", _table_md(t), ""]
        if r.notes:
            parts += ["### Notes", ""] + [f"- {n}" for n in r.notes] + [""]
        parts += ["### Figures", ""] + [f"![{stem}]({png})" for stem, png, _ in figs[r.name]] + [""]
        parts += ["### Settings", "", "```", json.dumps(r.settings, indent=2, ensure_ascii=False), "```", ""]
    return "\n".join(parts)


def _html(
    results: list[ExampleResult], figs: dict[str, list[tuple[str, str, str]]], doc: dict[str, Any]
) -> str:
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #ccc;"
        "padding:3px 6px}th{background:#eee}td:nth-child(5){font-weight:bold}img{max-width:100%}"
        "pre{background:#f6f6f6;padding:0.6em;font-size:0.8em}"
    )
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>frachybrid report</title><style>{style}</style>"
        "</head><body>",
        f"<h1>The paper reproduced (frachybrid {html.escape(doc['frachybrid_version'])})</h1>",
        f"<p>{html.escape(_INTRO)}</p>",
        f"<p><b>Rule:</b> {html.escape(RULE)}</p>",
        f"<p><b>Summary:</b> {html.escape(_summary_counts(results))}. Total time {doc['elapsed_s']:.1f} s.</p>",
    ]
    for r in results:
        parts.append(f"<h2>{html.escape(r.title)}</h2><h3>Findings</h3>{_table_html(_findings_rows(r))}")
        for k, t in r.tables.items():
            parts.append(f"<h3>{html.escape(k)}</h3>{_table_html(t)}")
        if r.notes:
            parts.append(
                "<h3>Notes</h3><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in r.notes) + "</ul>"
            )
        parts.append("<h3>Figures</h3>")
        for stem, _png, b64 in figs[r.name]:
            parts.append(
                f"<figure><img alt='{stem}' src='data:image/png;base64,{b64}'><figcaption>{stem}"
                "</figcaption></figure>"
            )
        parts.append(
            f"<h3>Settings</h3><pre>{html.escape(json.dumps(r.settings, indent=2, ensure_ascii=False))}</pre>"
        )
    parts.append("</body></html>")
    return "".join(parts)
