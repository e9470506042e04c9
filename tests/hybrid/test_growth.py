"""Divergence, honestly (issue 27): growth judged against the loop's own scale, with the closed-loop
verdict of a linear loop; the stop bound scales with the loop; a subnormal dt is refused."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.hybrid.growth import GROWTH_LIMIT


def _sim(*args, **kwargs):
    with pytest.warns(fh.DivergenceWarning, match="grew"):
        return fh.simulate(*args, **kwargs)


@pytest.mark.parametrize(("plant", "k"), [("1/(s-1)", 0.5), ("1/(s-1)", -5.0), ("1/(s^0.5-1)", 0.5)])
def test_an_unstable_loop_is_flagged_long_before_the_stop_bound(plant, k):
    """``1/(s-1)`` with P = 0.5 ends at y = 5e21 over 100 s: it was reported as not diverged."""
    r = _sim(fh.Loop(plant, k), 30.0, 0.01)
    assert r.diverged is None  # not stopped ...
    assert r.growth.verdict == "unstable"  # ... but flagged, with the evidence
    assert r.growth.closed_loop == "unstable"
    assert r.growth.flagged
    assert r.growth.ratio == pytest.approx(np.max(np.abs(r.y[r.t >= 27.0])))


def test_a_short_run_of_an_unstable_loop_is_flagged_by_its_verdict():
    r = _sim(fh.Loop("1/(s-1)", 0.5), 0.5, 0.01)
    assert r.growth.ratio < 2  # it has hardly grown yet
    assert r.growth.verdict == "unstable"


@pytest.mark.parametrize(
    ("plant", "controller"),
    [("1/(s+1)", fh.fpi(1, 1, 0.5)), ("1/(s-1)", fh.pid(1.6, 18.5)), ("3e6/(s^2+1810*s+1e6)", 0.08)],
)
@pytest.mark.parametrize("reference", [1e-200, 1.0, 1e200])
def test_a_stable_loop_is_bounded_at_any_scale(plant, controller, reference):
    """A reference of 1e200 stopped the run at its first step ("fewer than two samples")."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", fh.DivergenceWarning)
        r = fh.simulate(fh.Loop(plant, controller, reference=reference), 5.0, 1e-3)
    assert r.diverged is None
    assert r.growth.verdict == "bounded"
    assert r.growth.closed_loop == "stable"
    assert r.growth.scale == reference
    assert 0.1 < r.growth.ratio < 2.0  # of order one, at every scale
    assert np.isfinite(r.metrics()["iae"])


def test_growth_of_a_reset_loop_is_judged_by_its_output():
    """No linear verdict applies to a reset loop; its growth ratio decides."""
    C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing("rising"))
    with pytest.warns(fh.DivergenceWarning, match="grew"):
        r = fh.simulate(fh.Loop("1/(s^2+0.2*s+1)", C), 40.0, 1e-2)
    assert r.growth.closed_loop is None
    assert "reset controller" in r.growth.reason
    assert r.growth.verdict == "growing"
    assert r.growth.ratio > GROWTH_LIMIT
    bounded = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 20.0, 1e-2)
    assert bounded.growth.verdict == "bounded"


def test_the_stop_bound_is_relative_to_the_loops_scale():
    with pytest.warns(fh.DivergenceWarning, match="exceeded 1e\\+100"):
        r = fh.simulate(fh.Loop("1/(s-1)", 0.5), 2000.0, 0.1)
    assert r.diverged is not None
    assert r.growth.verdict == "stopped"
    # stopped near 1e100 x scale: the last kept sample is below it, the next one above
    assert 1e95 < np.max(np.abs(r.x_plant)) <= 1e100
    with pytest.warns(fh.DivergenceWarning, match="exceeded 1e\\+200"):
        big = fh.simulate(fh.Loop("1/(s-1)", 0.5, reference=1e100), 2000.0, 0.1)
    assert 1e195 < np.max(np.abs(big.x_plant)) <= 1e200


def test_a_subnormal_dt_is_refused_not_reported_as_diverged():
    """``dt = 5e-324`` stopped at the first step and reported ``diverged = 5e-324``."""
    with pytest.raises(fh.SolverError, match=r"dt = 5e-324 s is below the supported time scale"):
        fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 1e-322, 5e-324)


def test_metrics_of_a_run_stopped_at_its_start_say_so():
    from frachybrid.metrics import step_metrics

    one = np.zeros(1)
    with pytest.raises(fh.AnalysisError, match=r"the run holds 1 sample\(s\), fewer than two"):
        step_metrics(one, one, one, one, one)


def test_sweeps_flag_growth():
    from frachybrid.sweeps.core import _eval_metrics

    with pytest.warns(fh.DivergenceWarning):
        r = fh.simulate(fh.Loop("1/(s-1)", -5.0), 10.0, 0.01)
    row = _eval_metrics(None, r)
    assert row["diverged"] is True
    assert row["growth_verdict"] == "unstable"
    assert row["growth"] > 1e15
