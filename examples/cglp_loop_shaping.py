"""Frequency-domain reset design: a PI+CgLp for a motor position loop, checked against simulation.

Run: ``python examples/cglp_loop_shaping.py``.

1. ``fh.cglp_design`` gives a CgLp with 25° of first-harmonic phase lead at the crossover
   ω_c = 3 rad/s at unit first-harmonic gain (closed-form HOSIDF, Brent's method on γ);
2. a PI (corner ω_c/10) sets the loop gain to 1 at ω_c; the first-harmonic phase margin exceeds
   the base linear loop's by the lead plus the lag of the CgLp's base low-pass;
3. ``fh.pseudo_sensitivity`` gives the closed loop's peak error for unit sinusoids against the base
   linear loop's |S|, and where two resets per period fail;
4. one frequency is simulated exactly (``memory="keep"``, 40 periods) and compared.
"""

from __future__ import annotations

import math

import numpy as np

import frachybrid as fh

PLANT = "1/(s*(0.1*s+1))"
WC, LEAD = 3.0, 25.0


def main() -> None:
    d = fh.cglp_design(LEAD, WC)
    N = fh.describing_function(d.element(), [WC])[0]
    print(f"CgLp: omega_r {d.omega_r:g}, omega_f {d.omega_f:g} rad/s, gamma {d.gamma:.5f}, k {d.k:.5f}")
    print(f"CgLp first harmonic at {WC:g} rad/s: gain {abs(N):.6f}, lead {math.degrees(np.angle(N)):.4f} deg")
    P = complex(fh.tf(PLANT).freqresp([WC])[0])
    pi = 1 + (WC / 10) / (1j * WC)
    kp = 1 / abs(P * pi * N)
    C = fh.pi_cglp(kp * d.k, WC / 10, d.omega_r, d.omega_f, d.gamma)
    L1 = P * fh.describing_function(C, [WC])[0]
    base = P * complex(C.base().freqresp([WC])[0])
    print(f"kp {kp * d.k:.5f}: |N_1 P| at {WC:g} rad/s = {abs(L1):.6f}")
    print(
        f"phase margin: base linear {180 + math.degrees(np.angle(base)):.2f} deg, "
        f"first harmonic {180 + math.degrees(np.angle(L1)):.2f} deg"
    )
    loop = fh.Loop(PLANT, C)
    w = np.logspace(-1, 2, 300)
    ps = fh.pseudo_sensitivity(loop, w)
    k, kl = ps.valid_peak_index(), int(np.argmax(np.abs(ps.linear)))
    print(
        f"peak |S_inf| (two resets) {20 * math.log10(ps.magnitude[k]):.3f} dB at {w[k]:.3g} rad/s; "
        f"peak linear |S| {20 * math.log10(abs(ps.linear[kl])):.3f} dB at {w[kl]:.3g} rad/s"
    )
    bad = w[~ps.two_resets]
    print(
        "more than two resets per period: "
        + (f"{bad.min():.3g} to {bad.max():.3g} rad/s" if bad.size else "nowhere")
    )
    wk = WC
    T = 2 * math.pi / wk
    res = fh.simulate(fh.Loop(PLANT, C, reference=lambda t: np.sin(wk * t)), 40 * T, T / 2000, memory="keep")
    peak = float(np.max(np.abs(res.e[res.t >= 39 * T])))
    one = fh.pseudo_sensitivity(loop, [wk])
    print(
        f"at {wk:g} rad/s: pseudo-sensitivity {one.magnitude[0]:.5f}, simulated peak {peak:.5f}, "
        f"relative difference {abs(one.magnitude[0] - peak) / peak:.1e}"
    )


if __name__ == "__main__":
    main()
