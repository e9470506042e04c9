"""The paper's examples computed from their stated models, one module per example.

Each example (:class:`~frachybrid.report.examples.common.Example`) takes its plants and controllers
from the shipped scenario files (``frachybrid scenarios``), its printed values from
``printed/<example>.toml`` (digits as printed), and owns its computation (``run``) and its figures.
Nothing here is tuned toward a printed number.
"""

from frachybrid.report.examples import memory, microactuator, servo, vehicle
from frachybrid.report.examples.common import PRINTED, Example, ExampleResult

__all__ = ["EXAMPLES", "PRINTED", "Example", "ExampleResult"]

#: The examples by name, in the paper's order; then the chapter on the paper's open question.
EXAMPLES: dict[str, Example] = {m.EXAMPLE.name: m.EXAMPLE for m in (vehicle, microactuator, servo, memory)}
