"""The ``frachybrid`` command line."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from frachybrid.errors import FrachybridError, ParseError

EXAMPLE = 'frachybrid tf "0.15 + 0.07/s^0.71" --times "4.39/(s+0.1746)" --margins'


def _cmd_info(args: argparse.Namespace) -> int:
    import frachybrid

    if args.json:
        from frachybrid.scenario import shipped

        print(
            json.dumps(
                {
                    "version": frachybrid.__version__,
                    "description": "fractional-order hybrid control: switching plants, reset controllers",
                    "example": EXAMPLE,
                    "scenarios": list(shipped()),
                },
                indent=2,
            )
        )
        return 0
    print(f"frachybrid {frachybrid.__version__}")
    print("fractional-order hybrid control: switching plants, reset controllers")
    print(f"example: {EXAMPLE}")
    return 0


def _cmd_tf(args: argparse.Namespace) -> int:
    import frachybrid as fh

    G = fh.tf(args.model)
    if args.times:
        G = G * fh.tf(args.times)
    if args.json:
        return _tf_json(G, args)
    print(f"model:        {G}")
    print(f"integer order: {G.is_integer_order}")
    q = G.commensurate_order()
    print(f"commensurate order: {q if q is not None else 'none'}")
    print(f"dc gain:      {G.dcgain()}")
    rep = G.is_stable()
    print(f"stability:    {rep.verdict} ({rep.reason})")
    if args.margins:
        m = fh.margins(G)
        print(f"gain crossover:  {m.gain_crossover:.6g} rad/s, phase margin {m.phase_margin:.4f} deg")
        print(f"phase crossover: {m.phase_crossover:.6g} rad/s, gain margin {m.gain_margin:.4f} dB")
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.plotting.text import save_figure

    if args.bode:
        out = output_dir(args.out)
        with detached_figures():
            fig = fh.bode(G).plot(label=str(G))
        path = save_figure(fig, out / "bode.png", dpi=120)
        print(f"wrote {path}")
    if args.step:
        sys_ = G.feedback() if args.closed_loop else G
        r = fh.step(sys_, args.t_final, args.t_final / 2000)
        out = output_dir(args.out)
        path = out / "step.png"
        with detached_figures():
            fig = r.plot(label=str(sys_))
        save_figure(fig, path, dpi=120)
        print(f"step response: y({args.t_final:g} s) = {r.y[-1]:.6g}; wrote {path}")
    return 0


def _tf_json(G: Any, args: argparse.Namespace) -> int:
    import frachybrid as fh
    from frachybrid.scenario.run import clean

    rep = G.is_stable()
    q = G.commensurate_order()
    out: dict[str, Any] = {
        "model": str(G),
        "integer_order": G.is_integer_order,
        "commensurate_order": q,
        "dc_gain": G.dcgain(),
        "stability": {"verdict": rep.verdict, "reason": rep.reason},
    }
    if args.margins:
        from frachybrid.scenario.study import margins_row

        out["margins"] = margins_row(fh.margins(G))
    if args.step:
        sys_ = G.feedback() if args.closed_loop else G
        r = fh.step(sys_, args.t_final, args.t_final / 2000)
        out["step"] = {"t_final": args.t_final, "y_final": r.y[-1]}
    print(json.dumps(clean(out), indent=2, allow_nan=False))
    return 0


class UsageError(Exception):
    """A command line that cannot be carried out as given (exit code 2)."""


def output_dir(path: str) -> Path:
    """Create the output folder ``path`` (or accept an existing one); a usage error if impossible."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {path!r} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the output folder {path!r}: {exc.strerror or exc}") from None
    if not os.access(out, os.W_OK):
        raise UsageError(f"the output folder {path!r} is not writable")
    return out


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from frachybrid.report.build import reproduce

    only = [s.strip() for s in args.only.split(",")] if args.only else None
    formats = [s.strip() for s in args.format.split(",")]
    out = output_dir(args.out)
    try:
        doc = reproduce(
            out,
            only=only,
            formats=formats,
            fast=args.fast,
            progress=not args.quiet and sys.stderr.isatty(),
            command=" ".join(["frachybrid", *sys.argv[1:]]),
        )
    except FrachybridError:
        raise
    except Exception as exc:  # an example could not run: say which error, exit 1
        print(f"frachybrid: reproduce failed: {type(exc).__name__}: {_one_line(str(exc))}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(doc, indent=2, ensure_ascii=False))
        return 0
    print(f"\n{'example':<15}{'match':>7}{'close':>7}{'differs':>9}{'computed':>10}{'time s':>9}")
    for ex in doc["examples"]:
        st = [f["status"] for f in ex["findings"]]
        print(
            f"{ex['name']:<15}{st.count('match'):>7}{st.count('close'):>7}{st.count('differs'):>9}"
            f"{st.count('computed'):>10}{ex['elapsed_s']:>9.1f}"
        )
    print(f"\nreport written to {args.out}/ ({', '.join(formats)}); total {doc['elapsed_s']:.1f} s")
    print("mismatches with the paper are findings, explained in the report where a reason was found")
    return 0


class _ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors (raised, so that :func:`main` decides the exit code)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    p = _ArgumentParser(
        prog="frachybrid",
        description="Fractional-order hybrid control: analysis, simulation and the paper reproduced.",
        epilog=f"example: {EXAMPLE}",
    )
    from frachybrid import __version__
    from frachybrid.cli.scenario_commands import add_commands

    p.add_argument("--version", action="version", version=f"frachybrid {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("info", help="version and a one-line example")
    sp.add_argument("--json", action="store_true", help="JSON output")
    sp.set_defaults(func=_cmd_info)
    sp = sub.add_parser("reproduce", help="run the paper's examples and write the report")
    sp.add_argument("--out", default="frachybrid-report", help="output folder (default %(default)s)")
    sp.add_argument("--only", help="comma-separated subset of: vehicle,microactuator,servo,memory")
    sp.add_argument("--format", default="html,md,json", help="comma-separated formats (default %(default)s)")
    sp.add_argument("--fast", action="store_true", help="coarser time steps (the report states them)")
    sp.add_argument("--quiet", action="store_true", help="no progress bars")
    sp.add_argument("--json", action="store_true", help="print the results document (results.json) on stdout")
    sp.set_defaults(func=_cmd_reproduce)
    sp = sub.add_parser("tf", help="quick analysis of a transfer function given as a string")
    sp.add_argument("model", help='e.g. "4.39/(s+0.1746)"')
    sp.add_argument("--times", help="multiply by another model (e.g. a plant) before analysing")
    sp.add_argument("--margins", action="store_true", help="gain and phase margins as an open loop")
    sp.add_argument("--bode", action="store_true", help="write a Bode plot to --out")
    sp.add_argument("--step", action="store_true", help="write a step response to --out")
    sp.add_argument("--closed-loop", action="store_true", help="with --step: the unity-feedback closed loop")
    sp.add_argument("--t-final", type=float, default=10.0, help="with --step: horizon in seconds")
    sp.add_argument("--out", default="frachybrid-out", help="output folder (default %(default)s)")
    sp.add_argument("--json", action="store_true", help="JSON output (no figures)")
    sp.set_defaults(func=_cmd_tf)
    add_commands(sub)
    return p


def _one_line(text: str, limit: int = 300) -> str:
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _message(exc: BaseException) -> str:
    if isinstance(exc, ParseError):
        first = str(exc).splitlines()[0]
        shown = exc.text if len(exc.text) <= 60 else exc.text[:57] + "..."
        return _one_line(f"{first} in {shown!r}")
    return _one_line(str(exc))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script.

    Exit codes: 0 success, 1 the run failed (or its output was closed early),
    2 usage or bad input.  Errors are one line on stderr; set the environment
    variable ``FRACHYBRID_DEBUG=1`` to see tracebacks of unexpected errors.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.func(args))
    except (UsageError, FrachybridError) as exc:
        print(f"frachybrid: error: {_message(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (``frachybrid ... | head``): stop quietly, no traceback at exit
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except OSError as exc:
        where = f" {exc.filename!r}" if exc.filename else ""
        print(f"frachybrid: error: cannot access{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("frachybrid: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if os.environ.get("FRACHYBRID_DEBUG"):
            raise
        print(
            f"frachybrid: internal error: {type(exc).__name__}: {_message(exc)} "
            "(set FRACHYBRID_DEBUG=1 for a traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
