"""
Pseudo-sensitivity of a PI+CgLp loop
====================================

The closed loop's peak error for unit sinusoids against the base linear loop's ``|S|``; crosses
mark frequencies where the loop resets more than twice per period.
"""

import numpy as np

import frachybrid as fh

d = fh.cglp_design(25.0, 3.0)
C = fh.pi_cglp(2.69284, 0.3, d.omega_r, d.omega_f, d.gamma)
ps = fh.pseudo_sensitivity(fh.Loop("1/(s*(0.1*s+1))", C), np.logspace(-1, 2, 300))
fig = ps.plot()
