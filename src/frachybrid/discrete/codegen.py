"""Portable C99 for discrete controllers: a header, a source file and a tiny ``main.c``.

The generated code keeps all state in a caller-owned struct, allocates nothing, uses no libm
(only ``<stddef.h>``; ``main.c`` adds ``<stdio.h>`` and ``<stdlib.h>``), fixes the sampling period
as a constant, and includes the reset logic of a sampled reset controller: the zero-crossing test
against the last non-zero error sign, fixed-instant resets at the nearest samples, the reset map
and the memory policy, exactly as :class:`~frachybrid.discrete.reset.DiscreteResetController` runs
them (the tests compile the code with ``cc`` and compare it sample by sample).

API of the generated ``NAME.h``::

    void NAME_init(NAME_state *s);
    NAME_real NAME_step(NAME_state *s, NAME_real e, NAME_real r, const NAME_real *xp);

``r`` is the reference (used by feedforward and reset values) and ``xp`` the plant states in output
coordinates (used by state-feedback reset values; may be ``NULL`` otherwise).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from frachybrid.discrete.diffusive import DiffusiveFilter
from frachybrid.errors import ModelError
from frachybrid.hybrid.reset_controllers import (
    FixedInstants,
    StateFeedbackValue,
    ToValue,
    ToZero,
    VariableValue,
    ZeroCrossing,
)

__all__ = ["RESERVED", "check_name", "comment_text", "generate"]


#: Words a generated name may not be: C99's keywords, ``main`` (the driver's file and function), and
#: the names of the standard headers the files include.
RESERVED = frozenset(
    (
        *("auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else"),
        *("enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register"),
        *("restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef"),
        *("union", "unsigned", "void", "volatile", "while", "_Bool", "_Complex", "_Imaginary"),
        *("main", "stddef", "stdio", "stdlib"),
    )
)


def check_name(name: Any) -> str:
    """A name for the generated symbols and files: a C identifier of at most 41 characters that
    starts with a letter (a leading underscore makes reserved identifiers such as ``__real``), not a
    keyword, ``main`` (it would overwrite the driver ``main.c``) or a standard header's name."""
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,40}", name):
        raise ModelError(
            f"name must be a C identifier that starts with a letter (at most 41 letters, digits and "
            f"underscores), got {name!r}"
        )
    if name in RESERVED:
        raise ModelError(f"name {name!r} is reserved in the generated C (a keyword, main, or a header)")
    return name


def comment_text(text: str, limit: int = 200) -> str:
    """User text made safe inside a ``/* ... */`` comment: printable ASCII only (anything else
    becomes ``_``), no ``*/`` or ``/*`` to close or nest the comment, on one line, at most ``limit``
    characters."""
    clean = re.sub(r"[^\x20-\x7e]", "_", str(text))
    clean = clean.replace("*/", "*_/").replace("/*", "/_*").replace("??", "?_?")
    return clean if len(clean) <= limit else clean[: limit - 3] + "..."


def _num(v: float, ctype: str) -> str:
    if not math.isfinite(float(v)):
        raise ModelError(f"C export: a coefficient is not finite ({float(v)!r})")
    if ctype == "float":  # the value the float holds (a constant below its range is 0, as in numpy)
        v = float(np.float32(v))
    text = repr(float(v))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text + ("f" if ctype == "float" else "")


def _array(values: Any, ctype: str) -> str:
    return "{" + ", ".join(_num(v, ctype) for v in np.ravel(values)) + "}"


def _diffusive_code(prefix: str, f: Any, ctype: str, real: str) -> tuple[str, str, str]:
    """(members, data, step and peek) of a diffusive filter: ``m`` first-order sections
    ``z ← a z + b0 v_{n-1} + b1 v_n`` and, for ``α ≥ 1``, the integrator they (or ``v``) drive."""
    m = max(f.n_modes, 1)  # a zero-length array is not C: α = 1 keeps one unused slot
    names = {"A": f.a, "B0": f.b0, "B1": f.b1}
    names.update({"C": f.c, "E0": f.e0, "E1": f.e1} if f.integrator else {"W": f.w})
    data = ""
    for key, values in names.items():
        vals = values if values.size else np.zeros(1)
        data += f"static const {real} {prefix}_{key}[{m}] = {_array(vals, ctype)};\n"
    members = f"    {real} {prefix}_z[{m}];\n    {real} {prefix}_y;\n    {real} {prefix}_vp;\n"
    loop = f"for (i = 0; i < {f.n_modes}; ++i)"
    g0, g1 = _num(f.g0, ctype), _num(f.g1, ctype)
    if f.integrator:
        acc = f"{prefix}_C[i] * z[i] + {prefix}_E0[i] * *vp + {prefix}_E1[i] * v"
        step = (
            f"static {real} {prefix}_step({real} *z, {real} *y, {real} *vp, {real} v)\n{{\n"
            f"    int i;\n    {real} dy = 0;\n"
            f"    {loop} {{\n        dy += {acc};\n"
            f"        z[i] = {prefix}_A[i] * z[i] + {prefix}_B0[i] * *vp + {prefix}_B1[i] * v;\n    }}\n"
            f"    *y = *y + dy + {g0} * *vp + {g1} * v;\n    *vp = v;\n    return *y;\n}}\n"
            f"static {real} {prefix}_peek(const {real} *z, const {real} *y, const {real} *vp)\n{{\n"
            f"    int i;\n    {real} dy = 0;\n"
            f"    {loop} dy += {prefix}_C[i] * z[i] + {prefix}_E0[i] * *vp;\n"
            f"    return *y + dy + {g0} * *vp;\n}}\n"
        )
    else:
        step = (
            f"static {real} {prefix}_step({real} *z, {real} *y, {real} *vp, {real} v)\n{{\n"
            f"    int i;\n    {real} acc = 0;\n    (void)y;\n"
            f"    {loop} {{\n"
            f"        z[i] = {prefix}_A[i] * z[i] + {prefix}_B0[i] * *vp + {prefix}_B1[i] * v;\n"
            f"        acc += {prefix}_W[i] * z[i];\n    }}\n    *vp = v;\n    return acc;\n}}\n"
            f"static {real} {prefix}_peek(const {real} *z, const {real} *y, const {real} *vp)\n{{\n"
            f"    int i;\n    {real} acc = 0;\n    (void)y;\n"
            f"    {loop} acc += {prefix}_W[i] * ({prefix}_A[i] * z[i] + {prefix}_B0[i] * *vp);\n"
            f"    return acc;\n}}\n"
        )
    return members, data, step


def _diffusive_reset(prefix: str, f: Any, i: int, rule: str, ctype: str) -> list[str]:
    """The C of the rule's map on the modes of reset state ``i`` (``s->x[i]`` the value at the
    sample, ``target[i]`` the new one): the lines of :meth:`DiffusiveFilter.reset`."""
    z, y, x, t = f"s->{prefix}_z", f"s->{prefix}_y", f"s->x[{i}]", f"target[{i}]"
    m = f.n_modes
    erase = (
        [f"for (j = 0; j < {m}; ++j) {z}[j] = 0;", f"{y} = {t};"]
        if f.integrator
        else [f"for (j = 0; j < {m}; ++j) {z}[j] = 0;", f"{z}[0] = {t} / {_num(f.w[0], ctype)};"]
    )
    if f.integrator and m == 0:
        return [f"{y} = {t};"]
    if rule == "scale":
        scale = [f"for (j = 0; j < {m}; ++j) {z}[j] *= {t} / {x};"]
        if f.integrator:
            scale.append(f"{y} *= {t} / {x};")
        return [f"if ({x} != 0) {{ {' '.join(scale)} }} else {{ {' '.join(erase)} }}"]
    if f.integrator and rule in ("dc-jump", "project"):
        return [f"{y} += {t} - {x};"]
    if rule == "dc-jump":
        return [f"{z}[0] += ({t} - {x}) / {_num(f.w[0], ctype)};"]
    if rule == "project":
        direction = _array(f.direction, ctype)
        return [
            "{",
            f"    static const {ctype} dir[{m}] = {direction};",
            f"    for (j = 0; j < {m}; ++j) {z}[j] += ({t} - {x}) * dir[j];",
            "}",
        ]
    return erase


def _filter_code(prefix: str, f: Any, ctype: str, real: str, peek: bool = False) -> tuple[str, str, str]:
    """(struct members, static data, step function) of one filter (and its ``peek``, the output
    for a zero input without advancing, when asked: reset controllers solve each sample with it)."""
    if isinstance(f, DiffusiveFilter):
        return _diffusive_code(prefix, f, ctype, real)
    if f.sos is not None:
        ns = f.sos.shape[0]
        rows = ",\n    ".join(_array(s, ctype) for s in f.sos)
        data = f"static const {real} {prefix}_SOS[{ns}][6] = {{\n    {rows}\n}};\n"
        members = f"    {real} {prefix}_z[{ns}][2];\n"
        step = (
            f"static {real} {prefix}_step({real} (*z)[2], {real} x)\n{{\n"
            f"    int i;\n    for (i = 0; i < {ns}; ++i) {{\n"
            f"        const {real} *c = {prefix}_SOS[i];\n"
            f"        {real} y = c[0] * x + z[i][0];\n"
            f"        z[i][0] = c[1] * x - c[4] * y + z[i][1];\n"
            f"        z[i][1] = c[2] * x - c[5] * y;\n"
            f"        x = y;\n    }}\n    return x;\n}}\n"
        )
        if peek:
            step += (
                f"static {real} {prefix}_peek({real} (*z)[2])\n{{\n"
                f"    int i;\n    {real} x = 0;\n    for (i = 0; i < {ns}; ++i) {{\n"
                f"        x = {prefix}_SOS[i][0] * x + z[i][0];\n    }}\n    return x;\n}}\n"
            )
        return members, data, step
    nb, na = len(f.b) - 1, len(f.a) - 1
    data = f"static const {real} {prefix}_B[{nb + 1}] = {_array(f.b, ctype)};\n"
    data += f"static const {real} {prefix}_A[{na + 1}] = {_array(f.a, ctype)};\n"
    members = f"    {real} {prefix}_eh[{max(nb, 1)}];\n    {real} {prefix}_uh[{max(na, 1)}];\n"
    step = (
        f"static {real} {prefix}_step({real} *eh, {real} *uh, {real} x)\n{{\n"
        f"    int j;\n    {real} acc = {prefix}_B[0] * x;\n"
        f"    for (j = 1; j <= {nb}; ++j) acc += {prefix}_B[j] * eh[j - 1];\n"
        f"    for (j = 1; j <= {na}; ++j) acc -= {prefix}_A[j] * uh[j - 1];\n"
        f"    for (j = {nb} - 1; j > 0; --j) eh[j] = eh[j - 1];\n"
        f"    if ({nb} > 0) eh[0] = x;\n"
        f"    for (j = {na} - 1; j > 0; --j) uh[j] = uh[j - 1];\n"
        f"    if ({na} > 0) uh[0] = acc;\n"
        f"    return acc;\n}}\n"
    )
    if peek:
        step += (
            f"static {real} {prefix}_peek({real} *eh, {real} *uh)\n{{\n"
            f"    int j;\n    {real} acc = 0;\n"
            f"    (void)eh;\n    (void)uh;\n"
            f"    for (j = 1; j <= {nb}; ++j) acc += {prefix}_B[j] * eh[j - 1];\n"
            f"    for (j = 1; j <= {na}; ++j) acc -= {prefix}_A[j] * uh[j - 1];\n"
            f"    return acc;\n}}\n"
        )
    return members, data, step


def _diffusive_args(prefix: str, state: str) -> str:
    return f"{state}->{prefix}_z, &{state}->{prefix}_y, &{state}->{prefix}_vp"


def _call(prefix: str, f: Any, state: str, x: str) -> str:
    if isinstance(f, DiffusiveFilter):
        return f"{prefix}_step({_diffusive_args(prefix, state)}, {x})"
    if f.sos is not None:
        return f"{prefix}_step({state}->{prefix}_z, {x})"
    return f"{prefix}_step({state}->{prefix}_eh, {state}->{prefix}_uh, {x})"


def _peek(prefix: str, f: Any, state: str) -> str:
    """The filter's output for a zero input (its state's contribution), without advancing it."""
    if isinstance(f, DiffusiveFilter):
        return f"{prefix}_peek({_diffusive_args(prefix, state)})"
    if f.sos is not None:
        return f"{prefix}_peek({state}->{prefix}_z)"
    return f"{prefix}_peek({state}->{prefix}_eh, {state}->{prefix}_uh)"


def _clear(prefix: str, f: Any, state: str) -> str:
    if f.sos is not None:
        z = f"{state}->{prefix}_z"
        return f"for (j = 0; j < {f.sos.shape[0]}; ++j) {{ {z}[j][0] = 0; {z}[j][1] = 0; }}"
    return (
        f"for (j = 0; j < {max(len(f.b) - 1, 1)}; ++j) {state}->{prefix}_eh[j] = 0; "
        f"for (j = 0; j < {max(len(f.a) - 1, 1)}; ++j) {state}->{prefix}_uh[j] = 0;"
    )


def _to_zero(rm: Any, ctype: str) -> str:
    return "0"


def _to_value(rm: Any, ctype: str) -> str:
    return f"{_num(rm.K, ctype)} * r / {_num(rm.n_reset * rm.c_r, ctype)}"


def _variable_value(rm: Any, ctype: str) -> str:
    return f"({_num(rm.K, ctype)} * r - {_num(rm.D_r, ctype)} * e) / {_num(rm.n_reset * rm.c_r, ctype)}"


def _state_feedback_value(rm: Any, ctype: str) -> str:
    terms = " + ".join(f"{_num(E, ctype)} * xp[{j}]" for j, E in enumerate(rm.E))
    return f"({terms} + {_num(rm.G, ctype)} * r)"


#: The C expression of each reset map's value ``v``, by the map's class (every map of
#: :data:`frachybrid.hybrid.reset_controllers.RESET_MAPS`; a test keeps the two equal).
C_RESET_VALUES: dict[type, Callable[[Any, str], str]] = {
    ToZero: _to_zero,
    ToValue: _to_value,
    VariableValue: _variable_value,
    StateFeedbackValue: _state_feedback_value,
}


def _reset_value(rm: Any, ctype: str) -> str:
    for cls in type(rm).__mro__:
        if cls in C_RESET_VALUES:
            return C_RESET_VALUES[cls](rm, ctype)
    names = ", ".join(c.__name__ for c in C_RESET_VALUES)
    raise ModelError(f"C export supports the reset maps {names}, got {type(rm).__name__}")


def _instants(cond: Any, Ts: float) -> tuple[list[int], tuple[float, float] | None]:
    """Explicit reset sample indices, and (period, offset) in samples for a periodic condition."""
    times = sorted({math.floor(t / Ts + 0.5) for t in getattr(cond, "times", ()) if t > 0})
    period = None if getattr(cond, "period", None) is None else (cond.period / Ts, cond.offset / Ts)
    return times, period


def _zero_crossing_code(cond: Any, name: str, Ts: float) -> tuple[str, list[str]]:
    """The C that sets ``fired`` at a sign change of ``e`` in the condition's direction."""
    want = {
        "either": "sg != s->last_sign",
        "rising": "sg > 0 && s->last_sign < 0",
        "falling": "sg < 0 && s->last_sign > 0",
    }[cond.direction]
    return "", [
        "        int sg = (es > 0) - (es < 0);",
        f"        if (sg != 0 && s->last_sign != 0 && {want}) fired = 1;",
        "        if (sg != 0) s->last_sign = sg;",
    ]


def _fixed_instants_code(cond: Any, name: str, Ts: float) -> tuple[str, list[str]]:
    """A table of the reset samples and/or the periodic test, setting ``fired``."""
    times, period = _instants(cond, Ts)
    data, body = "", []
    if times:
        table = f"{name}_RESET_SAMPLES"
        data = f"static const long {table}[{len(times)}] = {{{', '.join(map(str, times))}}};\n"
        body += [f"        for (j = 0; j < {len(times)}; ++j) if ({table}[j] == s->k) fired = 1;"]
    if period is not None:
        P, off = period
        off_c, period_c = _num(off, "double"), _num(P, "double")
        body += [
            "        if (s->k > 0) {",
            f"            double m_real = ((double)s->k - {off_c}) / {period_c};",
            "            long m = (long)(m_real + 0.5);",
            f"            long kk = (long)({off_c} + (double)m * {period_c} + 0.5);",
            "            if (m >= 1 && kk == s->k) fired = 1;",
            "        }",
        ]
    return data, body


#: The C of each reset condition (``data`` at file scope, lines setting ``fired``), by the
#: condition's class: every one of ``RESET_CONDITIONS`` that a sampled controller can fire.
C_RESET_CODE: dict[type, Callable[[Any, str, float], tuple[str, list[str]]]] = {
    ZeroCrossing: _zero_crossing_code,
    FixedInstants: _fixed_instants_code,
}
#: Reset conditions the generated C fires.
C_RESET_CONDITIONS: tuple[type, ...] = tuple(C_RESET_CODE)


def _condition_code(cond: Any, name: str, Ts: float) -> tuple[str, list[str]]:
    for cls in type(cond).__mro__:
        if cls in C_RESET_CODE:
            return C_RESET_CODE[cls](cond, name, Ts)
    raise ModelError(
        f"C export supports ZeroCrossing and FixedInstants conditions, got {type(cond).__name__}"
    )


def _reset_step(reset: Any, filters: list[Any], name: str, dtype: str, real: str) -> tuple[str, list[str]]:
    """File-scope data and the body of ``step`` for a reset controller: the filters, the
    condition, the reset of each reset state under the memory policy, and the output."""
    K, n = reset.model, len(filters)
    d, Minv, A = reset.feedthrough, reset.loop_inverse, np.asarray(K.A_r)
    body = [f"    {real} w[{n}], v[{n}];"]
    for i, f in enumerate(filters):  # w = d ⊙ B_r e + q + o
        dB = _num(d[i] * K.B_r[i], dtype)
        body.append(f"    w[{i}] = {dB} * e + {_peek(f'{name}_f{i}', f, 's')} + s->offset[{i}];")
    for i in range(n):  # x = (I - diag(d) A_r)^{-1} w
        row = " + ".join(f"{_num(Minv[i, j], dtype)} * w[{j}]" for j in range(n) if Minv[i, j] != 0)
        body.append(f"    s->x[{i}] = {row or '0'};")
    for i, f in enumerate(filters):  # v = A_r x + B_r e drives the integrators
        row = " + ".join(f"{_num(A[i, j], dtype)} * s->x[{j}]" for j in range(n) if A[i, j] != 0)
        body.append(f"    v[{i}] = {row + ' + ' if row else ''}{_num(K.B_r[i], dtype)} * e;")
        body.append(f"    (void){_call(f'{name}_f{i}', f, 's', f'v[{i}]')};")
    if isinstance(K.condition, ZeroCrossing):  # the trigger: e, or the shaping filter's output
        es = "e" if reset.trigger is None else _call(f"{name}_fs", reset.trigger, "s", "e")
        body.append(f"    {real} es = {es};")
    data, fire = _condition_code(K.condition, name, reset.Ts)
    body += ["    {\n        int fired = 0;", *fire]
    v = _reset_value(K.reset_map, dtype)
    body += ["        if (fired) {", f"            {real} v = {v};", f"            {real} target[{n}];"]
    for i in range(n):
        row = " + ".join(f"{_num(K.A_R[i, j], dtype)} * s->x[{j}]" for j in range(n) if K.A_R[i, j] != 0)
        body.append(f"            target[{i}] = {row or '0'} + {_num(K.B_R[i], dtype)} * v;")
    for i in np.nonzero(np.asarray(K.reset_mask))[0].tolist():
        if reset.rule is not None:
            body += [
                f"            {line}"
                for line in _diffusive_reset(f"{name}_f{i}", filters[i], i, reset.rule, dtype)
            ]
        elif reset.memory == "restart":
            body.append(f"            {_clear(f'{name}_f{i}', filters[i], 's')}")
            body.append(f"            s->offset[{i}] = target[{i}];")
        else:
            body.append(f"            s->offset[{i}] += target[{i}] - s->x[{i}];")
        body.append(f"            s->x[{i}] = target[{i}];")
    body += ["        }", "    }", "    s->k += 1;"]
    u = " + ".join(f"{_num(K.C_r[i], dtype)} * s->x[{i}]" for i in range(n))
    body.append(f"    return {u} + {_num(K.D_r, dtype)} * e + {_num(K.feedforward, dtype)} * r;")
    return data, body


def generate(ctrl: Any, name: str, dtype: str = "double", directory: Any = None) -> dict[str, str]:
    """C sources for a :class:`DiscreteController` or :class:`DiscreteResetController`.

    Parameters
    ----------
    name : str
        A C identifier; prefixes every symbol and names the files ``name.h``, ``name.c``.
    dtype : {"double", "float"}
    directory : path, optional
        Also write the files there (created).

    Returns
    -------
    dict
        ``{"name.h": ..., "name.c": ..., "main.c": ...}``.
    """
    from frachybrid.discrete.controller import DiscreteController
    from frachybrid.discrete.reset import DiscreteResetController

    name = check_name(name)
    if dtype not in ("double", "float"):
        raise ModelError(f"dtype must be 'double' or 'float', got {dtype!r}")
    real = f"{name}_real"
    if isinstance(ctrl, DiscreteController):
        filters, reset = [ctrl], None
    elif isinstance(ctrl, DiscreteResetController):
        filters, reset = list[Any](ctrl.filters), ctrl
    else:
        raise ModelError(
            f"C export needs a DiscreteController or DiscreteResetController, got {type(ctrl).__name__}"
        )
    members, data, steps = "", "", ""
    for i, f in enumerate(filters):
        m, d, st = _filter_code(f"{name}_f{i}", f, dtype, real, peek=reset is not None)
        members, data, steps = members + m, data + d, steps + st
    if reset is not None and reset.trigger is not None:
        m, d, st = _filter_code(f"{name}_fs", reset.trigger, dtype, real)
        members, data, steps = members + m, data + d, steps + st
    body = ["    int j;", "    (void)j;", "    (void)r;", "    (void)xp;"]
    if reset is None:
        body.append(f"    return {_call(name + '_f0', filters[0], 's', 'e')};")
        extra_members = ""
    else:
        n = len(filters)
        extra_members = f"    {real} x[{n}];\n    {real} offset[{n}];\n    int last_sign;\n    long k;\n"
        reset_data, reset_body = _reset_step(reset, filters, name, dtype, real)
        data += reset_data
        body += reset_body
    files = {
        f"{name}.h": _header(ctrl, name, dtype, real, members + extra_members),
        f"{name}.c": _source(name, real, data, steps, body),
        "main.c": _main(name, real),
    }
    if directory is not None:
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        for fname, text in files.items():
            (out / fname).write_text(text, encoding="ascii", errors="replace")
    return files


def _header(ctrl: Any, name: str, dtype: str, real: str, members: str) -> str:
    up = name.upper()
    ts_c = _num(ctrl.Ts, "double")
    return f"""/* {name}.h: generated by frachybrid from {comment_text(repr(ctrl))}.
 * Sampling period {ts_c} s; call {name}_step once per sample. Portable C99, no allocation. */
#ifndef {up}_H
#define {up}_H

typedef {dtype} {real};

#define {up}_TS {ts_c}

typedef struct {{
{members}    int unused;
}} {name}_state;

/* Zero state (filters cleared, no reset yet). */
void {name}_init({name}_state *s);
/* One sample: u_k from e_k (error), r (reference) and xp (plant states, output coordinates; may be NULL
   unless the reset value is a state feedback). */
{real} {name}_step({name}_state *s, {real} e, {real} r, const {real} *xp);

#endif
"""


def _source(name: str, real: str, data: str, steps: str, body: list[str]) -> str:
    init = [f"    static const {name}_state zero;  /* static storage: all zero */", "    *s = zero;"]
    return f"""/* {name}.c: generated by frachybrid. */
#include <stddef.h>
#include "{name}.h"

{data}
{steps}
void {name}_init({name}_state *s)
{{
{chr(10).join(init)}
}}

{real} {name}_step({name}_state *s, {real} e, {real} r, const {real} *xp)
{{
{chr(10).join(body)}
}}
"""


def _main(name: str, real: str) -> str:
    return f"""/* main.c: reads lines "e r [xp0 xp1 ...]" from stdin, prints u per line (%.17g). */
#include <stdio.h>
#include <stdlib.h>
#include "{name}.h"

int main(void)
{{
    char line[4096];
    {name}_state s;
    {name}_init(&s);
    while (fgets(line, sizeof line, stdin)) {{
        char *p = line, *end;
        double v[34];
        {real} xp[32];
        int n = 0, j;
        while (n < 34) {{
            double x = strtod(p, &end);
            if (end == p) break;
            v[n++] = x;
            p = end;
        }}
        if (n == 0) continue;
        for (j = 2; j < n; ++j) xp[j - 2] = ({real})v[j];
        printf("%.17g\\n", (double){name}_step(&s, ({real})v[0], ({real})(n > 1 ? v[1] : 0.0), xp));
    }}
    return 0;
}}
"""
