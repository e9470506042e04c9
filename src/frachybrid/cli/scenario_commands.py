"""The scenario commands: ``simulate``, ``tune``, ``analyze``, ``report``, ``scenarios``, ``schema``.

Each takes a scenario file (``.toml`` or ``.json``) or a shipped scenario's name.  ``--json``
prints one JSON object on stdout; errors are one line on stderr (see :func:`frachybrid.cli.main`).
Exit codes: 0 ok, 1 ran but a spec is unmet or the run failed (stopped as diverged, or its output grew:
see ``SimulationResult.growth``; some sweep cases failed), 2 usage or bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_commands"]


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=False))


def _num(v: Any, digits: int = 5) -> str:
    from frachybrid._repr import fmt

    return "—" if v is None else fmt(v, digits)


def _load(name: str) -> Any:
    from frachybrid.scenario import load

    return load(name)


def _on_scenario(cmd: Any) -> Any:
    """Run a scenario command so that an error met while building or running the scenario's loop
    (a model the simulator cannot realise, a parameter out of its domain) names the file, as the
    schema's errors do: ``FILE: field: message``."""
    import functools

    from frachybrid.errors import FrachybridError, ScenarioError

    @functools.wraps(cmd)
    def run(args: argparse.Namespace) -> int:
        try:
            return int(cmd(args))
        except ScenarioError:
            raise
        except FrachybridError as exc:
            raise ScenarioError(str(args.scenario), [" ".join(str(exc).split())]) from None

    return run


def _progress(args: argparse.Namespace, desc: str) -> Any:
    """A tqdm spinner on stderr, only when stderr is a terminal and not ``--quiet``."""
    from tqdm import tqdm

    return tqdm(
        total=None, desc=desc, disable=args.quiet or not sys.stderr.isatty(), leave=False, file=sys.stderr
    )


# ----------------------------------------------------------------------------- simulate
METRIC_LABELS = {
    "ise": ("ISE", "s"),
    "iae": ("IAE", "s"),
    "itae": ("ITAE", "s²"),
    "max_u": ("max |u|", ""),
    "overshoot_pct": ("overshoot", "%"),
    "rise_time": ("rise time", "s"),
    "first_reach_time": ("first reach", "s"),
    "max_deviation_pct": ("max deviation", "%"),
    "settling_time": ("settling time (2 %)", "s"),
    "steady_state_error": ("steady-state error", ""),
}


@_on_scenario
def _cmd_simulate(args: argparse.Namespace) -> int:
    from frachybrid.scenario import run

    s = _load(args.scenario)
    with _progress(args, f"simulating {s.name}"):
        result, summary = run.simulate(s, sampled=args.sampled)
    if args.csv:
        result.to_pandas().to_csv(args.csv)
    if args.plot:
        _save_plot(result, args.plot, s)
    if args.json:
        _print_json(summary)
    else:
        st = summary["settings"]
        print(
            f"scenario {s.name}: {st['steps']} steps of {st['dt']:g} s, "
            f"memory {st['memory']}, method {st['method']}"
        )
        for key, (label, unit) in METRIC_LABELS.items():
            v = summary["metrics"][key]
            text = ("not reached" if key.endswith("_time") else "—") if v is None else _num(v)
            print(f"  {label:<22} {text:>12} {unit if v is not None else ''}".rstrip())
        lc = summary["metrics"]["limit_cycle"]
        print(f"  {'limit cycle':<22} {'yes' if lc.get('detected') else 'no':>12}")
        print(f"  {'resets':<22} {len(summary['reset_times']):>12}")
        print(f"  {'switches':<22} {len(summary['switch_times']):>12}")
        if summary["events_truncated"]:
            print("  events truncated at max_events")
        if summary["zeno"]:
            z = summary["zeno"]
            print(f"  Zeno behaviour ({z['kind']}) at t = {z['time']:g} s: {z['action']}")
        if summary["diverged"] is not None:
            print(f"  diverged at t = {summary['diverged']:g} s")
        growth = summary["growth"]
        if growth is not None and growth["verdict"] not in ("bounded", "stopped"):
            print(f"  output {growth['verdict']}: {growth['reason']}")
        if args.csv:
            print(f"wrote {args.csv}")
        if args.plot:
            print(f"wrote {args.plot}")
    return 1 if summary["diverged"] is not None or _grew(summary) else 0


def _grew(summary: dict[str, Any]) -> bool:
    g = summary.get("growth")
    return g is not None and g["verdict"] != "bounded"


def _save_plot(result: Any, path: str, s: Any) -> None:
    from frachybrid.cli import UsageError
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.plotting.text import literal, save_figure

    if Path(path).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise UsageError(f"--plot {path!r}: use a .png, .svg or .pdf file name")
    with detached_figures():
        fig = result.plot(
            label=s.name, y_label=s.units.output or "output y", u_label=s.units.control or "control u"
        )
        fig.suptitle(literal(s.description or s.name), fontsize=9)
        save_figure(fig, path, dpi=120)


# ----------------------------------------------------------------------------- tune
@_on_scenario
def _cmd_tune(args: argparse.Namespace) -> int:
    from frachybrid.scenario import dump, run

    s = _load(args.scenario)
    with _progress(args, f"tuning {s.name}"):
        result, summary = run.tune(s)
    if args.write:
        tuned = run.tuned_scenario(s, result, summary["family"])
        fmt = "json" if args.write.lower().endswith(".json") else "toml"
        Path(args.write).write_text(dump(tuned, fmt), encoding="utf-8")
        summary["written"] = args.write
    if args.json:
        _print_json(summary)
    else:
        print(f"scenario {s.name}: {summary['family']} tuned for {len(s.plant.models)} subsystem(s)")
        print("parameters: " + ", ".join(f"{k} = {v:.6g}" for k, v in summary["parameters"].items()))
        print(f"controller: {summary['controller']}")
        print(f"  {'spec':<22}{'target':>12}{'achieved':>12} {'unit':<5} result")
        for r in summary["specs"]:
            print(
                f"  {r['spec']:<22}{_num(r['target']):>12}{_num(r['achieved']):>12} {r['unit']:<5} "
                f"{'pass' if r['passed'] else 'FAIL'}" + (f"  ({r['note']})" if r["note"] else "")
            )
        if summary["quadratically_stable"] is None:
            print("quadratic stability: not computed (delayed plants)")
        elif summary["quadratic_note"]:
            print(f"quadratic stability: {summary['quadratic_note']}")
        else:
            print(
                f"max phase difference {_num(summary['max_phase_difference_deg'])} deg (bound 90): "
                f"{'quadratically stable' if summary['quadratically_stable'] else 'NOT quadratically stable'}"
            )
        if args.write:
            print(f"wrote {args.write}")
    return 0 if summary["feasible"] else 1


# ----------------------------------------------------------------------------- analyze
@_on_scenario
def _cmd_analyze(args: argparse.Namespace) -> int:
    from frachybrid.scenario import run

    s = _load(args.scenario)
    if getattr(args, "closed_loop", False) and "closed_loop" not in s.analyses:
        s = s.model_copy(update={"analyses": [*s.analyses, "closed_loop"]})
    with _progress(args, f"analysing {s.name}"):
        out = run.analyze(s)
    if args.json:
        _print_json(out)
        return 0
    print(f"scenario {s.name}: controller {out['controller']}")
    for i, g in enumerate(out["plants"]):
        print(f"  subsystem {i}: {g}")
    for key, val in out.items():
        if key in ("scenario", "controller", "plants"):
            continue
        print(f"{key.replace('_', ' ')}:")
        if isinstance(val, dict) and "skipped" in val:
            print(f"  skipped: {val['skipped']}")
        elif isinstance(val, dict):
            for k, v in val.items():
                print(f"  {k:<26} {_num(v)}")
        else:
            for row in val:
                print("  " + ", ".join(f"{k} {_flat(v)}" for k, v in row.items()))
    return 0


def _flat(v: Any) -> str:
    if isinstance(v, dict):
        return "(" + ", ".join(f"{k} {_flat(x)}" for k, x in v.items()) + ")"
    return _num(v)


# ----------------------------------------------------------------------------- report
@_on_scenario
def _cmd_report(args: argparse.Namespace) -> int:
    from frachybrid.cli import output_dir
    from frachybrid.report.scenario_report import scenario_report

    s = _load(args.scenario)
    formats = [f.strip() for f in args.format.split(",")]
    out = output_dir(args.out)
    with _progress(args, f"report for {s.name}"):
        doc = scenario_report(s, out, formats=formats, command=" ".join(sys.argv))
    if args.json:
        _print_json(doc)
    else:
        print(f"report for {s.name} written to {args.out}/ ({', '.join(formats)})")
    return 0


# ----------------------------------------------------------------------------- sweep
@_on_scenario
def _cmd_sweep(args: argparse.Namespace) -> int:
    from frachybrid.cli import UsageError, output_dir
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.plotting.sweep import probability_plot
    from frachybrid.plotting.text import save_figure
    from frachybrid.sweeps import parse_values, sweep

    s = _load(args.scenario)
    grid: dict[str, Any] = {}
    for item in args.param or []:
        path, eq, values = item.partition("=")
        if not eq:
            raise UsageError(f"--param {item!r}: expected PATH=start:stop:count or PATH=v1,v2,...")
        grid[path.strip()] = parse_values(values)
    vary: dict[str, Any] = {}
    for item in args.vary or []:
        path, eq, dist = item.partition("=")
        if not eq:
            raise UsageError(f"--vary {item!r}: expected PATH=DISTRIBUTION (e.g. plant.model@0=±20%)")
        vary[path.strip()] = dist.strip()
    if bool(grid) == bool(args.samples):
        raise UsageError("give either --param (a grid) or --samples N with --vary")
    evaluate = [e.strip() for e in args.evaluate.split(",")]
    executor = "dask" if args.scheduler else args.executor
    out = output_dir(args.out)
    r = sweep(
        s,
        grid=grid or None,
        samples=args.samples,
        seed=args.seed,
        evaluate=evaluate,
        executor=executor,
        workers=args.workers,
        address=args.scheduler,
        vary=vary or None,
        out=out / "data",
        progress=None if not args.quiet else False,
    )
    files = []
    if r.kind == "grid":
        path = out / "sweep.nc"
        r.data.to_netcdf(path, engine="scipy")
        files.append(path.name)
    else:
        path = out / "samples.parquet"
        r.data.to_parquet(path)
        files.append(path.name)
    df = r.to_pandas()
    flags = list(r.flags)
    numeric = [
        c
        for c in df.columns
        if c not in r.parameters and c != "case" and c not in flags and df[c].dtype.kind in "fi"
    ]
    with detached_figures():
        for var in numeric[:6]:
            fig = r.plot(var)
            save_figure(fig, out / f"{_stem(var)}.png", dpi=110)
            files.append(f"{_stem(var)}.png")
        for var in [f for f in flags if "limit_cycle" in f and r.kind == "grid"]:
            fig = r.plot(var)
            save_figure(fig, out / "limit_cycle_region.png", dpi=110)
            files.append("limit_cycle_region.png")
        if flags:
            fig = probability_plot(r, flags)
            save_figure(fig, out / "probabilities.png", dpi=110)
            files.append("probabilities.png")
    summary = {
        "scenario": s.name,
        "kind": r.kind,
        "cases": len(df),
        "parameters": list(r.parameters),
        "seed": r.seed,
        "executor": r.executor,
        "elapsed_s": r.elapsed,
        "probabilities": {f: r.probability(f) for f in flags},
        "failed": r.errors.to_dict("records"),
        "files": files,
        "versions": r.versions,
    }
    if args.json:
        from frachybrid.scenario.run import clean

        _print_json(clean(summary))
    else:
        print(f"{summary['cases']} cases of {s.name} ({r.kind}, {r.executor}) in {r.elapsed:.1f} s")
        for f, p in summary["probabilities"].items():
            print(f"  P({f}) = {p:.3f}")
        for row in summary["failed"]:
            print(f"  case {row['case']} {row['status']}: {row['message']}")
        print(f"wrote {', '.join(files)} to {out}/")
    return 1 if summary["failed"] else 0


def _stem(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name)


# ----------------------------------------------------------------------------- app
def _cmd_app(args: argparse.Namespace) -> int:
    from frachybrid.app import serve

    s = _load(args.scenario)
    print(
        f"serving the design page for {s.name} on http://localhost:{args.port}/ (Ctrl-C to stop)", flush=True
    )
    serve(s, port=args.port, show=not args.no_browser)
    return 0


# ----------------------------------------------------------------------------- export
@_on_scenario
def _cmd_export(args: argparse.Namespace) -> int:
    import re

    from frachybrid.cli import output_dir
    from frachybrid.scenario.build import build_discrete

    s = _load(args.scenario)
    ctrl = build_discrete(s)
    from frachybrid.discrete.codegen import RESERVED

    name = args.name
    if name is None:  # the scenario's name, made a C identifier (ASCII letters, digits, underscores)
        name = re.sub(r"[^A-Za-z0-9_]", "_", s.name)[:40].strip("_") or "controller"
        if not name[:1].isalpha():
            name = "c_" + name
        if name in RESERVED:
            name += "_ctl"
    out = output_dir(args.c)
    files = ctrl.to_c(name, args.dtype, out)
    doc: dict[str, Any] = {
        "scenario": s.name,
        "controller": repr(ctrl),
        "files": sorted(files),
        "directory": str(out),
    }
    reports = _error_reports(ctrl)
    if reports:
        doc["error_report"] = [
            {
                "filter": label,
                "band": list(rep.band),
                "gain_db": rep.gain_db,
                "phase_deg": rep.phase_deg,
                "omega_gain": rep.omega_gain,
                "omega_phase": rep.omega_phase,
            }
            for label, rep in reports
        ]
    if args.json:
        _print_json(doc)
    else:
        print(f"{ctrl!r}")
        for label, rep in reports:
            print(f"against the exact {label}: {rep}")
        print(f"wrote {', '.join(sorted(files))} to {out}/ (compile: cc -std=c99 main.c {name}.c)")
    return 0


def _error_reports(ctrl: Any) -> list[tuple[str, Any]]:
    """The achieved error over the controller's band (its own, or ``[ω_N·1e-4, ω_N/4]``): one
    report for a linear controller, one per state filter of a sampled reset controller."""
    if hasattr(ctrl, "error_report"):
        return [("K(jω)", ctrl.error_report(fraction=1.0))]
    return [
        (f"filter of state {i} (1/(s^α - a))", f.error_report(fraction=1.0))
        for i, f in enumerate(getattr(ctrl, "filters", ()))
    ]


# ----------------------------------------------------------------------------- scenarios, schema
def _cmd_scenarios(args: argparse.Namespace) -> int:
    from frachybrid.scenario import shipped, shipped_text

    if args.name:
        text = shipped_text(args.name)
        if args.json:
            from frachybrid.scenario import load

            _print_json(load(args.name).model_dump(mode="json", exclude_none=True))
        else:
            print(text, end="")
        return 0
    names = shipped()
    if args.json:
        _print_json([{"name": k, "description": v} for k, v in names.items()])
    else:
        width = max(map(len, names))
        for k, v in names.items():
            print(f"{k:<{width}}  {v}")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    from frachybrid.scenario import json_schema

    print(json.dumps(json_schema(), indent=2, ensure_ascii=False))
    return 0


def add_commands(sub: Any) -> None:
    """Register the scenario commands on the ``frachybrid`` sub-parsers."""

    def common(sp: argparse.ArgumentParser, scenario: bool = True) -> None:
        if scenario:
            sp.add_argument("scenario", help="a .toml/.json scenario file or a shipped scenario's name")
        sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
        sp.add_argument("--quiet", action="store_true", help="no progress indicator")

    sp = sub.add_parser("simulate", help="simulate a scenario's loop and print its metrics")
    common(sp)
    sp.add_argument(
        "--csv",
        help="write the time series to this CSV file (t first; at an event t repeats, the second row "
        "marked after_event)",
    )
    sp.add_argument("--plot", help="write the figure to this .png/.svg/.pdf file")
    sp.add_argument(
        "--sampled",
        action="store_true",
        help="the discrete implementation ([discrete]) behind a zero-order hold",
    )
    sp.set_defaults(func=_cmd_simulate)
    sp = sub.add_parser("sweep", help="a parameter grid or Monte Carlo study (serial, processes or Dask)")
    common(sp)
    sp.add_argument(
        "--param", action="append", help="PATH=start:stop:count or PATH=v1,v2 (repeat for a grid)"
    )
    sp.add_argument("--samples", type=int, help="Monte Carlo draws of the --vary distributions")
    sp.add_argument("--vary", action="append", help="PATH=DISTRIBUTION, e.g. plant.subsystems[0]@0=±20%%")
    sp.add_argument("--seed", type=int, default=0, help="seed of the draws (default %(default)s)")
    sp.add_argument(
        "--evaluate", default="metrics", help="comma-separated: metrics,limit_cycle,margins,quadratic,specs"
    )
    sp.add_argument("--executor", default="processes", choices=("serial", "processes", "dask"))
    sp.add_argument("--workers", type=int, default=None, help="local processes or LocalCluster workers")
    sp.add_argument("--scheduler", default=None, help="tcp://host:port of a running Dask scheduler")
    sp.add_argument(
        "--out", default="frachybrid-sweep", help="output folder; rerun to resume (default %(default)s)"
    )
    sp.set_defaults(func=_cmd_sweep)
    sp = sub.add_parser("app", help="interactive design in the browser (served locally)")
    sp.add_argument("scenario", nargs="?", default="vehicle-fpi", help="scenario file or shipped name")
    sp.add_argument("--port", type=int, default=5006, help="port on localhost (default %(default)s)")
    sp.add_argument("--no-browser", action="store_true", help="do not open a browser")
    sp.set_defaults(func=_cmd_app)
    sp = sub.add_parser("export", help="the discrete controller ([discrete] section) as portable C99")
    common(sp)
    sp.add_argument("--c", required=True, metavar="DIR", help="write NAME.h, NAME.c and main.c here")
    sp.add_argument(
        "--dtype", default="double", choices=("double", "float"), help="arithmetic (default %(default)s)"
    )
    sp.add_argument("--name", default=None, help="C identifier prefix (default: the scenario name)")
    sp.set_defaults(func=_cmd_export)
    sp = sub.add_parser(
        "tune", help="tune the controller to the scenario's specs (exit 1 if a spec is unmet)"
    )
    common(sp)
    sp.add_argument("--write", help="write the scenario with the tuned parameters to this .toml/.json file")
    sp.set_defaults(func=_cmd_tune)
    sp = sub.add_parser("analyze", help="margins, stability, quadratic stability, DF margins, limit cycles")
    common(sp)
    sp.add_argument(
        "--closed-loop",
        action="store_true",
        help="add the closed-loop analysis of a reset loop: pseudo-sensitivity and HOSISFs",
    )
    sp.set_defaults(func=_cmd_analyze)
    sp = sub.add_parser("report", help="an HTML/Markdown/JSON report of a scenario")
    common(sp)
    sp.add_argument("--out", default="frachybrid-scenario-report", help="output folder (default %(default)s)")
    sp.add_argument("--format", default="html,md,json", help="comma-separated formats (default %(default)s)")
    sp.set_defaults(func=_cmd_report)
    sp = sub.add_parser("scenarios", help="list the shipped scenarios, or print one")
    sp.add_argument("name", nargs="?", help="print this shipped scenario (TOML; JSON with --json)")
    sp.add_argument("--json", action="store_true", help="JSON output")
    sp.set_defaults(func=_cmd_scenarios)
    sp = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    sp.add_argument("--json", action="store_true", help="(the schema is JSON already)")
    sp.set_defaults(func=_cmd_schema)
