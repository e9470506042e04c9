"""The design page's Bokeh views without a browser: what each update puts in the models."""

from __future__ import annotations

import pytest

import frachybrid as fh

pytest.importorskip("bokeh")

from frachybrid.app.design import COLORS, _BodeViews


def _curves(n: int) -> list[tuple[fh.BodeData, fh.Margins]]:
    K = fh.fpi(0.15, 0.07, 0.71)
    plants = [fh.tf(f"4.39/(s+{0.1 + 0.2 * k:g})") for k in range(n)]
    return [(fh.bode(K * g), fh.margins(K * g)) for g in plants]


def _visible(views: _BodeViews) -> int:
    return sum(1 for r in views.mag.renderers if r.visible and r.data_source in views.lines)


@pytest.mark.parametrize("counts", [(2, 3, 1), (1, 6, 2), (3, 3, 0), (7, 2)])
def test_bode_lines_are_made_when_needed_and_the_legend_lists_only_the_drawn_ones(counts):
    views = _BodeViews()
    assert views.lines == []  # no line before a design
    assert all(r.data_source in (views.gm, views.marks) for r in views.mag.renderers + views.ph.renderers)
    made = 0
    for n in counts:
        views.update(_curves(n))
        made = max(made, min(n, len(COLORS)))
        assert len(views.lines) == made  # never more pairs than the largest design had
        shown = min(n, len(COLORS))
        assert _visible(views) == shown
        labels = [item.label.value for item in views._legend.items]
        assert labels == [f"K·G{k + 1}" for k in range(shown)]
        for item, src in zip(views._legend.items, views.lines, strict=False):
            assert item.renderers[0].data_source is src
        assert len(views.marks.data["w"]) == shown  # one PM mark per drawn subsystem
