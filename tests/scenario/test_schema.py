"""Scenario files: schema, one-line errors with field paths, round trips, builders."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid import scenario
from frachybrid.scenario import files

BASE = {
    "plant": {"model": "1/(s+1)"},
    "controller": {"kind": "fpi", "kp": 1.0, "ki": 1.0, "lam": 0.5},
    "simulation": {"t_final": 2.0, "dt": 0.01},
}


def with_(path: str, value: object) -> dict:
    """BASE with ``value`` set at the dotted ``path`` (a copy)."""
    data = json.loads(json.dumps(BASE))
    node = data
    *head, last = path.split(".")
    for k in head:
        node = node.setdefault(k, {})
    node[last] = value
    return data


@dataclass(frozen=True)
class Mistake:
    """A wrong scenario and the start of the one-line message it must give."""

    what: str
    data: dict
    message: str


MISTAKES = [
    Mistake("order too large", with_("controller.lam", 2.5), "controller.lam: 2.5 is outside (0, 2]"),
    Mistake(
        "clegg alpha",
        with_("controller", {"kind": "clegg", "alpha": 2.5}),
        "controller.alpha: 2.5 is outside (0, 2]",
    ),
    Mistake("bad model string", with_("plant.model", "1/(s+"), "plant.model: '1/(s+' is not a valid model"),
    Mistake("unknown family", with_("controller.kind", "fpx"), "controller.kind: 'fpx' is not one of"),
    Mistake("misspelt field", with_("controller.lambda", 0.5), "controller.lambda: unknown field"),
    Mistake("string for a number", with_("controller.kp", "abc"), "controller.kp: 'abc' is not a number"),
    Mistake("negative step", with_("simulation.dt", -0.01), "simulation.dt: -0.01 is not positive"),
    Mistake("step above horizon", with_("simulation.dt", 5.0), "simulation: dt = 5 s exceeds t_final = 2 s"),
    Mistake("missing kind", with_("controller", {"kp": 1.0}), "controller: missing 'kind'"),
    Mistake("missing plant", {k: v for k, v in BASE.items() if k != "plant"}, "plant: missing (required)"),
    Mistake(
        "p_reset outside [0, 1]",
        with_("controller", {"kind": "pi_ci", "kp": 1, "ti": 0.1, "p_reset": 1.5}),
        "controller.p_reset: 1.5 is outside [0, 1]",
    ),
    Mistake(
        "zero reset period",
        with_("controller", {"kind": "clegg", "condition": {"kind": "periodic", "period": 0}}),
        "controller.condition.period: 0 is not positive",
    ),
    Mistake(
        "switched plant without a rule",
        with_("plant", {"subsystems": ["1/(s+1)", "2/(s+1)"]}),
        "plant: switched subsystems need a rule",
    ),
    Mistake(
        "two plant forms",
        with_("plant", {"model": "1/(s+1)", "num": [1], "den": [1, 1]}),
        "plant: give exactly one of",
    ),
    Mistake(
        "bad memory name", with_("simulation.memory", "forget"), "simulation.memory: 'forget' is not allowed"
    ),
    Mistake(
        "oustaloup without a band",
        with_("simulation.memory", "oustaloup"),
        'simulation: memory = "oustaloup" needs',
    ),
    Mistake(
        "spec without its frequency",
        {**BASE, "specs": [{"kind": "phase_margin", "target": 60}]},
        "specs[0].omega: missing (required)",
    ),
    Mistake("plant not a table", with_("plant", 3), "plant: 3 is not a table"),
    Mistake(
        "reset_pi with ti and ki",
        with_("controller", {"kind": "reset_pi", "kp": 1, "ti": 0.1, "ki": 3}),
        "controller: give exactly one of ti (s) and ki",
    ),
    Mistake(
        "schedule lengths",
        with_(
            "plant",
            {"subsystems": ["1/(s+1)", "2/(s+1)"], "rule": {"kind": "schedule", "times": [1.0], "modes": []}},
        ),
        "plant.rule: times and modes need the same length",
    ),
]


@pytest.mark.parametrize("m", MISTAKES, ids=[m.what for m in MISTAKES])
def test_every_mistake_gives_one_line_naming_the_field(m):
    with pytest.raises(fh.ScenarioError) as info:
        scenario.parse(m.data, "S.toml")
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith("S.toml: "), text
    assert any(p.startswith(m.message) for p in info.value.problems), info.value.problems


def test_several_mistakes_are_all_reported():
    data = with_("controller.lam", 3.0)
    data["simulation"]["dt"] = -1
    with pytest.raises(fh.ScenarioError) as info:
        scenario.parse(data)
    assert len(info.value.problems) == 2
    assert "and 1 more" in str(info.value)


@pytest.mark.parametrize("name", list(scenario.shipped()))
def test_shipped_scenarios_load_and_round_trip(name):
    s = scenario.load(name)
    assert s.name == name
    assert s.description
    for fmt in ("toml", "json"):
        assert scenario.parse(_read(scenario.dump(s, fmt), fmt)) == s


def _read(text: str, fmt: str) -> dict:
    import tomllib

    return json.loads(text) if fmt == "json" else tomllib.loads(text)


def test_load_from_files_and_bad_files(tmp_path):
    good = tmp_path / "s.json"
    good.write_text(json.dumps(BASE))
    assert scenario.load(good).controller.kind == "fpi"
    bad = tmp_path / "s.toml"
    bad.write_text("[plant\n")
    with pytest.raises(fh.ScenarioError, match="invalid TOML"):
        scenario.load(bad)
    with pytest.raises(fh.ScenarioError, match="no such file"):
        scenario.load(tmp_path / "missing.toml")
    with pytest.raises(fh.ScenarioError, match="did you mean 'vehicle-fpi'"):
        scenario.load("vehicle-fp")


def test_json_schema_covers_every_section():
    sch = scenario.json_schema()
    assert set(sch["properties"]) >= {
        "plant",
        "controller",
        "signals",
        "simulation",
        "specs",
        "tuning",
        "analyses",
    }
    kinds = json.dumps(sch)
    for kind in ("fpi", "pi_ci", "reset_pi", "clegg", "periodic", "state_feedback", "random", "signal"):
        assert f'"{kind}"' in kinds


@settings(max_examples=60, deadline=None)
@given(
    kp=st.floats(-10, 10),
    ki=st.floats(-10, 10),
    lam=st.floats(0.01, 2.0),
    extra=st.dictionaries(
        st.sampled_from(["lam", "kp", "foo", "ki"]), st.one_of(st.floats(), st.text(max_size=3))
    ),
)
@example(kp=0.0, ki=0.0, lam=1.0, extra={"lam": 6.064676482600342e-304})  # below the order resolution
def test_parse_never_crashes(kp, ki, lam, extra):
    data = with_("controller", {"kind": "fpi", "kp": kp, "ki": ki, "lam": lam, **extra})
    try:
        s = scenario.parse(data)
    except fh.ScenarioError as exc:
        problems = exc.problems
        s = None
    if s is None:
        assert problems
        assert all("\n" not in p for p in problems)
    else:
        K = scenario.build_controller(s.controller)
        assert fh.fpi(s.controller.kp, s.controller.ki, s.controller.lam) == K


def test_builders_give_the_library_objects():
    s = scenario.load("microactuator-general-reset")
    C = scenario.build_controller(s.controller)
    ref = fh.paper.general_reset(0.08, 8 / 3 * 1e-4, 1 / 3)
    assert np.allclose(C.C_r, ref.C_r, rtol=1e-15)
    assert pytest.approx(ref.reset_map.K, rel=1e-15) == C.reset_map.K
    assert C.reset_map.c_r == pytest.approx(ref.reset_map.c_r, rel=1e-15)
    v = scenario.load("vehicle-fpi")
    loop = scenario.build_loop(v)
    assert len(loop.plant.subsystems) == 2
    assert isinstance(loop.plant.rule, fh.RandomSwitching)
    assert loop.plant.rule.seed == 7


def test_signal_rule_with_hysteresis_switches_on_the_control_sign():
    data = {
        "plant": {
            "subsystems": ["4.39/(s+0.1746)", "4.45/(s+0.445)"],
            "rule": {"kind": "signal", "signal": "u", "hysteresis": 0.01, "min_dwell": 0.5},
        },
        "controller": {"kind": "fpi", "kp": 0.15, "ki": 0.07, "lam": 0.71},
        "signals": {"reference": {"times": [0, 5, 30], "values": [0, 20, 0]}},
        "simulation": {"t_final": 60, "dt": 0.01, "memory": "oustaloup", "oustaloup": {"band": [1e-4, 1e3]}},
    }
    r = fh.simulate(
        scenario.build_loop(scenario.parse(data)), **scenario.simulate_kwargs(scenario.parse(data).simulation)
    )
    # brake (mode 1) after the reference drops to 0 at t = 30 s, throttle before
    assert r.mode[np.searchsorted(r.t, 20.0)] == 0
    assert 1 in r.mode[r.t > 30]
    assert r.switch_times.size >= 1


def test_noise_signal_is_seeded_and_held():
    data = with_("signals", {"noise": {"std": 0.1, "sample_time": 0.1, "seed": 3}})
    a = scenario.build_loop(scenario.parse(data)).noise
    b = scenario.build_loop(scenario.parse(data)).noise
    t = np.linspace(0, 2, 50)
    assert np.array_equal(a(t), b(t))
    assert np.std(a(np.linspace(0, 2, 2000))) > 0.03


def test_format_errors_paths_drop_union_tags():
    assert files._path(("controller", "fpi", "lam")) == "controller.lam"
    assert files._path(("specs", 0, "phase_margin", "omega")) == "specs[0].omega"
    assert files._path(("plant", "rule", "random", "mean_dwell")) == "plant.rule.mean_dwell"


def _documented_fragments() -> list[tuple[int, dict]]:
    """Each ```toml block of docs/scenarios.md completed to a runnable scenario with BASE."""
    import re
    import tomllib

    doc = (Path(__file__).parents[2] / "docs" / "scenarios.md").read_text()
    out = []
    for i, block in enumerate(re.findall(r"```toml\n(.*?)```", doc, re.S)):
        frag = tomllib.loads(block)
        data = json.loads(json.dumps(BASE))
        for k, v in frag.items():
            if k == "plant" and "rule" in v and "subsystems" not in v:
                v = {"subsystems": ["1/(s+1)", "2/(s+1)"], **v}
            if k == "simulation":
                v = {**BASE["simulation"], **v} if "t_final" not in v else v
            data[k] = v
        if data.get("simulation", {}).get("memory") == "oustaloup" and "oustaloup" not in data["simulation"]:
            data["simulation"]["oustaloup"] = {"band": [1e-3, 1e3]}
        out.append((i, data))
    return out


DOCUMENTED = _documented_fragments()


def test_the_docs_have_fragments():
    assert len(DOCUMENTED) >= 10


@pytest.mark.parametrize(("index", "data"), DOCUMENTED, ids=[f"fragment{i}" for i, _ in DOCUMENTED])
def test_every_documented_fragment_runs(index, data):
    """Every fragment validates *and* runs: build, simulate, analyze, discretise, tune (the
    ``num``/``den`` plant form validated but always failed to build)."""
    from frachybrid.scenario import build, run

    s = scenario.parse(data, "docs/scenarios.md")
    build.build_loop(s)
    res, _ = run.simulate(s)
    assert np.all(np.isfinite(res.y))
    run.analyze(s)
    if s.discrete is not None:
        build.build_discrete(s)
    if s.tuning is not None or s.specs:
        run.tune(s)
