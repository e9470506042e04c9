"""The report of one scenario (``frachybrid report S.toml``): analyses, specs, simulation, figures.

Same style as the paper report of ``frachybrid reproduce``: a self-contained ``report.html``
(figures embedded, no external URL), ``report.md`` with the figures as files, ``results.json``.
"""

from __future__ import annotations

import base64
import html
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from frachybrid.errors import ReportError
from frachybrid.report import build as rb
from frachybrid.report.provenance import provenance

__all__ = ["scenario_report"]


def _figures(s: Any, sim_result: Any) -> list[tuple[str, str, Any]]:
    from frachybrid.frequency.margins import margins
    from frachybrid.frequency.response import bode
    from frachybrid.plotting.text import literal
    from frachybrid.scenario import build
    from frachybrid.scenario.schema import RESET_KINDS

    figs: list[tuple[str, str, Any]] = []
    if s.controller.kind not in RESET_KINDS:
        K = build.build_controller(s.controller)
        fig: Any = None
        for i, g in enumerate(build.build_plants(s.plant)):
            L = K * g
            fig = bode(L).plot(label=f"K·G{i + 1}", fig=fig, margins=margins(L))
        fig.suptitle(f"{literal(s.name)}: open loop per subsystem", fontsize=9)
        figs.append(("bode", "Open-loop Bode diagram of K·G_i for every subsystem, margins marked.", fig))
    if sim_result is not None:
        y = s.units.output or "output y"
        u = s.units.control or "control u"
        fig = sim_result.plot(y_label=y, u_label=u, label=s.name)
        fig.suptitle(f"{literal(s.name)}: closed-loop response", fontsize=9)
        figs.append(
            (
                "response",
                "Closed-loop response: output and reference (top), control with reset instants as dots "
                "(bottom); switches as grey vertical lines.",
                fig,
            )
        )
    return figs


def scenario_report(
    s: Any, out: str | Path, formats: list[str] | None = None, command: str | None = None
) -> dict[str, Any]:
    """Analyse (and simulate, when the scenario has a ``[simulation]``) and write the report.

    Parameters
    ----------
    s : Scenario
    out : path
        Output folder (created).
    formats : list of {"html", "md", "json"}
    command : str, optional
        Recorded in the provenance.

    Returns
    -------
    dict
        The JSON document.
    """
    from frachybrid.scenario import dump
    from frachybrid.scenario.run import analysis_document
    from frachybrid.scenario.study import Study

    fmts = list(rb.FORMATS) if formats is None else formats
    for f in fmts:
        if f not in rb.FORMATS:
            raise ReportError(f"unknown format {f!r}; valid: {', '.join(rb.FORMATS)}")
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    study = Study(s)
    analyses = study.analyze()
    tables, skipped = _analysis_tables(analyses)
    tables.update(_spec_tables(study))
    sim = study.simulate() if s.simulation is not None else None
    summary = None if sim is None else sim.to_dict()
    if sim is not None:
        tables["simulation metrics"] = _metrics_table(sim)
    figs = _rendered_figures(s, None if sim is None else sim.result, outdir)
    doc = {
        "schema_version": rb.SCHEMA_VERSION,
        "scenario": s.name,
        "description": s.description,
        "provenance": provenance(command),
        "analyses": analysis_document(study, analyses),
        "simulation": summary,
        "tables": {
            k: {
                "columns": v["columns"],
                "rows": [{c: rb._json(r[c]) for c in v["columns"]} for r in v["rows"]],
            }
            for k, v in tables.items()
        },
        "skipped": skipped,
        "figures": [f"{stem}.svg" for stem, _, _ in figs],
    }
    page = _Page(s.name, s.description, tables, skipped, figs, dump(s), doc["provenance"])
    if "json" in fmts:
        (outdir / "results.json").write_text(json.dumps(doc, indent=2, ensure_ascii=False), encoding="utf-8")
    if "md" in fmts:
        (outdir / "report.md").write_text(page.markdown(), encoding="utf-8")
    if "html" in fmts:
        (outdir / "report.html").write_text(page.html(), encoding="utf-8")
    return doc


def _analysis_tables(analyses: dict[str, Any]) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """The analyses (:class:`~frachybrid.scenario.analyses.Analysis`) as tables, and the reason of
    each one skipped."""
    tables: dict[str, dict[str, Any]] = {}
    skipped: dict[str, str] = {}
    from frachybrid.scenario.study import clean

    for key, analysis in analyses.items():
        table = clean(analysis.table())  # undefined values (NaN) as None, as in results.json
        if table is None:
            skipped[key] = analysis.skipped
        else:
            tables[key.replace("_", " ")] = table
    return tables, skipped


def _spec_tables(study: Any) -> dict[str, dict[str, Any]]:
    """The scenario's specs evaluated on its own (linear) controller."""
    if not study.scenario.specs or study.is_reset:
        return {}
    rows = study.specs().rows()
    return {"specs (this controller)": {"columns": list(rows[0]), "rows": rows}}


def _metrics_table(sim: Any) -> dict[str, Any]:
    """The simulation's metrics (:class:`~frachybrid.scenario.study.SimulationReport`) as a table."""
    summary = sim.summary
    m = summary["metrics"]
    return {
        "columns": ["metric", "value"],
        "rows": [
            {"metric": k, "value": "not reached" if v is None else v}
            for k, v in m.items()
            if k != "limit_cycle"
        ]
        + [
            {"metric": "limit cycle", "value": bool(m["limit_cycle"].get("detected"))},
            {"metric": "resets", "value": len(summary["reset_times"])},
            {"metric": "switches", "value": len(summary["switch_times"])},
        ],
    }


def _rendered_figures(s: Any, sim: Any, outdir: Path) -> list[tuple[str, str, str]]:
    """Each figure written as PNG and SVG; ``(stem, caption, base64 PNG)``."""
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.plotting.text import save_figure

    figs = []
    with detached_figures():
        for stem, caption, fig in _figures(s, sim):
            buf = io.BytesIO()  # rendered first: a figure that cannot render writes no file
            fig.savefig(buf, format="png", dpi=110)
            save_figure(fig, outdir / f"{stem}.png", dpi=110)
            save_figure(fig, outdir / f"{stem}.svg")
            figs.append((stem, caption, base64.b64encode(buf.getvalue()).decode("ascii")))
    return figs


@dataclass(frozen=True)
class _Page:
    """The report's content, written as Markdown or HTML."""

    name: str
    description: str
    tables: dict[str, dict[str, Any]]
    skipped: dict[str, str]
    figs: list[tuple[str, str, str]]
    toml_text: str
    provenance: dict[str, Any]

    def markdown(self) -> str:
        parts = [f"# Scenario {self.name}", "", self.description, ""]
        for k, t in self.tables.items():
            parts += [f"## {k}", "", rb._table_md(t), ""]
        for k, why in self.skipped.items():
            parts += [f"- {k.replace('_', ' ')} skipped: {why}"]
        parts += ["", "## Figures", ""]
        for stem, caption, _ in self.figs:
            parts += [f"![{caption}]({stem}.png)", "", f"*{caption}* ([SVG]({stem}.svg))", ""]
        parts += ["## Scenario", "", "```toml", self.toml_text, "```", ""]
        parts += ["## Provenance", "", "```json", json.dumps(self.provenance, indent=2), "```", ""]
        return "\n".join(parts)

    def html(self) -> str:
        sections = list(self.tables) + (["figures"] if self.figs else []) + ["scenario", "provenance"]
        body = [
            f"<h1>Scenario {html.escape(self.name)}</h1><p>{html.escape(self.description)}</p>",
            rb.toc_html([(rb.anchor(k), k) for k in sections]),
        ]
        for k, t in self.tables.items():
            body.append(f"<h2 id='{rb.anchor(k)}'>{html.escape(k)}</h2>{rb._table_html(t)}")
        if self.skipped:
            items = "".join(
                f"<li>{html.escape(k.replace('_', ' '))} skipped: {html.escape(w)}</li>"
                for k, w in self.skipped.items()
            )
            body.append(f"<ul>{items}</ul>")
        if self.figs:
            body.append("<h2 id='figures'>figures</h2>")
            body += [rb.figure_html(stem, caption, b64) for stem, caption, b64 in self.figs]
        body.append(f"<h2 id='scenario'>scenario</h2><pre>{html.escape(self.toml_text)}</pre>")
        prov = html.escape(json.dumps(self.provenance, indent=2))
        body.append(f"<h2 id='provenance'>provenance</h2><pre>{prov}</pre>")
        return rb.page_html(f"frachybrid scenario {self.name}", "".join(body))
