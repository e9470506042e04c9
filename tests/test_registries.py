"""Every registered kind is covered everywhere it can be named: the scenario schema, the scenario
builder, the sampled controller and the C generator read the same registries.

A new reset condition, reset map, memory policy or discretization method is registered once; these
tests then name each place that does not know it yet.
"""

from __future__ import annotations

import copy
import typing

import pytest

import frachybrid as fh
from frachybrid import scenario
from frachybrid.discrete import codegen
from frachybrid.discrete.methods import DISCRETIZATION_METHODS
from frachybrid.discrete.reset import DISCRETE_MEMORY, SAMPLED_CONDITIONS
from frachybrid.hybrid.memory import MEMORY
from frachybrid.hybrid.reset_controllers import RESET_CONDITIONS, RESET_MAPS
from frachybrid.hybrid.zeno import ON_ZENO
from frachybrid.scenario import schema as sc
from frachybrid.scenario.build import build_discrete, build_loop
from frachybrid.scenario.files import parse
from frachybrid.timesim.methods import METHODS


def _literal(model: type, field: str) -> set[str]:
    annotation = model.model_fields[field].annotation
    args: set[str] = set()
    for a in typing.get_args(annotation) or (annotation,):
        args |= set(typing.get_args(a)) if typing.get_origin(a) is typing.Literal else set()
    if typing.get_origin(annotation) is typing.Literal:
        args = set(typing.get_args(annotation))
    return args - {None}


def _kinds(union: object) -> set[str]:
    members = typing.get_args(typing.get_args(union)[0])
    return {k for m in members for k in _literal(m, "kind")}


@pytest.mark.parametrize(
    ("in_schema", "registry"),
    [
        (lambda: _kinds(sc.Condition), RESET_CONDITIONS),
        (lambda: _kinds(sc.ResetMapSpec), RESET_MAPS),
        (lambda: _literal(sc.SimulationSpec, "memory"), MEMORY),
        (lambda: _literal(sc.SimulationSpec, "method"), METHODS),
        (lambda: _literal(sc.SimulationSpec, "on_zeno"), ON_ZENO),
        (lambda: _literal(sc.DiscreteSpec, "method"), DISCRETIZATION_METHODS),
        (lambda: _literal(sc.DiscreteSpec, "memory"), DISCRETE_MEMORY),
    ],
    ids=["conditions", "reset maps", "memory", "methods", "on_zeno", "discretization", "discrete memory"],
)
def test_the_schema_names_every_registered_kind(in_schema, registry):
    assert in_schema() == set(registry)


@pytest.mark.parametrize("cls", sorted(set(RESET_MAPS.values()), key=lambda c: c.__name__))
def test_the_c_generator_writes_every_registered_reset_map(cls):
    assert cls in codegen.C_RESET_VALUES


@pytest.mark.parametrize("cls", sorted(set(RESET_CONDITIONS.values()), key=lambda c: c.__name__))
def test_the_sampler_and_the_c_generator_fire_every_registered_condition(cls):
    assert cls in SAMPLED_CONDITIONS
    assert cls in codegen.C_RESET_CONDITIONS


CONDITIONS = {
    "zero_crossing": {"kind": "zero_crossing", "direction": "rising"},
    "periodic": {"kind": "periodic", "period": 2e-4, "offset": 1e-5},
    "instants": {"kind": "instants", "times": [1e-3, 2e-3]},
}
MAPS = {
    "zero": {"kind": "zero"},
    "value": {"kind": "value", "gain": 0.5},
    "variable": {"kind": "variable", "gain": 0.5},
    "state_feedback": {"kind": "state_feedback", "E": [0.0, 0.0], "G": 0.2},
}


def test_the_cases_below_cover_the_registries():
    assert set(CONDITIONS) == set(RESET_CONDITIONS)
    assert set(MAPS) == set(RESET_MAPS)


@pytest.mark.parametrize("condition", sorted(CONDITIONS))
@pytest.mark.parametrize("reset_map", sorted(MAPS))
def test_every_registered_kind_builds_samples_and_exports_from_a_file(condition, reset_map, tmp_path):
    """The shipped general-reset scenario with each condition and map: it builds the registered
    classes, runs sampled, and exports C."""
    base = scenario.load("microactuator-general-reset").model_dump(mode="json", exclude_none=True)
    doc = copy.deepcopy(base)
    doc["controller"]["condition"] = CONDITIONS[condition]
    doc["controller"]["reset"] = MAPS[reset_map]
    doc["simulation"] = {"t_final": 3e-3, "dt": 1e-6}
    s = parse(doc, "registry case")
    loop = build_loop(s)
    reset = loop.controller.reset
    assert isinstance(reset.condition, RESET_CONDITIONS[condition])
    assert isinstance(reset.reset_map, RESET_MAPS[reset_map])
    Kd = build_discrete(s)
    sampled = fh.simulate(fh.Loop(loop.plant, Kd), 3e-3, 1e-6)
    assert sampled.diverged is None
    files = codegen.generate(Kd, "registry_case")
    assert any("registry_case" in text for text in files.values())


def test_every_analysis_the_schema_names_has_a_function():
    from frachybrid.scenario.analyses import ANALYSES, SKIPS

    assert set(typing.get_args(sc.Analysis)) == set(ANALYSES)
    # every analysis of one kind of controller says why it is skipped for the other
    assert set(SKIPS) == {name for name, (linear_only, _) in ANALYSES.items() if linear_only is not None}
