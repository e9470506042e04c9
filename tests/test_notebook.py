"""Notebook display: ``_repr_html_`` summaries (no array dumps) and ``to_pandas`` with the grid as index."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import frachybrid as fh

K = fh.fpi(0.15, 0.07, 0.71)
G = [fh.tf("4.39/(s+0.1746)"), fh.tf("4.45/(s+0.445)")]


def _results():
    sim = fh.simulate(fh.Loop(G[0], fh.clegg(0.2, 0.8)), 5.0, 0.01)
    return {
        "margins": fh.margins(K * G[0]),
        "stability": fh.stability((K * G[0]).feedback()),
        "quadratic": fh.quadratic_stability(G, K),
        "step": fh.step(K * G[0], 5.0, 0.01),
        "simulation": sim,
        "tuning": fh.tune_switching(G, "fpi", phase_margin=80, crossover=0.8, n_starts=2),
        "loop": fh.Loop(G[0], fh.clegg(0.2, 0.8)),
        "metrics": sim.metrics(),
        "pseudo_sensitivity": fh.pseudo_sensitivity(fh.Loop(G[0], fh.clegg(0.2)), np.logspace(-2, 1, 30)),
    }


@pytest.fixture(scope="module")
def results():
    return _results()


@pytest.mark.parametrize(
    "name",
    [
        "margins",
        "stability",
        "quadratic",
        "step",
        "simulation",
        "tuning",
        "loop",
        "metrics",
        "pseudo_sensitivity",
    ],
)
def test_repr_html_is_a_summary_table(results, name):
    page = results[name]._repr_html_()
    assert page.startswith("<div><b>")
    assert "<table" in page
    assert "array(" not in page
    assert "[[" not in page
    assert "nan" not in page
    assert len(page) < 5000


@pytest.mark.parametrize("name", ["margins", "stability", "quadratic", "step", "simulation", "tuning"])
def test_to_pandas_everywhere(results, name):
    assert isinstance(results[name].to_pandas(), pd.DataFrame)


@pytest.mark.parametrize("name", ["loop", "simulation"])
def test_plain_repr_is_one_short_line(results, name):
    text = repr(results[name])
    assert "\n" not in text
    assert len(text) < 200
    assert "array(" not in text


def test_time_and_frequency_are_the_index():
    r = fh.step(G[0], 1.0, 0.01)
    s = fh.simulate(fh.Loop(G[0], K), 1.0, 0.01)
    assert r.to_pandas().index.name == "t"
    assert s.to_pandas().index.name == "t"
    assert "t" not in s.to_pandas().columns
    b = fh.bode(G[0], [0.1, 1.0]).to_pandas()
    n = fh.nyquist(G[0], [0.1, 1.0]).to_pandas()
    assert b.index.name == n.index.name == "omega"
    assert np.allclose(n["magnitude"], 10 ** (b["magnitude_db"] / 20))


def test_nyquist_plot_zooms_on_the_critical_point():
    from frachybrid.plotting.frequency import detached_figures

    with detached_figures():
        ax = fh.nyquist(K * G[0]).plot().axes[0]
        assert ax.get_xlim() == (-3.0, 3.0)
        ax2 = fh.nyquist(K * G[0]).plot(zoom=None).axes[0]
        assert ax2.get_xlim()[1] > 100
        texts = [t.get_text() for t in ax.texts]
    assert any(t.startswith("PM 80.7") for t in texts)
