"""Modules imported on first use, so that ``import frachybrid`` stays light.

``lazy_module("scipy.fft")`` returns the module itself when it is already imported, else a small
proxy that imports it when one of its attributes is first read (under a lock, so two threads
reaching it at once both see the whole module; :class:`importlib.util.LazyLoader` is not
thread-safe before Python 3.12).  numba, scipy.optimize, scipy.stats, scipy.special,
scipy.signal and matplotlib are loaded this way (or inside the functions that need them).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import threading
from types import ModuleType
from typing import Any

__all__ = ["control_types", "lazy_module"]


class _LazyModule(ModuleType):
    """Stands for a module until an attribute is read; then imports it and forwards."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.__dict__["_lazy_lock"] = threading.RLock()
        self.__dict__["_lazy_target"] = None

    def _lazy_load(self) -> ModuleType:
        target = self.__dict__["_lazy_target"]
        if target is None:
            with self.__dict__["_lazy_lock"]:
                target = self.__dict__["_lazy_target"]
                if target is None:
                    target = importlib.import_module(self.__name__)
                    self.__dict__["_lazy_target"] = target
        return target

    def __getattr__(self, attr: str) -> Any:
        value = getattr(self._lazy_load(), attr)
        self.__dict__[attr] = value  # later reads are plain attribute lookups
        return value


def lazy_module(name: str) -> ModuleType:
    """The module ``name``, imported when an attribute is first read."""
    have = sys.modules.get(name)
    if have is not None:
        return have
    if importlib.util.find_spec(name) is None:  # pragma: no cover - a missing dependency
        raise ImportError(f"no module named {name!r}")
    return _LazyModule(name)


def control_types() -> tuple[type, ...]:
    """python-control's ``(TransferFunction, StateSpace)`` if python-control is imported, else ``()``.

    An object can only be a python-control model when python-control is already imported, so a
    type check that finds nothing there costs nothing (importing it takes about a second); use
    this before ``import control`` where only the check needs it.
    """
    control = sys.modules.get("control")  # lazy_module's proxies are never put there
    if control is None:
        return ()
    return (control.TransferFunction, control.StateSpace)
