"""Simulation results: events, metrics as a typed record, pandas, plots."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh


@pytest.fixture(scope="module")
def result():
    return fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 10.0, 1e-2)


def test_metrics_are_a_typed_record_with_mapping_access(result):
    m = result.metrics()
    assert isinstance(m, fh.StepMetrics)
    assert m["overshoot_pct"] == m.overshoot_pct
    assert set(m) >= {"ise", "iae", "itae", "max_u", "overshoot_pct", "rise_time", "limit_cycle"}
    assert isinstance(m.limit_cycle, fh.LimitCycle)
    assert m["limit_cycle"]["detected"] == m.limit_cycle.detected
    assert dict(m)["ise"] == m.ise


def test_metric_text_for_undefined_values():
    m = fh.simulate(fh.Loop("1/(s+1)", fh.pid(0.1, 0.0)), 2.0, 1e-2).metrics()
    assert math.isnan(m.first_reach_time)  # y -> 0.09, never reaches r = 1
    assert m.text("first_reach_time") == "not reached"


def test_event_records_and_times(result):
    assert result.switch_times.size == 0
    assert result.reset_times.size == len([e for e in result.events if e.kind == "reset"])
    ev = result.events[0]
    assert ev.state_before.shape == ev.state_after.shape == (2,)


def test_pandas_and_plot(result):
    df = result.to_pandas()
    assert df.index.name == "t"
    assert {"r", "y", "u", "e", "mode", "xp0", "xc0"} <= set(df.columns)
    assert result.plot() is not None


def test_events_are_marked_in_the_table():
    """At an event t appears twice; the second row is marked, so the left limits have a unique t."""
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 10.0, 1e-2)
    df = r.to_pandas()
    assert int(df["after_event"].sum()) == len(r.events)
    left = df[~df["after_event"]]
    assert left.index.is_unique
    np.testing.assert_allclose(df[df["after_event"]].index.to_numpy(), [ev.time for ev in r.events])
    np.testing.assert_allclose(df[df["after_event"]]["xc0"].to_numpy(), 0.0, atol=1e-12)  # reset to zero
