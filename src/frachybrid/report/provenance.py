"""Where a report came from: versions, date, git commit, command line."""

from __future__ import annotations

import datetime as _dt
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["provenance"]

#: The numerical packages whose versions a report records (mpmath: the starting weights of ill-conditioned
#: start-up blocks; pyFFTW, when installed: the FFT back-end of the history sums, else null).
PACKAGES = ("numpy", "scipy", "numba", "control", "matplotlib", "pandas", "pydantic", "mpmath", "pyfftw")


def _version(pkg: str) -> str | None:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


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
    from frachybrid import __version__

    return {
        "frachybrid": __version__,
        "python": platform.python_version(),
        "packages": {p: _version(p) for p in PACKAGES},
        "date_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S"),
        "git_commit": _git_commit(),
        "command": command,
        "platform": platform.platform(),
    }
