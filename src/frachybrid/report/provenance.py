"""Where a report came from: versions, date, git commit, command line."""

from __future__ import annotations

import datetime as _dt
import platform
import subprocess
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["package_versions", "provenance"]

#: The numerical packages whose versions a report records (mpmath: the starting weights of ill-conditioned
#: start-up blocks; pyFFTW, when installed: the FFT back-end of the history sums, else null).
PACKAGES = ("numpy", "scipy", "numba", "control", "matplotlib", "pandas", "pydantic", "mpmath", "pyfftw")


def _version(pkg: str) -> str | None:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


@cache
def _package_versions() -> tuple[tuple[str, str | None], ...]:
    """The installed versions, read once per process (9 metadata look-ups took 25-53 ms per sweep)."""
    from frachybrid import __version__

    own = (("frachybrid", __version__), ("python", platform.python_version()))
    return (*own, *((p, _version(p)) for p in PACKAGES))


def package_versions() -> dict[str, str | None]:
    """frachybrid's, Python's and :data:`PACKAGES`' versions, read once per process.

    Returns
    -------
    dict
        Name -> version (None for a package that is not installed).

    Examples
    --------
    >>> from frachybrid.report.provenance import package_versions
    >>> package_versions()["frachybrid"]
    '0.1.0'
    """
    return dict(_package_versions())


@cache
def _git_commit() -> str | None:
    """The commit of the source tree frachybrid runs from, when it is a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    text = out.stdout.strip()
    return text if out.returncode == 0 and len(text) == 40 else None


def provenance(command: str | None = None) -> dict[str, Any]:
    """Versions of frachybrid, Python and the numerical packages; UTC date; git commit; command."""
    versions = package_versions()
    return {
        "frachybrid": versions["frachybrid"],
        "python": versions["python"],
        "packages": {p: versions[p] for p in PACKAGES},
        "date_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S"),
        "git_commit": _git_commit(),
        "command": command,
        "platform": platform.platform(),
    }
