"""
The paper's Fig. 5: zero-crossing reset strategies on the PZT micro-actuator
=============================================================================

PI, PCI and the general reset of Table II, simulated exactly.
"""

from frachybrid.scenario import load, run

fig = None
for name in ("microactuator-pi", "microactuator-pci", "microactuator-general-reset"):
    res = run.simulate(load(name))[0]
    fig = res.plot(label=name, fig=fig, time_scale=1e3, time_unit="ms", y_label="position (µm)")
