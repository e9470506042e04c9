"""Shared pieces of the paper's examples: the result record, the printed values, exact helpers."""

from __future__ import annotations

import cmath
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import Finding, Printed

__all__ = [
    "EXACT",
    "PRINTED",
    "Example",
    "ExampleResult",
    "Progress",
    "forced_pi",
    "grid_maximum",
    "printed",
    "scenario",
]

Progress = Callable[[str], None]


@dataclass
class ExampleResult:
    """Findings, tables, figure data and settings of one example."""

    name: str
    title: str
    findings: list[Finding] = field(default_factory=list)
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    elapsed: float = 0.0


def _noop(_: str) -> None:
    return None


@dataclass(frozen=True)
class Example:
    """One example of the paper: its name, title, scenarios, computation and figures.

    ``run(fast, progress)`` returns an :class:`ExampleResult`; ``figures(result)`` returns the
    matplotlib figures by file stem (plotting only).  ``scenarios`` are the shipped scenario files
    whose plants and controllers the example uses.
    """

    name: str
    title: str
    scenarios: tuple[str, ...]
    run: Callable[..., ExampleResult]
    figures: Callable[[ExampleResult], dict[str, Any]]


def printed(example: str) -> dict[str, Printed]:
    """The paper's printed values of one example, from ``printed/<example>.toml`` (digits kept)."""
    text = (resources.files("frachybrid.report.examples") / "printed" / f"{example}.toml").read_text("utf-8")
    return {
        k: Printed(v["text"], v.get("unit", ""), v.get("where", "")) for k, v in tomllib.loads(text).items()
    }


#: The paper's printed values, as printed (digits kept), per example.
PRINTED: dict[str, dict[str, Printed]] = {
    name: printed(name) for name in ("vehicle", "microactuator", "servo")
}


def scenario(name: str) -> Any:
    """A shipped scenario (the example's loop as data)."""
    from frachybrid.scenario import load

    return load(name)


EXACT = 1e-9


def grid_maximum(K: Any, plants: list[Any], lo: float, hi: float, n: int) -> float:
    """Largest sampled |arg c_1 - arg c_2| (deg) on ``logspace(lo, hi, n)`` rad/s (no refinement)."""
    from frachybrid.design.quadratic import characteristic_polynomial
    from frachybrid.models import quasipoly as qp

    w = np.logspace(lo, hi, n)
    c = [characteristic_polynomial(K, g) for g in plants]
    d = np.unwrap(np.angle(qp.evaluate_jw(c[0], w))) - np.unwrap(np.angle(qp.evaluate_jw(c[1], w)))
    return float(np.degrees(np.max(np.abs(d))))


def forced_pi(plant: Any, w_c: float, pm: float, lam: float) -> tuple[float, float]:
    """``(K_p, K_i)`` of ``K_p + K_i/s^λ`` with ``|K P(jω_c)| = 1`` and phase margin ``pm`` exactly."""
    k_target = cmath.exp(1j * math.radians(pm - 180.0)) / complex(fh.tf(plant).freqresp(np.array([w_c]))[0])
    b = (1j * w_c) ** -lam
    ki = k_target.imag / b.imag
    return k_target.real - ki * b.real, ki
