"""What a sampled-data loop needs from a discrete controller: the protocol :mod:`frachybrid.discrete`
implements.

:mod:`frachybrid.hybrid` runs a discrete controller behind a zero-order hold without knowing how it
is built.  A controller that is an instance of :class:`SampledController` (``Ts`` in seconds and a
fresh :meth:`~SampledController.runner` per simulation) is simulated as a sampled-data loop; its
runner's ``update(t, e, r, x_p) -> (u, reset fired)`` is called at every sample.  A runner that is a
:class:`LinearSampleRunner` also offers its sections or taps, so the one-pass paths of
:mod:`frachybrid.hybrid.sampling` run it in compiled code; any other runner is called from Python.

The dependency points one way: :mod:`frachybrid.discrete` imports this module, never the reverse.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import NDArray

__all__ = ["LinearSampleRunner", "SampleRunner", "SampledController"]


class SampleRunner(ABC):
    """One simulation's evaluator of a discrete controller (it keeps the controller's state)."""

    @abstractmethod
    def update(self, t: float, e: float, r: float, xp: NDArray[np.float64]) -> tuple[float, bool]:
        """One sample at ``t`` (s) with error ``e``, reference ``r`` and plant state ``xp``:
        the new held output and whether a reset fired."""


class LinearSampleRunner(SampleRunner):
    """A linear discrete controller as second-order sections or as taps (compiled one-pass runs)."""

    @property
    @abstractmethod
    def n_sections(self) -> int | None:
        """Second-order sections (``None`` for the taps form)."""

    @abstractmethod
    def compiled(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(sections, taps_b, taps_a, state)`` in the layout of
        :func:`frachybrid.timesim.kernels.sampled_lti`."""


class SampledController(ABC):
    """A discrete controller with sampling period ``Ts`` (s) that a loop runs behind a zero-order hold."""

    Ts: float

    @abstractmethod
    def runner(self) -> SampleRunner:
        """A fresh evaluator for one simulation."""
