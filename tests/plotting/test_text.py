"""User text in figures is drawn as typed, and figure files are written whole or not at all (issue 27:
a name or units ``$\\frac{$`` made ``simulate --plot`` and ``report`` raise matplotlib's ValueError,
and ``report`` left a partial ``bode.png`` behind)."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid.plotting.frequency import detached_figures
from frachybrid.plotting.text import literal, save_figure

HOSTILE = ["$\\frac{$", "$", "a$b$c", "\\$x$", "$^$_$", "50 $/h (µm)", "$\\alpha$"]


def _render(fig) -> None:
    fig.savefig(io.BytesIO(), format="png", dpi=40)


def _texts(fig) -> list[str]:
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    return out


@pytest.mark.parametrize("text", HOSTILE)
def test_simulation_and_bode_plots_draw_any_label(text):
    r = fh.simulate(fh.Loop("1/(s+1)", fh.fpi(1, 1, 0.5)), 1.0, 0.01)
    with detached_figures():
        fig = r.plot(label=text, y_label=text, u_label=text, time_unit=text)
        _render(fig)
        assert literal(text) in _texts(fig)
        bode = fh.bode("1/(s+1)").plot(label=text)
        _render(bode)
        nyq = fh.nyquist("1/(s+1)").plot(label=text)
        _render(nyq)


@given(st.text(min_size=1, max_size=12))
@settings(max_examples=60, deadline=None)
@pytest.mark.filterwarnings("ignore:Glyph .* missing from font")
def test_any_label_renders(text):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.subplots()
    ax.plot([0, 1], label=literal(text))
    ax.set_title(literal(text))
    ax.legend()
    _render(fig)  # a missing glyph is a warning (filtered); a mathtext parse error would raise


def test_a_figure_that_cannot_render_leaves_no_file(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure()
    fig.subplots().set_title("$\\frac{$")  # unescaped: matplotlib cannot parse it
    target = tmp_path / "bode.png"
    with pytest.raises(ValueError):
        save_figure(fig, target, dpi=40)
    assert list(tmp_path.iterdir()) == []
    good = Figure()
    good.subplots().plot([0, 1])
    save_figure(good, target, dpi=40)
    assert target.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["bode.png"]


@pytest.mark.parametrize("command", ["simulate", "report"])
def test_hostile_names_and_units_through_the_cli(tmp_path, command):
    text = (
        'name = "$\\\\frac{$ stage"\n'
        'description = "a $ b $"\n'
        'units = { output = "$\\\\frac{$ (µm)", control = "$V$$" }\n'
        '[plant]\nmodel = "1/(s+1)"\n'
        '[controller]\nkind = "fpi"\nkp = 1.0\nki = 1.0\nlam = 0.5\n'
        "[simulation]\nt_final = 1.0\ndt = 0.01\n"
    )
    path = tmp_path / "hostile.toml"
    path.write_text(text)
    out = tmp_path / "out"
    if command == "simulate":
        args = ["simulate", str(path), "--plot", str(tmp_path / "run.png")]
    else:
        args = ["report", str(path), "--out", str(out)]
    proc = subprocess.run(
        [sys.executable, "-m", "frachybrid", *args], capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr
    if command == "simulate":
        assert (tmp_path / "run.png").stat().st_size > 0
    else:
        assert {p.name for p in out.iterdir()} >= {"bode.png", "response.png"}
        assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
