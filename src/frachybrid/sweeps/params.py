"""Parameter paths and distributions of sweeps.

A **path** names one number of a scenario: ``controller.alpha``, ``simulation.dt``,
``signals.reference``, ``specs[0].target``; a number inside a model string is addressed by its
position among the string's numbers, ``plant.model@0`` or ``plant.subsystems[1]@2`` (in
``"4.45/(s+0.445)"``, ``@0`` is 4.45 and ``@1`` is 0.445; exponents count too).

A **distribution** draws values for Monte Carlo: :class:`Uniform`, :class:`Normal`,
:class:`LogNormal`, each absolute or relative to the base value (:func:`parse_distribution`
reads ``"±20%"``, ``"uniform:0.5:1.0"``, ``"normal:1:0.1"``, ``"lognormal:0:0.2"``,
``"normal:±5%"``).  Draws for case ``i`` use ``numpy.random.default_rng([seed, i])``, so a case
depends only on the seed and its index.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from frachybrid.errors import ModelError

__all__ = [
    "Distribution",
    "LogNormal",
    "Normal",
    "Uniform",
    "get_path",
    "parse_distribution",
    "parse_values",
    "set_path",
]

_NUMBER = re.compile(r"(?<![A-Za-z_])(\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)")
_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def _split(path: str) -> tuple[list[str | int], int | None]:
    if not isinstance(path, str) or not path:
        raise ModelError(f"parameter path must be a non-empty string, got {path!r}")
    head, _, at = path.partition("@")
    keys: list[str | int] = []
    for part in head.split("."):
        m = _PART.match(part)
        if m is None:
            raise ModelError(f"parameter path {path!r}: cannot read {part!r} (expected name or name[index])")
        keys.append(m.group(1))
        keys += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    index = None
    if at:
        if not at.isdigit():
            raise ModelError(f"parameter path {path!r}: after @ comes the number's position (0, 1, ...)")
        index = int(at)
    return keys, index


def _walk(data: Any, keys: list[str | int], path: str) -> Any:
    node = data
    for k in keys:
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            raise ModelError(f"parameter path {path!r}: {k!r} not found in the scenario") from None
    return node


def _numbers(text: str) -> list[re.Match[str]]:
    return list(_NUMBER.finditer(text))


def get_path(data: dict[str, Any], path: str) -> float:
    """The number at ``path`` in a scenario dict."""
    keys, index = _split(path)
    node = _walk(data, keys, path)
    if index is not None:
        if not isinstance(node, str):
            raise ModelError(f"parameter path {path!r}: @ addresses numbers inside a model string")
        found = _numbers(node)
        if index >= len(found):
            raise ModelError(f"parameter path {path!r}: the model {node!r} has {len(found)} numbers")
        return float(found[index].group(0))
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ModelError(f"parameter path {path!r}: the value {node!r} is not a number")
    return float(node)


def set_path(data: dict[str, Any], path: str, value: float) -> dict[str, Any]:
    """A copy of the scenario dict with the number at ``path`` replaced by ``value``."""
    keys, index = _split(path)
    out = copy.deepcopy(data)
    parent = _walk(out, keys[:-1], path)
    last = keys[-1]
    try:
        current = parent[last]
    except (KeyError, IndexError, TypeError):
        if index is None and isinstance(parent, dict) and isinstance(last, str):
            parent[last] = float(value)  # a field left at its default
            return out
        raise ModelError(f"parameter path {path!r}: {last!r} not found in the scenario") from None
    if index is not None:
        if not isinstance(current, str):
            raise ModelError(f"parameter path {path!r}: @ addresses numbers inside a model string")
        found = _numbers(current)
        if index >= len(found):
            raise ModelError(f"parameter path {path!r}: the model {current!r} has {len(found)} numbers")
        m = found[index]
        v = float(value)
        text = repr(v) if v >= 0 else f"({v!r})"
        parent[last] = current[: m.start()] + text + current[m.end() :]
    else:
        parent[last] = float(value)
    return out


@dataclass(frozen=True)
class Distribution:
    """Base class: ``draw(rng, base)`` returns one value."""

    def draw(self, rng: np.random.Generator, base: float) -> float:
        """One draw (``base`` is the scenario's value, for relative distributions)."""
        raise NotImplementedError


@dataclass(frozen=True)
class Uniform(Distribution):
    """Uniform on ``[low, high]``, or ``base·(1 ± rel)`` when ``rel`` is given."""

    low: float = 0.0
    high: float = 1.0
    rel: float | None = None

    def draw(self, rng: np.random.Generator, base: float) -> float:
        """One draw."""
        if self.rel is not None:
            lo, hi = sorted((base * (1 - self.rel), base * (1 + self.rel)))
            return float(rng.uniform(lo, hi))
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class Normal(Distribution):
    """Normal ``(mean, std)``, or ``(base, |base|·rel)`` when ``rel`` is given."""

    mean: float = 0.0
    std: float = 1.0
    rel: float | None = None

    def draw(self, rng: np.random.Generator, base: float) -> float:
        """One draw."""
        if self.rel is not None:
            return float(rng.normal(base, abs(base) * self.rel))
        return float(rng.normal(self.mean, self.std))


@dataclass(frozen=True)
class LogNormal(Distribution):
    """``base·exp(N(mu, sigma))`` (``base`` is 1 for an absolute draw: ``exp(N(mu, sigma))``)."""

    mu: float = 0.0
    sigma: float = 0.1
    relative: bool = True

    def draw(self, rng: np.random.Generator, base: float) -> float:
        """One draw."""
        scale = base if self.relative else 1.0
        return float(scale * math.exp(rng.normal(self.mu, self.sigma)))


def _pct(text: str) -> float:
    m = re.fullmatch(r"[±+]?-?(\d+\.?\d*)%", text.strip().replace("+-", "±"))
    if m is None:
        raise ModelError(f"cannot read {text!r} as a percentage such as '±20%'")
    return float(m.group(1)) / 100.0


def parse_distribution(text: str) -> Distribution:
    """``"±20%"`` (uniform, relative), ``"uniform:a:b"``, ``"normal:m:s"``, ``"normal:±5%"``,
    ``"lognormal:mu:sigma"`` (relative to the base value)."""
    if not isinstance(text, str):
        raise ModelError(f"a distribution is given as text, got {text!r}")
    t = text.strip()
    if t.endswith("%") and ":" not in t:
        return Uniform(rel=_pct(t))
    kind, _, rest = t.partition(":")
    args = rest.split(":") if rest else []
    try:
        if kind == "uniform":
            if len(args) == 1 and args[0].endswith("%"):
                return Uniform(rel=_pct(args[0]))
            lo, hi = (float(a) for a in args)
            if not lo < hi:
                raise ModelError(f"uniform:{lo}:{hi} needs low < high")
            return Uniform(lo, hi)
        if kind == "normal":
            if len(args) == 1 and args[0].endswith("%"):
                return Normal(rel=_pct(args[0]))
            m, s = (float(a) for a in args)
            return Normal(m, s)
        if kind == "lognormal":
            mu, sg = (float(a) for a in args)
            return LogNormal(mu, sg)
    except ValueError:
        pass
    raise ModelError(
        f"cannot read the distribution {text!r}; use '±20%', 'uniform:a:b', 'uniform:±5%', 'normal:m:s', "
        "'normal:±5%' or 'lognormal:mu:sigma'"
    )


def parse_values(text: str) -> list[float]:
    """Grid values: ``"a:b:n"`` (n values from a to b) or ``"v1,v2,..."``."""
    t = text.strip()
    try:
        if ":" in t:
            a, b, n = t.split(":")
            k = int(n)
            if k < 1:
                raise ValueError
            return [float(x) for x in np.linspace(float(a), float(b), k)]
        return [float(x) for x in t.split(",") if x.strip()]
    except ValueError:
        raise ModelError(f"cannot read grid values {text!r}; use 'start:stop:count' or 'v1,v2,...'") from None
