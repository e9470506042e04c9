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


def _bar(name: str, enabled: bool) -> Any:
    """A tqdm progress line for one example (counts steps; nothing to keep in sync)."""
    from tqdm import tqdm

    return tqdm(
        total=None, desc=f"{name:<13}", unit=" step", disable=not enabled, file=sys.stderr, leave=True
    )


def _fmt(v: Any) -> str:
    from frachybrid._repr import fmt

    return fmt(v, 5)


def anchor(text: str) -> str:
    """An HTML id from a heading."""
    out = "".join(c if c.isalnum() else "-" for c in text.lower())
    return "-".join(p for p in out.split("-") if p)


def toc_html(
    entries: list[tuple[str, str]], subsections: dict[str, list[tuple[str, str]]] | None = None
) -> str:
    """A table of contents: (anchor, title) pairs, each with its subsections' (anchor, title) pairs."""
    subs = subsections or {}

    def item(a: str, t: str) -> str:
        inner = "".join(f"<li><a href='#{b}'>{html.escape(u)}</a></li>" for b, u in subs.get(a, []))
        return f"<li><a href='#{a}'>{html.escape(t)}</a>" + (f"<ul>{inner}</ul>" if inner else "") + "</li>"

    return f"<nav id='contents'><h2>Contents</h2><ul>{''.join(item(a, t) for a, t in entries)}</ul></nav>"


#: Resolution of the figures embedded in the HTML report (sharp at 2× zoom; the SVGs are files).
FIGURE_DPI = 200


def figure_html(stem: str, caption: str, b64: str) -> str:
    """An embedded PNG with its caption (the page is complete alone: no link to a sibling file)."""
    return (
        f"<figure id='fig-{stem}'><img alt='{html.escape(caption)}' src='data:image/png;base64,{b64}'>"
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 0.8em;line-height:1.4}"
    ".scroll{overflow-x:auto;max-width:100%}"
    "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #ccc;"
    "padding:3px 6px}th{background:#eee}img{max-width:100%;height:auto}"
    "td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}"
    "tr:target,h2:target,h3:target,figure:target{outline:3px solid #c60;background:#fff4e0}"
    "a.top{font-size:0.8em;float:right}pre{white-space:pre-wrap;word-break:break-word}"
    "p,li,figcaption,summary{overflow-wrap:anywhere}@media (max-width:600px){nav ul{columns:1}}"
    "td.status-match{background:#d8f0d8}td.status-close{background:#fff1c9}"
    "td.status-differs{background:#f7d4d4}td.status-computed{background:#e4ecf7}"
    "td.status-pass{background:#d8f0d8}td.status-FAIL{background:#f7d4d4}"
    "figcaption{font-size:0.85em;color:#444}nav ul{columns:2}"
    "pre{background:#f6f6f6;padding:0.6em;font-size:0.8em;overflow-x:auto}"
)


def page_html(title: str, body: str) -> str:
    """A whole self-contained page (no external URL)."""
    return (
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>{html.escape(title)}</title>"
        f"<style>{STYLE}</style></head><body>{body}</body></html>"
    )


def _md_cell(v: Any) -> str:
    return _fmt(v).replace("|", "\\|").replace("\n", " ")


def _table_md(tab: dict[str, Any]) -> str:
    cols = tab["columns"]
    lines = ["| " + " | ".join(_md_cell(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_md_cell(r[c]) for c in cols) + " |" for r in tab["rows"]]
    return "\n".join(lines)


def _cell(c: str, v: Any) -> str:
    if c == "status":
        return f"<td class='status-{html.escape(str(v))}'>{html.escape(_fmt(v))}</td>"
    if isinstance(v, (int, float)) and not isinstance(v, bool):  # right-aligned, tabular digits
        return f"<td class='num'>{html.escape(_fmt(v))}</td>"
    return f"<td>{html.escape(_fmt(v))}</td>"


def _table_html(tab: dict[str, Any], row_ids: list[str | None] | None = None) -> str:
    cols = tab["columns"]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    ids = row_ids or [None] * len(tab["rows"])
    body = "".join(
        (f"<tr id='{rid}'>" if rid else "<tr>") + "".join(_cell(c, r[c]) for c in cols) + "</tr>"
        for r, rid in zip(tab["rows"], ids, strict=True)
    )
    return f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>"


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
    command: str | None = None,
) -> dict[str, Any]:
    """Run the paper's examples and write the report into ``out``.

    Parameters
    ----------
    out : path
        Output folder (created).
    only : iterable of {"vehicle", "microactuator", "servo", "memory"}, optional
    formats : iterable of {"html", "md", "json"}
    fast : bool
        Coarser time steps (for tests); the settings in the report say which were used.
    progress : bool
        Progress bars on stderr (tqdm).
    command : str, optional
        The command line, recorded in the provenance.

    Returns
    -------
    dict
        The JSON document (also written as ``results.json`` when asked).
    """
    from frachybrid import __version__
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.plotting.text import save_figure
    from frachybrid.report.figures import CAPTIONS, example_figures
    from frachybrid.report.provenance import provenance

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
        bar = _bar(n, progress)

        def step(what: str, bar: Any = bar) -> None:
            bar.set_postfix_str(what[:50])
            bar.update(1)

        res = EXAMPLES[n].run(fast=fast, progress=step)
        results.append(res)
        files = []
        with detached_figures():
            figures = example_figures(res)
        for stem, fig in figures.items():
            buf = io.BytesIO()  # rendered first: a figure that cannot render writes no file
            fig.savefig(buf, format="png", dpi=FIGURE_DPI)
            save_figure(fig, outdir / f"{stem}.png", dpi=110)
            save_figure(fig, outdir / f"{stem}.svg")
            files.append((stem, CAPTIONS.get(stem, stem), base64.b64encode(buf.getvalue()).decode("ascii")))
        fig_files[n] = files
        bar.set_postfix_str(f"done in {res.elapsed:.1f} s")
        bar.close()
    doc = {
        "schema_version": SCHEMA_VERSION,
        "frachybrid_version": __version__,
        "python": platform.python_version(),
        "provenance": provenance(command),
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
                "figures": [{"file": f"{stem}.svg", "caption": cap} for stem, cap, _ in fig_files[r.name]],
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


_INTRO_HTML = (
    "Every number below is computed from the models stated in HosseinNia, Tejado and Vinagre, <em>Hybrid "
    "Systems and Control With Fractional Dynamics (II): Control</em>; nothing is tuned toward a printed value."
)
_INTRO_MD = (
    "Every number below is computed from the models stated in HosseinNia, Tejado and Vinagre, *Hybrid Systems "
    "and Control With Fractional Dynamics (II): Control*; nothing is tuned toward a printed value."
)


def _counts(results: list[ExampleResult]) -> dict[str, int]:
    n = {"match": 0, "close": 0, "differs": 0, "computed": 0}
    for r in results:
        for f in r.findings:
            n[f.status] = n.get(f.status, 0) + 1
    return n


def _summary_counts(results: list[ExampleResult]) -> str:
    n = _counts(results)
    return (
        f"{n['match']} match, {n['close']} close, {n['differs']} differ, "
        f"{n['computed']} computed without a printed value"
    )


def _finding_id(key: str) -> str:
    return "finding-" + anchor(key)


def _provenance_text(doc: dict[str, Any]) -> str:
    p = doc["provenance"]
    pk = ", ".join(f"{k} {v}" for k, v in p["packages"].items() if v)
    return (
        f"frachybrid {p['frachybrid']}, Python {p['python']}; {pk}; {p['date_utc']} UTC; "
        f"git commit {p['git_commit'] or 'unknown (not a git checkout)'}; command: {p['command'] or 'library call'}"
    )


def _markdown(
    results: list[ExampleResult], figs: dict[str, list[tuple[str, str, str]]], doc: dict[str, Any]
) -> str:
    parts = [
        f"# The paper reproduced (frachybrid {doc['frachybrid_version']})",
        "",
        _INTRO_MD,
        "",
        f"Rule: {RULE}",
        "",
        f"Summary: {_summary_counts(results)}. Total time {doc['elapsed_s']:.1f} s"
        + (" (fast settings)." if doc["fast"] else "."),
        "",
        f"Provenance: {_provenance_text(doc)}",
        "",
        "## Contents",
        "",
    ]
    parts += [f"- [{r.title}](#{anchor(r.title)})" for r in results] + [""]
    for r in results:
        parts += [f"## {r.title}", "", "### Findings", "", _table_md(_findings_rows(r)), ""]
        for k, t in r.tables.items():
            parts += [f"### {k}", "", _table_md(t), ""]
        if r.notes:
            parts += ["### Notes", ""] + [f"- {n}" for n in r.notes] + [""]
        parts += ["### Figures", ""]
        for stem, caption, _ in figs[r.name]:
            parts += [f"![{caption}]({stem}.png)", "", f"*{caption}* ([SVG]({stem}.svg))", ""]
        parts += ["### Settings", "", "```", json.dumps(r.settings, indent=2, ensure_ascii=False), "```", ""]
    return "\n".join(parts)


def _html(
    results: list[ExampleResult], figs: dict[str, list[tuple[str, str, str]]], doc: dict[str, Any]
) -> str:
    n = _counts(results)
    differs = [(f.key, f.quantity) for r in results for f in r.findings if f.status == "differs"]
    links = "".join(f"<li><a href='#{_finding_id(k)}'>{html.escape(q)}</a></li>" for k, q in differs)
    subsections = {
        anchor(r.title): [
            (anchor(f"{r.title} {k}"), k)
            for k in ("findings", *r.tables, "notes", "figures", "settings")
            if k not in ("notes",) or r.notes
        ]
        for r in results
    }
    parts = [
        f"<h1 id='top'>The paper reproduced (frachybrid {html.escape(doc['frachybrid_version'])})</h1>",
        f"<p>{_INTRO_HTML}</p>",
        f"<p><b>Rule:</b> {html.escape(RULE)}</p>",
        f"<p id='summary'><b>Summary:</b> {n['match']} match, {n['close']} close, "
        f"<a href='#differs-list'>{n['differs']} differ</a>, {n['computed']} computed without a printed value. "
        f"Total time {doc['elapsed_s']:.1f} s{' (fast settings)' if doc['fast'] else ''}.</p>",
        f"<details id='differs-list'><summary>the {n['differs']} rows that differ</summary><ul>{links}</ul></details>",
        f"<p><b>Provenance:</b> {html.escape(_provenance_text(doc))}</p>",
        "<p>Figures are embedded at " + str(FIGURE_DPI) + " dpi; each is also written as an SVG file next to "
        "this page.</p>",
        toc_html([(anchor(r.title), r.title) for r in results], subsections),
    ]
    top = "<a class='top' href='#top'>back to top</a>"

    def h3(r: ExampleResult, key: str, title: str) -> str:
        return f"<h3 id='{anchor(f'{r.title} {key}')}'>{html.escape(title)}</h3>"

    for r in results:
        rows = _findings_rows(r)
        ids: list[str | None] = [_finding_id(f.key) for f in r.findings]
        parts.append(
            f"<h2 id='{anchor(r.title)}'>{html.escape(r.title)}</h2>{h3(r, 'findings', 'Findings')}"
            f"{_table_html(rows, ids)}"
        )
        for k, t in r.tables.items():
            parts.append(f"{h3(r, k, k)}{_table_html(t)}")
        if r.notes:
            parts.append(
                h3(r, "notes", "Notes")
                + "<ul>"
                + "".join(f"<li>{html.escape(x)}</li>" for x in r.notes)
                + "</ul>"
            )
        parts.append(h3(r, "figures", "Figures"))
        for stem, caption, b64 in figs[r.name]:
            parts.append(figure_html(stem, caption, b64))
        parts.append(
            f"{h3(r, 'settings', 'Settings')}<pre>{html.escape(json.dumps(r.settings, indent=2, ensure_ascii=False))}"
            f"</pre>{top}"
        )
    return page_html("frachybrid report", "".join(parts))
