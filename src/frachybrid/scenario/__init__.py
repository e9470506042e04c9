"""Scenario files: one loop and what to do with it, as TOML or JSON (validated with pydantic v2).

>>> from frachybrid import scenario
>>> s = scenario.load("vehicle-fpi")
>>> [str(g) for g in scenario.build_plants(s.plant)]
['4.39/(s + 0.1746)', '4.45/(s + 0.445)']

The format is documented in ``docs/scenarios.md``; ``frachybrid schema`` prints its JSON Schema.
"""

from frachybrid.scenario.build import build_controller, build_loop, build_plants, build_specs, simulate_kwargs
from frachybrid.scenario.files import dump, format_errors, json_schema, load, parse, shipped, shipped_text
from frachybrid.scenario.schema import Scenario

__all__ = [
    "Scenario",
    "build_controller",
    "build_loop",
    "build_plants",
    "build_specs",
    "dump",
    "format_errors",
    "json_schema",
    "load",
    "parse",
    "shipped",
    "shipped_text",
    "simulate_kwargs",
]
