"""`frachybrid reproduce`: files, JSON schema, embedded figures."""

from __future__ import annotations

import json
import re

import pytest

from frachybrid.cli import main

STATUSES = {"match", "close", "differs", "computed"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["reproduce", "--only", "microactuator", "--fast", "--quiet", "--out", str(out)]) == 0
    return out


def test_files_written(report):
    for name in ("report.html", "report.md", "results.json"):
        assert (report / name).stat().st_size > 500
    assert list(report.glob("*.png"))
    assert list(report.glob("*.svg"))


def test_json_schema(report):
    doc = json.loads((report / "results.json").read_text())
    assert doc["schema_version"] == 2
    assert doc["rule"].startswith("match:")
    assert doc["fast"] is True
    (ex,) = doc["examples"]
    assert ex["name"] == "microactuator"
    assert {"dt s", "t_final s", "memory"} <= set(ex["settings"])
    assert ex["findings"]
    for f in ex["findings"]:
        assert {
            "key",
            "quantity",
            "computed",
            "paper",
            "difference",
            "unit",
            "tolerance",
            "status",
            "reason",
        } <= set(f)
        assert f["status"] in STATUSES
        if f["status"] in ("close", "differs"):
            assert f["reason"]
    keys = {f["key"] for f in ex["findings"]}
    assert "microactuator.PI.overshoot" in keys
    pi = next(f for f in ex["findings"] if f["key"] == "microactuator.PI.overshoot")
    assert pi["status"] == "match"  # 36.30 % computed and printed
    table = ex["tables"]["Table II"]
    assert len(table["rows"]) == 6
    for fig in ex["figures"]:
        assert (report / fig["file"]).exists()
        assert (report / fig["file"].replace(".svg", ".png")).exists()
        assert len(fig["caption"]) > 20  # a caption, not a file name


def test_html_embeds_every_figure(report):
    page = (report / "report.html").read_text()
    srcs = re.findall(r"<img[^>]*src='([^']*)'", page)
    assert srcs
    assert all(s.startswith("data:image/png;base64,") and len(s) > 1000 for s in srcs)
    doc = json.loads((report / "results.json").read_text())
    assert len(srcs) == sum(len(e["figures"]) for e in doc["examples"])


def test_bad_options(tmp_path, capsys):
    assert main(["reproduce", "--only", "moon", "--out", str(tmp_path), "--quiet"]) == 2
    assert "unknown example" in capsys.readouterr().err


def test_html_anchors_status_colours_and_no_external_url(report):
    page = (report / "report.html").read_text()
    links = re.findall(r"href='#([^']+)'", page)
    ids = set(re.findall(r"id='([^']+)'", page))
    assert "microactuator" in " ".join(links)  # the table of contents
    assert [a for a in links if a.startswith("finding-")], "the summary links to the rows that differ"
    assert all(a in ids for a in links)
    assert not re.search(r"(src|href)=['\"]https?://", page)
    assert "nth-child" not in page  # only the status column is coloured, by class
    assert "class='status-differs'" in page
    assert "<em>Hybrid" in page
    assert "*Hybrid" not in page
    assert "nan" not in re.sub(r"<img[^>]*>", "", page).split()
    doc = json.loads((report / "results.json").read_text())
    prov = doc["provenance"]
    assert prov["packages"]["numpy"]
    assert prov["packages"]["scipy"]
    assert prov["date_utc"]
    assert "git commit" in page


def test_numerical_noise_prints_as_zero():
    from frachybrid.report.build import _fmt

    assert _fmt(6.66e-14) == "0"
    assert _fmt(-2.93e-13) == "0"
    assert _fmt(float("nan")) == "not reached"
    assert _fmt(0.5) == "0.5"
