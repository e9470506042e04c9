"""Event-driven simulation of hybrid (switching / reset) fractional closed loops.

Between events the loop is linear, ``D^α X = A_m X + B_m w(t)`` with
``X = [x_p, x_c]`` and ``w = [r, d, n]``; the simulator integrates one segment
at a time and stops it at the first event.

Flow between events
-------------------
* Every order 1: exact matrix-exponential flow with first-order hold on
  ``w`` (exogenous jumps are segment boundaries, so the hold is exact for
  piecewise-constant signals).  Zero crossings are located by Brent's method on
  the exact flow inside the step (relative accuracy ``~1e-13``).
* Otherwise: the fractional solver (:func:`frachybrid.timesim.solver.solve_linear`),
  with the crossing located inside the step by quadratic interpolation of the
  error (the method's order 2), the state interpolated the same way.

Memory of fractional states at events (``memory``)
--------------------------------------------------
``"restart"`` (default)
    The Caputo lower terminal of every fractional state moves to the event
    instant (resets and switches); the history before it is forgotten and the
    state value is the new initial value.  For integer-order states this is
    exact, and for the reset states it is the intended semantics; for fractional
    states that are *not* reset (a fractional plant, a PI^α part) it is a
    simplification, recorded in ``result.settings["memory_note"]`` whenever it
    happened.  The solver's starting weights handle the ``t^α`` start after every
    restart.
``"reset-restart"``
    The reset states restart exactly as under ``"restart"``; every other
    fractional state (a fractional plant, a PI^α part) is realised by an
    Oustaloup filter whose states flow through the events, so it keeps its memory.
``"oustaloup"``
    Each fractional operator ``x_i = I^{α_i}[v_i]`` is realised by an Oustaloup
    filter of ``s^{-α_i}`` (band ``oustaloup=(ω_b, ω_h, n)``, default
    ``(0.01/t_final, 0.5/dt, 7)``) whose states flow and are reset: the loop is then
    integer-order and events are exact.  Resetting ``x_i`` to ``a`` sets the filter
    state to ``a`` times its integrator direction (the state that holds a
    constant output with zero input); ``a = 0`` clears it.

Events fire once: a zero crossing needs a strict sign change between non-zero
error values observed *after* the previous reset, so an error held exactly at
zero by a reset, or one that returns to its former sign (as after a Clegg
reset), never re-fires.
``min_dwell`` suppresses resets closer than that to the previous one (time
regularisation, counted in the result) and ``max_events`` stops applying resets
after that many events (flagged in the result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm, null_space
from scipy.optimize import brentq

from frachybrid import _checks
from frachybrid.errors import ModelError, SolverError
from frachybrid.hybrid.loop import Loop
from frachybrid.hybrid.reset import FixedInstants, PredicateReset, ResetContext, ZeroCrossing
from frachybrid.hybrid.result import Event, SimulationResult
from frachybrid.timesim.methods import Method, get_method
from frachybrid.timesim.solver import solve_linear, solve_lti_exact

__all__ = ["MEMORY", "simulate"]

MEMORY = ("restart", "oustaloup", "reset-restart")
#: Steps integrated before the first scan for events (then x4 for fractional segments).
CHUNK = 2048


@dataclass(frozen=True)
class _Coordinates:
    """Working coordinates ``Z`` with ``X = L Z`` (identity unless states are Oustaloup-expanded)."""

    L: NDArray[np.float64]  # (nX, nZ)
    blocks: tuple[tuple[int, slice], ...]  # (state index, slice of its filter states) for expanded states
    z_dc: tuple[NDArray[np.float64], ...]
    alpha: NDArray[np.float64]  # orders of Z
    Af: NDArray[np.float64]  # block-diagonal filter dynamics (integrator-free part for identity)
    Bf: NDArray[np.float64]  # (nZ, nX) how v enters

    def lift_matrices(
        self, A: NDArray[np.float64], B: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``D^α X = A X + B w`` in working coordinates."""
        return self.Af + self.Bf @ A @ self.L, self.Bf @ B

    def set_state(
        self, Z: NDArray[np.float64], X_new: NDArray[np.float64], changed: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """Working state after ``X`` changes to ``X_new`` in the components ``changed``."""
        out = Z.copy()
        expanded = {i: (sl, zd) for (i, sl), zd in zip(self.blocks, self.z_dc, strict=True)}
        for i in np.nonzero(changed)[0].tolist():
            if i in expanded:
                sl, zd = expanded[i]
                out[sl] = X_new[i] * zd
            else:
                col = int(np.nonzero(self.L[i])[0][0])
                out[col] = X_new[i]
        return out


def _identity(alpha: NDArray[np.float64]) -> _Coordinates:
    n = alpha.size
    return _Coordinates(np.eye(n), (), (), alpha.copy(), np.zeros((n, n)), np.eye(n))


def _oustaloup_coordinates(
    alpha: NDArray[np.float64], band: tuple[float, float, int], expand: set[int] | None = None
) -> _Coordinates:
    """Realise the fractional states in ``expand`` (default all) by Oustaloup filters; keep the others."""
    from frachybrid.approximation.oustaloup import oustaloup

    wb, wh, nf = band
    cols: list[NDArray[np.float64]] = []
    Af_blocks: list[NDArray[np.float64]] = []
    Bf_rows: list[NDArray[np.float64]] = []
    blocks: list[tuple[int, slice]] = []
    zdc: list[NDArray[np.float64]] = []
    nX = alpha.size
    pos = 0
    z_alpha: list[float] = []
    for i, a in enumerate(alpha):
        if a == 1.0 or (expand is not None and i not in expand):
            z_alpha.append(float(a))
            Af_blocks.append(np.zeros((1, 1)))
            e = np.zeros((1, nX))
            e[0, i] = 1.0
            Bf_rows.append(e)
            c = np.zeros((nX, 1))
            c[i, 0] = 1.0
            cols.append(c)
            pos += 1
            continue
        sys = oustaloup(-float(a), wb, wh, nf).to_control()
        Af, Bf, Cf = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
        m = Af.shape[0]
        Af_blocks.append(Af)
        Bi = np.zeros((m, nX))
        Bi[:, i] = Bf[:, 0]
        Bf_rows.append(Bi)
        c = np.zeros((nX, m))
        c[i, :] = Cf[0]
        cols.append(c)
        z_alpha += [1.0] * m
        ns = null_space(Af)
        if ns.shape[1] != 1:
            raise ModelError(f"Oustaloup filter of s^-{a:g} has no unique integrator direction")
        v = ns[:, 0] / float(Cf[0] @ ns[:, 0])
        blocks.append((i, slice(pos, pos + m)))
        zdc.append(v)
        pos += m
    L = np.hstack(cols)
    nZ = L.shape[1]
    Af_all = np.zeros((nZ, nZ))
    p = 0
    for blk in Af_blocks:
        k = blk.shape[0]
        Af_all[p : p + k, p : p + k] = blk
        p += k
    return _Coordinates(L, tuple(blocks), tuple(zdc), np.asarray(z_alpha), Af_all, np.vstack(Bf_rows))


@dataclass
class _Mode:
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    out: dict[str, NDArray[np.float64]]


def _times(t0: float, h: float, k0: int, k1: int) -> NDArray[np.float64]:
    return np.asarray(t0 + h * np.arange(k0, k1, dtype=np.float64), dtype=np.float64)


def _foh_flow(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    z0: NDArray[np.float64],
    w0: NDArray[np.float64],
    w1: NDArray[np.float64],
    h: float,
    tau: float,
) -> NDArray[np.float64]:
    """Exact state at ``tau`` into a step of length ``h`` with ``w`` linear from ``w0`` to ``w1``."""
    d, p = A.shape[0], B.shape[1]
    M = np.zeros((d + 2 * p, d + 2 * p))
    M[:d, :d] = A
    M[:d, d : d + p] = B
    M[d : d + p, d + p :] = np.eye(p) / h
    E = expm(M * tau)
    return E[:d, :d] @ z0 + E[:d, d : d + p] @ w0 + E[:d, d + p :] @ (w1 - w0)


def _quadratic_root(ts: NDArray[np.float64], es: NDArray[np.float64], lo: float, hi: float) -> float:
    """Root in ``[lo, hi]`` of the quadratic through three points (falls back to linear)."""
    c = np.polyfit(ts - lo, es, 2)
    roots = np.roots(c) if abs(c[0]) > 1e-300 else np.roots(c[1:])
    cands = [float(r.real) + lo for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 * (hi - lo + 1)]
    cands = [r for r in cands if lo - 1e-12 * (hi - lo) <= r <= hi + 1e-12 * (hi - lo)]
    if cands:
        return min(max(cands[0], lo), hi) if len(cands) == 1 else min(max(min(cands), lo), hi)
    # linear fallback between the bracket ends
    e_lo, e_hi = np.interp([lo, hi], ts, es)
    return lo + (hi - lo) * e_lo / (e_lo - e_hi)


def _lagrange(ts: NDArray[np.float64], t: float) -> NDArray[np.float64]:
    w = np.ones(len(ts))
    for j in range(len(ts)):
        for m in range(len(ts)):
            if m != j:
                w[j] *= (t - ts[m]) / (ts[j] - ts[m])
    return w


def simulate(
    loop: Loop,
    t_final: float,
    dt: float,
    method: str | Method = "trapezoidal",
    memory: str = "restart",
    *,
    min_dwell: float = 0.0,
    max_events: int = 10_000,
    oustaloup: tuple[float, float, int] | None = None,
) -> SimulationResult:
    """Simulate a (hybrid) closed loop on ``[0, t_final]`` seconds with step ``dt``.

    Parameters
    ----------
    loop : Loop
    t_final, dt : float
        Horizon and nominal step (s).  Segments between events use the largest
        step ``<= dt`` that ends exactly on the next scheduled event.
    method : str or Method
        Fractional solver method (ignored for integer-order loops, which flow exactly).
    memory : {"restart", "oustaloup", "reset-restart"}
        Memory semantics of fractional states at events (see the module docstring).
    min_dwell : float
        Minimum time (s) between resets; closer resets are suppressed and counted.
    max_events : int
        Stop applying events after this many (flagged in the result).
    oustaloup : (ω_b, ω_h, n), optional
        Band (rad/s) and order of the filters for ``memory="oustaloup"``.

    Returns
    -------
    SimulationResult
    """
    if not isinstance(loop, Loop):
        raise ModelError(f"loop must be a frachybrid.Loop, got {type(loop).__name__}")
    t_final, dt, _ = _checks.time_grid(t_final, dt, 17 * loop.alpha.size + 12, what="simulate", whole=False)
    if not isinstance(memory, str) or memory not in MEMORY:
        raise SolverError(f"memory must be one of {MEMORY}, got {_checks.show(memory)}")
    min_dwell = _checks.real(min_dwell, "min_dwell (s)", SolverError, low=0.0)
    max_events = _checks.integer(max_events, "max_events", SolverError, low=0)
    if oustaloup is not None:
        bb = _checks.real_array(oustaloup, "oustaloup (w_b, w_h, n)", SolverError, shape=(3,))
        if not (0 < bb[0] < bb[1]) or bb[2] != int(bb[2]) or bb[2] < 1:
            raise SolverError(
                f"oustaloup must be (w_b, w_h, n) with 0 < w_b < w_h rad/s and n >= 1, got {oustaloup!r}"
            )
        oustaloup = (float(bb[0]), float(bb[1]), int(bb[2]))
    meth = get_method(method)
    alpha = loop.alpha
    nP = loop.n_plant
    ctrl0 = loop.controller.reset
    reset_idx: set[int] = set()
    if ctrl0 is not None:
        rows = np.any(np.eye(ctrl0.nstates) != ctrl0.A_R, axis=1) | (ctrl0.B_R != 0)
        reset_idx = {nP + i for i in np.nonzero(rows)[0].tolist()}
    band = oustaloup or (0.01 / t_final, 0.5 / dt, 7)
    if memory == "oustaloup" and np.any(alpha != 1.0):
        coords = _oustaloup_coordinates(alpha, band)
    elif memory == "reset-restart" and any(a != 1.0 and i not in reset_idx for i, a in enumerate(alpha)):
        coords = _oustaloup_coordinates(alpha, band, {i for i in range(alpha.size) if i not in reset_idx})
    else:
        coords = _identity(alpha)
    integer = bool(np.all(coords.alpha == 1.0))
    modes: list[_Mode] = []
    for m in range(loop.plant.n_modes):
        mats = loop.matrices(m)
        Az, Bz = coords.lift_matrices(mats["A"], mats["B"])
        out = {
            k: (mats[k] @ coords.L if k in ("Y", "U", "E") else mats[k])
            for k in ("Y", "Yw", "U", "Uw", "E", "Ew")
        }
        modes.append(_Mode(Az, Bz, out))
    ctrl = loop.controller.reset
    cond = ctrl.condition if ctrl is not None else None
    rule = loop.plant.rule

    # scheduled events: (time, kind, payload)
    sched: list[tuple[float, str, int]] = [
        (t, "switch", m) for t, m in rule.scheduled(t_final, loop.plant.n_modes)
    ]
    if isinstance(cond, FixedInstants):
        sched += [(t, "reset", 0) for t in cond.instants(t_final)]
    if integer:
        sched += [(t, "break", 0) for t in loop.breakpoints if 0 < t < t_final]
    sched.sort(key=lambda s: (s[0], s[1]))
    eps_t = 1e-12 * t_final

    # state
    t0 = 0.0
    mode = int(rule.initial_mode)
    if not 0 <= mode < loop.plant.n_modes:
        raise ModelError(f"initial mode {mode} out of range")
    Z0 = np.zeros(coords.L.shape[1])
    seg_t: list[NDArray[np.float64]] = []
    seg_Z: list[NDArray[np.float64]] = []
    seg_w: list[NDArray[np.float64]] = []
    seg_mode: list[NDArray[np.int64]] = []
    events: list[Event] = []
    suppressed = 0
    truncated = False
    last_reset = -math.inf
    last_switch = 0.0
    e_sign = 0.0  # sign of the last non-zero error (zero-crossing resets)
    pred_state = False
    w_init = loop.exogenous(np.array([0.0]))
    e0 = float(modes[mode].out["E"] @ Z0 + modes[mode].out["Ew"] @ w_init[0])
    e_sign = float(np.sign(e0))
    si = 0
    guard = 0
    while t0 < t_final - eps_t:
        guard += 1
        if guard > 10 * (max_events + len(sched) + 10) + 1000:
            raise SolverError("event loop did not progress (possible Zeno behaviour): set min_dwell")
        while si < len(sched) and sched[si][0] <= t0 + eps_t:
            si += 1
        ts = sched[si][0] if si < len(sched) else t_final
        n_seg = max(1, math.ceil((ts - t0) / dt - 1e-9))
        h = (ts - t0) / n_seg
        M = modes[mode]
        resets_on = ctrl is not None and len(events) < max_events
        if len(events) >= max_events and (ctrl is not None or rule.is_state_dependent):
            truncated = True
        # ---------------------------------------------------------------- integrate + scan

        def scan(
            tt: NDArray[np.float64],
            zz: NDArray[np.float64],
            ww: NDArray[np.float64],
            e_sign: float,
            pred_state: bool,
            M: _Mode = M,
            mode: int = mode,
            on: bool = resets_on,
            last_reset: float = last_reset,
            last_switch: float = last_switch,
        ) -> _ScanResult:
            return _scan(
                loop,
                M,
                coords,
                tt,
                zz,
                ww,
                mode,
                cond if on else None,
                rule,
                e_sign,
                pred_state,
                last_reset,
                last_switch,
                min_dwell,
            )

        found: tuple[str, float, NDArray[np.float64], int] | None = None
        kept_t: list[NDArray[np.float64]] = []
        kept_Z: list[NDArray[np.float64]] = []
        if integer:
            k_done = 0
            z_start = Z0
            while k_done < n_seg and found is None:
                n_c = min(CHUNK, n_seg - k_done)
                tt = _times(t0, h, k_done, k_done + n_c + 1)
                if k_done + n_c == n_seg:
                    tt[-1] = ts
                ww = loop.exogenous(tt, left_end=(k_done + n_c == n_seg))
                zz = solve_lti_exact(M.A, M.B, ww, z_start, h)
                res = scan(tt, zz, ww, e_sign, pred_state)
                if res.event is not None:
                    k = res.index
                    kind = res.event
                    if kind == "reset" and isinstance(cond, ZeroCrossing):

                        def ef(
                            tau: float, k: int = k, zz: Any = zz, ww: Any = ww, M: _Mode = M, h: float = h
                        ) -> float:
                            z = _foh_flow(M.A, M.B, zz[k - 1], ww[k - 1], ww[k], h, tau)
                            wv = ww[k - 1] + (tau / h) * (ww[k] - ww[k - 1])
                            return float(M.out["E"] @ z + M.out["Ew"] @ wv)

                        fa, fb = ef(0.0), ef(h)
                        tau = (
                            0.0
                            if fa == 0
                            else (
                                h
                                if fb == 0
                                else brentq(ef, 0.0, h, xtol=1e-15 * max(1.0, tt[k]), rtol=1e-15, maxiter=200)
                            )
                        )
                        zstar = _foh_flow(M.A, M.B, zz[k - 1], ww[k - 1], ww[k], h, tau)
                        tstar = float(tt[k - 1] + tau)
                    else:
                        tstar, zstar = float(tt[k]), zz[k]
                    first = 0 if k_done == 0 else 1  # tt[0] is the previous chunk's last point
                    kept_t.append(np.asarray(np.append(tt[first:k], tstar), dtype=np.float64))
                    kept_Z.append(np.vstack([zz[first:k], zstar]))
                    found = (kind, tstar, zstar, res.switch_to)
                    suppressed += res.suppressed
                    e_sign, pred_state = res.e_sign, res.pred_state
                else:
                    kept_t.append(tt if k_done == 0 else tt[1:])
                    kept_Z.append(zz if k_done == 0 else zz[1:])
                    suppressed += res.suppressed
                    e_sign, pred_state = res.e_sign, res.pred_state
                    z_start = zz[-1]
                    k_done += n_c
            t_seg = np.asarray(np.concatenate(kept_t), dtype=np.float64)
            Z_seg = np.vstack(kept_Z)
        else:
            n_try = min(CHUNK, n_seg)
            while True:
                tt = _times(t0, h, 0, n_try + 1)
                if n_try == n_seg:
                    tt[-1] = ts
                ww = loop.exogenous(tt, left_end=(n_try == n_seg))
                b = ww @ M.B.T
                zz = solve_linear(M.A, coords.alpha, b, Z0, h, n_try, meth).x
                res = scan(tt, zz, ww, e_sign, pred_state)
                if res.event is not None or n_try == n_seg:
                    break
                n_try = min(n_seg, 4 * n_try)
            suppressed += res.suppressed
            e_sign, pred_state = res.e_sign, res.pred_state
            if res.event is not None:
                k = res.index
                if res.event == "reset" and isinstance(cond, ZeroCrossing):
                    idx = [k - 2, k - 1, k] if k >= 2 else [k - 1, k, k + 1]
                    idx = [i for i in idx if 0 <= i < len(tt)]
                    es = np.array([float(M.out["E"] @ zz[i] + M.out["Ew"] @ ww[i]) for i in idx])
                    t_idx = np.asarray(tt[idx], dtype=np.float64)
                    tstar = _quadratic_root(t_idx, es, float(tt[k - 1]), float(tt[k]))
                    lw = _lagrange(t_idx, tstar)
                    zstar = lw @ zz[idx]
                else:
                    tstar, zstar = float(tt[k]), zz[k]
                t_seg = np.asarray(np.append(tt[:k], tstar), dtype=np.float64)
                Z_seg = np.vstack([zz[:k], zstar])
                found = (res.event, tstar, zstar, res.switch_to)
            else:
                t_seg, Z_seg = tt, zz
        w_seg = loop.exogenous(t_seg)
        if found is None:
            w_seg[-1] = loop.exogenous(t_seg[-1:], left_end=True)[0]
        seg_t.append(t_seg)
        seg_Z.append(Z_seg)
        seg_w.append(w_seg)
        seg_mode.append(np.full(t_seg.size, mode, dtype=np.int64))
        # ---------------------------------------------------------------- apply events
        t_ev = float(t_seg[-1])
        Z_ev = Z_seg[-1].copy()
        todo: list[tuple[str, int]] = []
        if found is not None:
            todo.append((found[0], found[3]))
        else:
            while si < len(sched) and abs(sched[si][0] - ts) <= eps_t:
                todo.append((sched[si][1], sched[si][2]))
                si += 1
        w_now = loop.exogenous(np.array([t_ev]))[0]
        for kind, payload in todo:
            if kind == "break":
                continue
            if len(events) >= max_events:
                truncated = True
                continue
            X_before = coords.L @ Z_ev
            if kind == "reset":
                if t_ev - last_reset < min_dwell:
                    suppressed += 1
                    continue
                assert ctrl is not None
                e_now = float(modes[mode].out["E"] @ Z_ev + modes[mode].out["Ew"] @ w_now)
                ctx = ResetContext(t_ev, float(w_now[0]), e_now, X_before[nP:], X_before[:nP])
                xr_new = ctrl.reset(ctx)
                X_after = X_before.copy()
                X_after[nP:] = xr_new
                changed = np.zeros(X_before.size, dtype=bool)
                changed[nP:] = np.any(np.eye(ctrl.nstates) != ctrl.A_R, axis=1) | (ctrl.B_R != 0)
                Z_ev = coords.set_state(Z_ev, X_after, changed)
                events.append(Event(t_ev, "reset", X_before, coords.L @ Z_ev, mode, mode))
                last_reset = t_ev
            else:
                new_mode = int(payload)
                if new_mode == mode:
                    continue
                events.append(Event(t_ev, "switch", X_before, X_before.copy(), mode, new_mode))
                mode = new_mode
                last_switch = t_ev
        t0, Z0 = t_ev, Z_ev
    # ------------------------------------------------------------------------ assemble
    t = np.concatenate(seg_t)
    Z = np.vstack(seg_Z)
    W = np.vstack(seg_w)
    md = np.concatenate(seg_mode)
    X = Z @ coords.L.T
    y = np.empty(t.size)
    u = np.empty(t.size)
    e = np.empty(t.size)
    for m, M in enumerate(modes):
        sel = md == m
        if not np.any(sel):
            continue
        y[sel] = Z[sel] @ M.out["Y"] + W[sel] @ M.out["Yw"]
        u[sel] = Z[sel] @ M.out["U"] + W[sel] @ M.out["Uw"]
        e[sel] = Z[sel] @ M.out["E"] + W[sel] @ M.out["Ew"]
    settings = {
        "t_final": t_final,
        "dt": dt,
        "method": type(meth).__name__ if not integer else "exact-lti",
        "memory": memory,
        "min_dwell": min_dwell,
        "max_events": max_events,
        "oustaloup": band if memory in ("oustaloup", "reset-restart") else None,
    }
    if memory == "restart" and events:
        kept = [i for i in range(alpha.size) if alpha[i] != 1.0 and i not in reset_idx]
        if kept:
            settings["memory_note"] = (
                f"memory='restart' also restarted the history of the non-reset fractional states {kept} at "
                f"each of the {len(events)} events; use memory='oustaloup' to keep their memory"
            )
    return SimulationResult(
        t, W[:, 0], y, u, e, X[:, :nP], X[:, nP:], md, tuple(events), suppressed, truncated, settings
    )


@dataclass
class _ScanResult:
    event: str | None
    index: int
    e_sign: float
    pred_state: bool
    suppressed: int
    switch_to: int = 0


def _scan(
    loop: Loop,
    M: _Mode,
    coords: _Coordinates,
    tt: NDArray[np.float64],
    zz: NDArray[np.float64],
    ww: NDArray[np.float64],
    mode: int,
    cond: Any,
    rule: Any,
    e_sign: float,
    pred_state: bool,
    last_reset: float,
    last_switch: float,
    min_dwell: float,
) -> _ScanResult:
    """First state event in ``(tt[0], tt[-1]]``: zero crossing / predicate reset, or signal switch."""
    e = zz @ M.out["E"] + ww @ M.out["Ew"]
    best: tuple[int, str] | None = None
    suppressed = 0
    new_sign = e_sign
    if isinstance(cond, ZeroCrossing):
        s = np.sign(e[1:])
        nz = np.nonzero(s)[0]
        prev = np.concatenate(([e_sign], s[nz][:-1])) if nz.size else np.zeros(0)
        cur = s[nz]
        change = (prev != 0) & (cur != prev)
        if cond.direction == "rising":
            change &= cur > 0
        elif cond.direction == "falling":
            change &= cur < 0
        for j in np.nonzero(change)[0]:
            k = int(nz[j]) + 1
            if tt[k] - last_reset < min_dwell:
                suppressed += 1
                continue
            best = (k, "reset")
            # after a reset the sign is re-established by the first non-zero error that follows,
            # so an error that bounces back (as after a Clegg reset) or stays at 0 never re-fires
            new_sign = 0.0
            break
        if best is None:
            new_sign = float(cur[-1]) if cur.size else e_sign
    elif isinstance(cond, PredicateReset):
        y = zz @ M.out["Y"] + ww @ M.out["Yw"]
        u = zz @ M.out["U"] + ww @ M.out["Uw"]
        state = pred_state
        for k in range(1, tt.size):
            val = bool(cond.fn(float(tt[k]), {"r": ww[k, 0], "y": y[k], "u": u[k], "e": e[k]}))
            if val and not state:
                if tt[k] - last_reset < min_dwell:
                    suppressed += 1
                else:
                    best = (k, "reset")
                    state = val
                    break
            state = val
        pred_state = state
    switch_to = mode
    if rule.is_state_dependent:
        y = zz @ M.out["Y"] + ww @ M.out["Yw"]
        u = zz @ M.out["U"] + ww @ M.out["Uw"]
        limit = best[0] if best is not None else tt.size
        for k in range(1, limit):
            if tt[k] - last_switch < rule.min_dwell:
                continue
            m_new = rule.decide(float(tt[k]), {"r": ww[k, 0], "y": y[k], "u": u[k], "e": e[k]}, mode)
            if m_new != mode:
                best = (k, "switch")
                switch_to = m_new
                new_sign = e_sign if not isinstance(cond, ZeroCrossing) else float(np.sign(e[k]) or e_sign)
                break
    if best is None:
        return _ScanResult(None, -1, new_sign, pred_state, suppressed)
    return _ScanResult(best[1], best[0], new_sign, pred_state, suppressed, switch_to)
