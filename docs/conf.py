"""Sphinx configuration of the frachybrid documentation (built offline: ``sphinx-build -W docs out``)."""

from __future__ import annotations

import frachybrid

project = "frachybrid"
author = "the frachybrid developers"
release = version = frachybrid.__version__
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]
autosummary_generate = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"  # the numpydoc sections give the types; signatures stay readable
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
exclude_patterns = ["_build", "scenarios.md", "img"]
html_theme = "alabaster"
html_static_path: list[str] = []
html_theme_options = {"description": "fractional-order hybrid control", "fixed_sidebar": False}
html_show_sphinx = False  # no footer links out of the site
html_show_sourcelink = False
templates_path: list[str] = []
sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "auto_gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "show_signature": False,
    "remove_config_comments": True,
}
suppress_warnings = ["config.cache"]


def _write_api_page() -> None:
    """``api.rst``: an autosummary of every name in ``frachybrid.__all__`` (never out of date)."""
    from pathlib import Path

    names = sorted((n for n in frachybrid.__all__ if n != "__version__"), key=str.lower)
    text = "\n".join(
        [
            "API reference",
            "=============",
            "",
            "Every public name of ``frachybrid`` (``import frachybrid as fh``).",
            "",
            ".. currentmodule:: frachybrid",
            "",
            ".. autosummary::",
            "   :toctree: api",
            "",
            *(f"   {n}" for n in names),
            "",
        ]
    )
    page = Path(__file__).with_name("api.rst")
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


_write_api_page()
