"""Figures of the reproduced examples (plotting only; the data come from :mod:`frachybrid.report.examples`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from frachybrid.plotting.frequency import _figure
from frachybrid.plotting.lines import envelope
from frachybrid.plotting.text import literal
from frachybrid.report.examples.common import ExampleResult

__all__ = [
    "CAPTIONS",
    "closed_loop_figure",
    "example_figures",
    "hosidf_figure",
    "phase_difference_figure",
    "responses_figure",
    "sweep_figure",
]

#: Figure captions by file stem.
CAPTIONS = {
    "vehicle_fig2_phase_difference": "Fig. 2 — phase difference |arg c1(jω) − arg c2(jω)| of the two closed-loop "
    "characteristic polynomials for the paper's FPI and PID; the switched loop is quadratically stable while it "
    "stays below the 90° line.",
    "vehicle_fig3_manoeuvre": "Fig. 3 — the vehicle under random throttle/brake switching: speed and reference "
    "(top), control (middle), active subsystem per controller (bottom).",
    "microactuator_fig5_zero_crossing": "Fig. 5 — PZT micro-actuator with the zero-crossing strategies of Table II: "
    "position and control voltage.",
    "microactuator_fig6_alpha": "Fig. 6 — general reset for several integrator orders α.",
    "microactuator_fig7_periodic": "Fig. 7 — periodic (fixed-instant) reset strategies of Table II.",
    "microactuator_pci_limit_cycle": "The PCI over 100 ms: the sustained oscillation (limit cycle) of the "
    "Clegg-type reset PI.",
    "servo_base": "Servomotor step responses with the base PI, PID and FPI.",
    "servo_reset": "Servomotor step responses with the reset controllers PCI, FPCI and PCID.",
    "servo_fpci_sweep": "FPCI α sweep: rise time against α; red crosses where a limit cycle is detected.",
    "servo_fpci_alpha_preset_overshoot": "PI^α + CI^α on the servomotor: overshoot (%) over α × P_reset "
    "(frachybrid.sweep).",
    "servo_fpci_alpha_preset_limit_cycle": "PI^α + CI^α on the servomotor: limit-cycle region over α × P_reset "
    "(1 = a limit cycle is detected in the second half of the run).",
    "microactuator_general_reset_alpha_gain": "General reset on the PZT micro-actuator: overshoot (%) over the "
    "integrator order α × the reset value gain K.",
    "servo_closed_loop": "Servomotor PCI and FPCI (PI^α + CI^α, α = 0.75): pseudo-sensitivity |S∞(ω)|, the peak "
    "error for r = sin ωt from the closed-loop HOSISFs, against the base linear loop's |S|; crosses where the "
    "loop resets more than twice per period (the values there are not the loop's).",
    "servo_hosidf": "Servomotor reset controllers: magnitudes of the first, third and fifth HOSIDFs (memory keep).",
    "microactuator_closed_loop": "PZT micro-actuator PCI: pseudo-sensitivity |S∞(ω)| against the base loop's |S|; "
    "crosses where more than two resets per period happen.",
    "microactuator_hosidf": "PZT micro-actuator PCI: magnitudes of its first, third and fifth HOSIDFs.",
    "memory_z_reset": "The diffusive state z(ξ) of a CI^0.5 driven by sin t, just before a reset to half its "
    "value and after it under each rule: erase empties every mode (the value goes to ξ = 0), dc-jump keeps "
    "them, scale halves them, project changes only the fastest.",
    "vehicle_robustness_pm": "Vehicle under ±20 % uncertainty in both subsystems' gains and poles: CDF of the "
    "worst phase margin for the paper's FPI and PID; the dashed line is 75°.",
}


def phase_difference_figure(qs: dict[str, Any]) -> Any:
    fig, axes = _figure(len(qs), figsize=(6.5, 2.6 * len(qs)))
    axes = np.atleast_1d(axes)
    for ax, (name, q) in zip(axes, qs.items(), strict=True):
        p = q.pairs[0]
        ax.semilogx(
            p.omega,
            p.difference_deg,
            label=f"{literal(name)}: max {p.max_deg:.2f}° at {p.omega_at_max:.3g} rad/s",
        )
        ax.axhline(90, color="r", linestyle="--", linewidth=0.8)
        ax.set_ylabel("|arg c1 − arg c2| (deg)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("frequency (rad/s)")
    fig.suptitle("Fig. 2 — phase difference of the closed-loop characteristic polynomials")
    fig.tight_layout()
    return fig


def responses_figure(
    sims: dict[Any, Any],
    title: str,
    time_scale: float = 1.0,
    unit: str = "s",
    label_fmt: str = "{}",
    show_mode: bool = False,
    y_label: str = "output y",
    u_label: str = "control u",
) -> Any:
    """Output, control (and the active subsystem) of several runs; every text is drawn as typed."""
    title, unit, y_label, u_label = literal(title), literal(unit), literal(y_label), literal(u_label)
    fig, axes = _figure(3 if show_mode else 2, figsize=(8.5, 6.5 if show_mode else 5))
    first = True
    n_sims = len(sims)
    for k_sim, (key, r) in enumerate(sims.items()):
        t = r.t * time_scale
        (line,) = axes[0].plot(*envelope(t, r.y), label=literal(label_fmt.format(key)), linewidth=1)
        if first:
            axes[0].plot(*envelope(t, r.r), "k--", linewidth=0.8, label="reference")
            first = False
        axes[1].plot(*envelope(t, r.u), color=line.get_color(), linewidth=1)
        if show_mode:  # offset each controller's mode trace so that none hides another
            off = 0.12 * (k_sim - (n_sims - 1) / 2)
            axes[2].step(
                *envelope(t, r.mode + off),
                where="post",
                color=line.get_color(),
                linewidth=1.2,
                label=literal(label_fmt.format(key)),
            )
    axes[0].set_ylabel(y_label)
    u_all = np.concatenate([r.u for r in sims.values()])
    lo, hi = np.percentile(u_all, [0.5, 99.5])
    if np.max(u_all) > hi + 2 * (hi - lo) or np.min(u_all) < lo - 2 * (hi - lo):
        pad = 0.15 * (hi - lo or 1.0)
        axes[1].set_ylim(lo - pad, hi + pad)
        axes[1].set_ylabel(f"{u_label}\n(initial spike clipped)")
    else:
        axes[1].set_ylabel(u_label)
    if show_mode:
        axes[2].set_ylabel("active subsystem")
        axes[2].set_yticks([0, 1], ["throttle", "brake"])
        axes[2].set_ylim(-0.4, 1.4)
        axes[2].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel(f"time ({unit})")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    # the legend beside the axes: inside, it covered a curve (the PCI of Fig. 5)
    axes[0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def sweep_figure(rows: list[dict[str, Any]]) -> Any:
    fig, ax = _figure(1, figsize=(6, 3.2))
    a = [r["alpha"] for r in rows]
    ax.plot(a, [r["rise s"] for r in rows], "o-", label="10–90 % rise time (s)")
    for r in rows:
        if r["limit cycle"]:
            ax.plot(r["alpha"], r["rise s"], "rx", markersize=9)
    ax.set_xlabel("α")
    ax.set_ylabel("rise time (s)")
    ax.set_title("FPCI α sweep (red ×: limit cycle detected)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


PZT_UNITS: dict[str, Any] = {"y_label": "position (µm)", "u_label": "voltage (V)"}
SERVO_UNITS: dict[str, Any] = {"y_label": "speed (rad/s)", "u_label": "voltage (V)"}


def example_figures(res: ExampleResult) -> dict[str, Any]:
    """Matplotlib figures for one example, by file stem (each example draws its own)."""
    from frachybrid.report.examples import EXAMPLES

    return EXAMPLES[res.name].figures(res)


def closed_loop_figure(curves: dict[str, Any], title: str) -> Any:
    """Pseudo-sensitivity against the base loop's |S| (dB), per controller; flagged points crossed."""
    fig, ax = _figure(1, figsize=(6.5, 3.6))
    for i, (name, ps) in enumerate(curves.items()):
        color = f"C{i}"
        db = 20 * np.log10(ps.magnitude)
        ax.semilogx(ps.omega, db, color=color, label=f"{name}: |S∞| (reset)")
        ax.semilogx(
            ps.omega, 20 * np.log10(np.abs(ps.linear)), "--", color=color, label=f"{name}: linear |S|"
        )
        bad = ~ps.two_resets
        if bad.any():
            ax.semilogx(ps.omega[bad], db[bad], "x", color=color, markersize=4)
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("magnitude (dB)")
    ax.set_title(title + " (×: more than two resets per period)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def hosidf_figure(data: dict[str, Any], title: str) -> Any:
    """|H_1|, |H_3|, |H_5| of each reset controller (dB)."""
    fig, ax = _figure(1, figsize=(6.5, 3.6))
    for i, (name, (w, H)) in enumerate(data.items()):
        for j, (n, style) in enumerate(zip((1, 3, 5), ("-", "--", ":"), strict=True)):
            ax.semilogx(
                w,
                20 * np.log10(np.maximum(np.abs(H[:, j]), 1e-300)),
                style,
                color=f"C{i}",
                label=f"{name}: H_{n}",
            )
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("magnitude (dB)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig
