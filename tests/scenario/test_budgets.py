"""Sizes are checked before any work, against stated budgets, with typed errors naming the field (issue 27,
security 2 and 3): reset instants, noise samples, nesting, file size, scheduled Zeno, shipped names."""

from __future__ import annotations

import re
import subprocess
import sys
import time
import warnings

import pytest

import frachybrid as fh
from frachybrid import scenario
from frachybrid.hybrid.reset_controllers import MAX_SCHEDULED
from frachybrid.scenario.files import MAX_NESTING


@pytest.mark.parametrize(("period", "offset"), [(1e-300, 0.0), (1e-3, -1e308), (1e-12, 0.0)])
def test_periodic_resets_beyond_the_budget_are_refused_before_any_work(period, offset):
    c = fh.FixedInstants(period=period, offset=offset)
    with pytest.raises(fh.ModelError, match=re.escape(f"more than MAX_SCHEDULED = {MAX_SCHEDULED:.0e}")):
        c.instants(0.02)


def test_periodic_instants_are_the_loops_ones():
    c = fh.FixedInstants(period=1e-3, offset=0.5e-3)
    assert c.instants(0.005) == pytest.approx([1.5e-3, 2.5e-3, 3.5e-3, 4.5e-3])
    assert fh.FixedInstants(period=1e-3, offset=1e308).instants(0.01) == []
    assert fh.FixedInstants(period=0.3, offset=-1.0).instants(1.0) == pytest.approx([0.2, 0.5, 0.8])


@pytest.mark.parametrize("on_zeno", ["regularize", "stop", "raise"])
def test_resets_faster_than_dt_are_zeno_up_front(on_zeno):
    """Periodic resets every 1e-7 s with dt = 2e-7 s are chattering by construction: flagged before
    the run (they took 14 s, stepping to each of 2e5 instants)."""
    C = fh.reset_pi(0.08, 8 / 3 * 1e-4, condition=fh.FixedInstants(period=1e-7))
    loop = fh.Loop("3e6/(s^2+1810*s+1e6)", C)
    t0 = time.perf_counter()
    if on_zeno == "raise":
        with pytest.raises(fh.ZenoError, match="scheduled reset events chattering"):
            fh.simulate(loop, 0.002, 2e-7, on_zeno=on_zeno)
        return
    with pytest.warns(fh.ZenoWarning, match="scheduled reset events chattering"):
        r = fh.simulate(loop, 0.002, 2e-7, on_zeno=on_zeno)
    assert time.perf_counter() - t0 < 30  # a safety net against the hang, not a timing assertion
    assert r.zeno is not None
    assert r.zeno.kind == "chattering"
    if on_zeno == "stop":
        assert r.t[-1] == pytest.approx(r.zeno.time)
    else:
        gaps = [b - a for a, b in zip(r.reset_times[13:], r.reset_times[14:], strict=False)]
        assert min(gaps) >= 10 * 2e-7 * (1 - 1e-9)  # the default dwell, 10 dt


def test_resets_slower_than_dt_are_not_zeno():
    C = fh.reset_pi(0.08, 8 / 3 * 1e-4, condition=fh.FixedInstants(period=1e-5))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = fh.simulate(fh.Loop("3e6/(s^2+1810*s+1e6)", C), 0.001, 2e-7)
    assert r.zeno is None
    assert r.reset_times.size == 99


def _noisy(sample_time: float) -> scenario.Scenario:
    return scenario.Scenario.model_validate(
        {
            "plant": {"model": "1/(s+1)"},
            "controller": {"kind": "pid", "kp": 1.0, "ki": 1.0},
            "signals": {"noise": {"std": 0.1, "sample_time": sample_time}},
            "simulation": {"t_final": 8.0, "dt": 1e-3},
        }
    )


@pytest.mark.parametrize("sample_time", [1e-10, 1e-300])
def test_noise_samples_beyond_the_budget_name_the_field(sample_time):
    with pytest.raises(fh.ModelError, match=r"signals.noise.sample_time: .* more than MAX_NOISE_SAMPLES"):
        scenario.build_loop(_noisy(sample_time))


@pytest.mark.parametrize("fmt", ["toml", "json"])
def test_deep_nesting_is_a_scenario_error(tmp_path, fmt):
    f = tmp_path / f"deep.{fmt}"
    if fmt == "toml":
        f.write_text("a = " + "[" * 3000 + "]" * 3000 + "\n", encoding="utf-8")
    else:
        f.write_text('{"a": ' + "[" * 3000 + "]" * 3000 + "}", encoding="utf-8")
    with pytest.raises(fh.ScenarioError, match=f"nested deeper than MAX_NESTING = {MAX_NESTING}"):
        scenario.load(str(f))
    with pytest.raises(fh.ScenarioError, match="nested deeper"):
        scenario.parse({"a": [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]})


def test_a_huge_file_is_refused(tmp_path):
    f = tmp_path / "big.toml"
    f.write_text("# " + "x" * (2 << 20) + "\n", encoding="utf-8")
    with pytest.raises(fh.ScenarioError, match="MAX_FILE_BYTES"):
        scenario.load(str(f))


@pytest.mark.parametrize(
    "name", ["../../etc/passwd", "../data/servo-pi", "/etc/passwd", "servo-pi/../x", "a b"]
)
def test_shipped_names_are_names_not_paths(name):
    with pytest.raises(fh.ScenarioError, match="no such file or shipped scenario"):
        scenario.shipped_text(name)
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "scenarios", name], capture_output=True, text=True, check=False
    )
    assert p.returncode == 2
    assert p.stdout == ""
