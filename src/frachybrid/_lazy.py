"""Modules imported on first use, so that ``import frachybrid`` stays light.

``lazy_module("scipy.optimize")`` returns the module object at once and executes it when one of
its attributes is first read (:class:`importlib.util.LazyLoader`).  A module that is already
imported is returned as it is.  numba, scipy.optimize, scipy.stats, scipy.special, scipy.signal
and matplotlib are loaded this way (or inside the functions that need them).
"""

from __future__ import annotations

import importlib.util
import sys
import threading
from types import ModuleType

__all__ = ["lazy_module"]

_LOCK = threading.Lock()


def lazy_module(name: str) -> ModuleType:
    """The module ``name``, executed when an attribute is first read."""
    with _LOCK:
        have = sys.modules.get(name)
        if have is not None:
            return have
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:  # pragma: no cover - a missing dependency
            raise ImportError(f"no module named {name!r}")
        loader = importlib.util.LazyLoader(spec.loader)
        spec.loader = loader
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        loader.exec_module(module)
        return module
