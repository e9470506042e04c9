"""Discrete-time controllers: discretisation of fractional and reset controllers, C export.

>>> import frachybrid as fh
>>> Kd = fh.discretize(fh.fpi(0.067, 13.4, 0.75), 1e-3, "oustaloup-tustin")
>>> Kd.error_report(band=(0.1, 300.0)).gain_db < 0.5
True
"""

from frachybrid.discrete.controller import DiscreteController, ErrorReport, discretize
from frachybrid.discrete.methods import (
    DISCRETIZATION_METHODS,
    AlAlaouiCFE,
    GLDiscretization,
    OustaloupTustin,
    TustinCFE,
    get_discretization,
)

__all__ = [
    "DISCRETIZATION_METHODS",
    "AlAlaouiCFE",
    "DiscreteController",
    "ErrorReport",
    "GLDiscretization",
    "OustaloupTustin",
    "TustinCFE",
    "discretize",
    "get_discretization",
]
