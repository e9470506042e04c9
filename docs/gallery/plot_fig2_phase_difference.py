"""
The paper's Fig. 2: quadratic stability of the switched vehicle loop
=====================================================================

The phase difference of the two closed-loop characteristic polynomials for the paper's FPI: the
switched loop is quadratically stable while it stays below 90°.
"""

import frachybrid as fh

K = fh.fpi(0.15, 0.07, 0.71)
rep = fh.quadratic_stability(["4.39/(s+0.1746)", "4.45/(s+0.445)"], K)
print(f"max phase difference {rep.max_phase_difference:.2f}°, stable: {rep.is_quadratically_stable}")
fig = rep.plot()
