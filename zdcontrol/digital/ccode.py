"""C99 code of a controller's law and sampled step: :func:`export_c`.

Every expression is printed by sympy's :class:`~sympy.printing.c.C99CodePrinter`
after :func:`sympy.cse` (common subexpressions shared as ``const`` locals);
only the fixed control flow around them (reading the arrays, the hold rule
of :mod:`zdcontrol.blocks.sampled`) is a template. The model's parameters
stay symbolic and are read from a ``<name>_params`` struct whose defaults are
the model's values, so one build serves a rig whose parameters were
re-identified.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

import sympy as sp
from sympy.codegen.ast import float32, float64, real
from sympy.printing.c import C99CodePrinter

from ..base.files import OutputDirectory, output_directory
from ..base.validation import check_choice
from ..blocks.law import ControllerLaw, controller_law
from ..blocks.sampled import SampledController, sampled
from ..exceptions import ArgumentError, ArgumentTypeError
from ..symbolic.names import private_symbols
from .cnames import C_KEYWORDS, C_PREFIX, c_comment, check_c_name

__all__ = ["C_KEYWORDS", "export_c"]


#: Default sample period written into the parameters of a continuous
#: controller's export (set ``p.dt`` to the board's period).
DEFAULT_DT = 1e-3

#: The fields of the parameter struct besides the model's parameters.
_OWN_FIELDS = ("dt", "tol")


class _Printer:
    """A C99 printer for one precision, and the block writer around it."""

    def __init__(self, precision: str):
        alias = float32 if precision == "float" else float64
        self.printer = C99CodePrinter({"type_aliases": {real: alias}})
        self.ctype = precision
        self.suffix = "F" if precision == "float" else ""

    def expr(self, expr) -> str:
        return self.printer.doprint(expr)

    def block(self, exprs: dict, prefix: str = "cse_") -> tuple[str, dict]:
        """``const`` locals for the common subexpressions; printed results."""
        keys = list(exprs)
        repl, reduced = sp.cse(
            [exprs[k] for k in keys], symbols=sp.numbered_symbols(prefix)
        )
        lines = [f"    const {self.ctype} {s} = {self.expr(e)};" for s, e in repl]
        return "\n".join(lines), {
            k: self.expr(r) for k, r in zip(keys, reduced, strict=True)
        }


def _locals(law: ControllerLaw, ctype: str, exprs, names: dict) -> str:
    """``const`` locals for the parameters, states and references used."""
    used = set().union(*(sp.sympify(e).free_symbols for e in exprs))
    lines = [
        f"    const {ctype} {names[q]} = p->{q.name};"
        for q in law.parameters
        if names[q] in used
    ]
    lines += [
        f"    const {ctype} {names[q]} = x[{i}];"
        for i, q in enumerate(law.states)
        if names[q] in used
    ]
    lines += [
        f"    const {ctype} {names[q]} = yd[{i}];"
        for i, q in enumerate(law.references)
        if names[q] in used
    ]
    return "\n".join(["    (void)p; (void)x; (void)yd;", *lines])


def _c_names(law: ControllerLaw) -> dict:
    """The C spelling of each symbol of the law: private names for the
    user's (``zdv<k>_<name>``), ``own`` for the controller's state."""
    mapping = private_symbols([*law.parameters, *law.states, *law.references], C_PREFIX)
    if law.own_state is not None:
        mapping[law.own_state] = sp.Symbol("own", real=True)
    return mapping


def _rename(names: dict, expr):
    """``expr`` in C spellings; the hold's internal symbols (``_w``,
    ``_psi1``...) become ``zd_w``, ``zd_psi1``..."""
    sub = dict(names)
    for sym in expr.free_symbols:
        if sym not in sub and sym.name.startswith("_"):
            sub[sym] = sp.Symbol("zd" + sym.name, real=True)
    stray = sorted(str(s) for s in expr.free_symbols if s not in sub)
    if stray:
        raise ArgumentError(
            f"the controller's law uses {stray}, which the C step cannot read (it "
            "reads the parameters, the plant's states and yd[0..r]); export a law "
            "in those symbols"
        )
    return expr.xreplace(sub)


def _check_fields(law: ControllerLaw) -> None:
    for symbol in law.parameters:
        check_c_name(symbol.name, "the model parameter")
        if symbol.name in _OWN_FIELDS:
            raise ArgumentError(
                f"the model parameter {symbol.name!r} has the name of a field the "
                f"parameter struct has for itself ({', '.join(_OWN_FIELDS)}); "
                "rename the parameter"
            )


def _source(block: SampledController, name: str, printer: _Printer, dt: float) -> tuple:
    law = block.law
    ct_, sfx = printer.ctype, printer.suffix
    nx, nref, ns = len(law.states), len(law.references), block.nstates
    N = name.upper()
    params = [(p.name, float(v)) for p, v in law.parameters.items()]
    _check_fields(law)
    names = _c_names(law)
    tol = law.tol if law.tol is not None else 0.0
    fields = "\n".join(f"    {ct_} {n};  /* default {v!r} */" for n, v in params)
    defaults = "\n".join(
        f"    p->{n} = {printer.expr(sp.Float(v))};" for n, v in params
    )
    ex = {
        k: _rename(names, v)
        for k, v in block.expressions.items()
        if isinstance(v, sp.Expr) and not isinstance(v, sp.Symbol)
    }
    if block.dynamic:
        head = _locals(law, ct_, [ex["g"], ex["alpha"]], names)
        law_body, res = printer.block({"g": ex["g"]})
        step_body, sres = printer.block({"g": ex["g"], "alpha": ex["alpha"]})
        rule = (
            "exact for the frozen coefficients (exponential Euler)"
            if block.method == "zoh" and block.affine_in_state
            else "forward Euler"
        )
        if block.method == "zoh" and block.affine_in_state:
            update = (
                f"    const {ct_} zd_z = zd_alpha * p->dt;\n"
                f"    const {ct_} zd_phi1 = (zd_z == 0.0{sfx}) ? 1.0{sfx} : "
                f"{'expm1f' if ct_ == 'float' else 'expm1'}(zd_z) / zd_z;\n"
                f"    state[0] = own + p->dt * zd_phi1 * zd_g;"
            )
        else:
            update = "    (void)zd_alpha;\n    state[0] = own + p->dt * zd_g;"
        step = (
            f"    const {ct_} own = state[0];\n{head}\n{step_body}\n"
            f"    const {ct_} zd_g = {sres['g']};\n"
            f"    const {ct_} zd_alpha = {sres['alpha']};\n"
            f"    *u = own;\n{update}\n    return 0;"
        )
        law_doc = "du/dt of the controller's state (gradient dynamics)"
        law_fn = f"{head}\n{law_body}\n    return {res['g']};"
    else:
        law_body, res = printer.block({"u": ex["u"]})
        a_expr = _rename(names, law.decoupling)
        rule = {
            "zoh": "hold the law's value at the sample",
            "euler": "Euler-type hold: w = u_star + (T/2) d(u_star)/dt",
            "taylor": "Taylor-type hold: w = u_star + (T/2) D1 + (T^2/6) D2 "
            "- (T/12) (D1 - D1[k-1]), D1, D2 the first two time derivatives of "
            "u_star along the model under w",
        }[block.method]
        first, r = printer.block({"u": ex["u"], "a": a_expr})
        later = {}
        if block.method != "zoh":
            later = {"D1_0": ex["D1_0"], "D1_1": ex["D1_1"]}
        if block.method == "taylor":
            later["D2"] = ex["D2"]
        second, r2 = printer.block(later, "cseb_") if later else ("", {})
        T, ydr, one = "p->dt", f"yd[{nref - 1}]", f"1.0{sfx}"
        head = _locals(law, ct_, [ex["u"], a_expr, *later.values()], names)
        guard = (
            f"    if (!(fabs{'f' if ct_ == 'float' else ''}({r['a']}) >= p->tol)) "
            "return 1;\n"
            if law.tol is not None
            else ""
        )
        if block.method == "zoh":
            body = f"{first}\n{guard}    *u = {r['u']};\n    (void)state;"
        elif block.method == "euler":
            body = (
                f"{first}\n{guard}"
                f"    const {ct_} zd_psi1 = (state[1] >= {one})"
                f" ? ({ydr} - state[0]) / {T} : 0.0{sfx};\n{second}\n"
                f"    *u = ({r['u']} + 0.5{sfx} * {T} * ({r2['D1_0']})) / "
                f"({one} - 0.5{sfx} * {T} * ({r2['D1_1']}));\n"
                f"    state[0] = {ydr};\n    state[1] = {one};"
            )
        else:
            body = (
                f"{first}\n{guard}"
                f"    {ct_} zd_psi1 = 0.0{sfx}, zd_psi2 = 0.0{sfx};\n"
                f"    if (state[4] >= 2.0{sfx}) {{\n"
                f"        zd_psi1 = (3.0{sfx} * {ydr} - 4.0{sfx} * state[0] + state[1])"
                f" / (2.0{sfx} * {T});\n"
                f"        zd_psi2 = ({ydr} - 2.0{sfx} * state[0] + state[1])"
                f" / ({T} * {T});\n"
                f"    }} else if (state[4] >= {one}) {{\n"
                f"        zd_psi1 = ({ydr} - state[0]) / {T};\n    }}\n"
                f"    const {ct_} zd_w = (state[4] >= {one}) ? state[2] : {r['u']};\n"
                f"{second}\n"
                f"    {ct_} zd_num = {r['u']} + 0.5{sfx} * {T} * ({r2['D1_0']}) + "
                f"{T} * {T} / 6.0{sfx} * ({r2['D2']});\n"
                f"    {ct_} zd_den = {one} - 0.5{sfx} * {T} * ({r2['D1_1']});\n"
                f"    if (state[4] >= {one}) {{\n"
                f"        zd_num -= {T} / 12.0{sfx} * (({r2['D1_0']}) - state[3]);\n"
                f"        zd_den += {T} / 12.0{sfx} * ({r2['D1_1']});\n    }}\n"
                f"    const {ct_} zd_w_new = zd_num / zd_den;\n"
                f"    *u = zd_w_new;\n"
                f"    state[1] = state[0];\n    state[0] = {ydr};\n"
                f"    state[2] = zd_w_new;\n"
                f"    state[3] = ({r2['D1_0']}) + ({r2['D1_1']}) * zd_w_new;\n"
                f"    state[4] = (state[4] >= 2.0{sfx}) ? 2.0{sfx} : state[4] + {one};"
            )
        step = f"{head}\n{body}\n    return 0;"
        law_doc = "the control u of the static law"
        law_fn = (
            f"{_locals(law, ct_, [ex['u']], names)}\n    (void)own;\n{law_body}\n"
            f"    return {res['u']};"
        )
    args = f"const {name}_params *p, const {ct_} x[{nx}], const {ct_} yd[{nref}]"
    sig_law = f"{ct_} {name}_law({args}, {ct_} own)"
    sig_step = f"int {name}_step({args}, {ct_} *state, {ct_} *u)"
    # user text reaches the header only through c_comment
    state_names = c_comment(", ".join(block.state_labels) or "none")
    x_names = c_comment(", ".join(s.name for s in law.states))
    yd_names = ", ".join(f"yd[{i}]" for i in range(nref))
    law_text = c_comment(str(law.law))
    who = (
        f"Controller '{c_comment(law.name)}' ({c_comment(law.kind)}), designed on "
        f"the model '{c_comment(law.system.name)}'."
    )
    header = f"""/* {name}.h -- generated by zdcontrol.digital.export_c; do not edit.
 *
 * {who}
 * Continuous law ({law_doc}), model parameters symbolic:
 *   {law_text}
 * Sampled step: method '{block.method}': {rule}.
 * Precision: {ct_}.
 *
 * Signatures:
 *   void {name}_default_params({name}_params *p);
 *       Fill p with the model's parameter values, dt = {dt!r} s and the
 *       singularity tolerance tol = {tol!r}.
 *   void {name}_init({ct_} *state);
 *       Initial controller state ({N}_NSTATE = {ns} values: {state_names}).
 *   {sig_law};
 *       The continuous law at plant state x = ({x_names}) and reference
 *       yd = ({yd_names}) (yd[k] is the k-th time derivative of the desired
 *       output); own is the controller's own state u (ignored by a static law).
 *   {sig_step};
 *       One sample at period p->dt: writes the value to hold until the next
 *       sample to *u, advances state; returns 0, or 1 (u untouched) when the
 *       law's divisor |L_G L_f^(r-1) h| is below p->tol.
 */
#ifndef {N}_H
#define {N}_H

#define {N}_NX {nx}
#define {N}_NREF {nref}
#define {N}_NSTATE {ns}

typedef struct {{
{fields}
    {ct_} dt;   /* sample period (s) */
    {ct_} tol;  /* singularity tolerance on |L_G L_f^(r-1) h| */
}} {name}_params;

void {name}_default_params({name}_params *p);
void {name}_init({ct_} *state);
{sig_law};
{sig_step};

#endif /* {N}_H */
"""
    init = (
        "\n".join(
            f"    state[{i}] = {printer.expr(sp.Float(v))};"
            for i, v in enumerate(block.initial_vector())
        )
        or "    (void)state;"
    )
    source = f"""/* {name}.c -- generated by zdcontrol.digital.export_c; do not edit.
 * See {name}.h for the signatures. C99; link with -lm.
 */
#include <math.h>
#include "{name}.h"

void {name}_default_params({name}_params *p)
{{
{defaults}
    p->dt = {printer.expr(sp.Float(dt))};
    p->tol = {printer.expr(sp.Float(tol))};
}}

void {name}_init({ct_} *state)
{{
{init}
}}

{sig_law}
{{
{law_fn}
}}

{sig_step}
{{
{step}
}}
"""
    return source, header


def export_c(
    controller,
    directory: str | os.PathLike | OutputDirectory,
    *,
    name: str | None = None,
    precision: Literal["double", "float"] = "double",
    overwrite: bool = False,
) -> tuple[Path, Path]:
    """Write a self-contained C99 source and header for a controller.

    The header documents the four functions in a comment:
    ``<name>_default_params`` (the model's parameter values, ``dt``, ``tol``),
    ``<name>_init`` (the controller's initial state), ``<name>_law`` (the
    continuous law: ``u`` for ZD, ``du/dt`` for ZGD/GD) and ``<name>_step``
    (one sample of :func:`~zdcontrol.digital.sampled`'s rule: the value to
    hold and the next state).

    No user text reaches the code unchecked (:mod:`zdcontrol.digital.cnames`):
    the prefix and the parameter names, which the code keeps as identifiers
    (``p->K_s``), must be plain C identifiers; the states, the references
    and the parameters are read into locals with private names, so any
    model name works (a cart-pole's ``p``, a state called ``x``, ``u`` or
    ``state``); names in the header's comment are escaped. The files are
    written through :class:`~zdcontrol.base.files.OutputDirectory`: never
    through a link, and an existing ``<name>.c``/``<name>.h`` that zdcontrol
    did not write is replaced only with ``overwrite=True``.

    Parameters
    ----------
    controller : ControllerBlock or SampledController
        A continuous ZD/ZGD/GD controller (its step is the ``"zoh"`` rule and
        ``dt`` defaults to 1 ms in the parameters) or a sampled one (its rule
        and period).
    directory : str, os.PathLike or OutputDirectory
        An existing directory, not writable by others.
    name : str, optional
        The C name prefix and file stem (default: the controller's name). An
        ASCII C identifier starting with a letter, not a C/C++ keyword or a C
        library macro.
    precision : {"double", "float"}, default "double"
        The floating-point type of every quantity (``"float"`` also prints
        ``sinf``, ``powf``... and ``F`` literals).
    overwrite : bool, default False
        Replace a ``<name>.c`` or ``<name>.h`` that zdcontrol did not write
        (or that was changed since).

    Returns
    -------
    tuple of pathlib.Path
        The ``.c`` and ``.h`` files written.

    Raises
    ------
    ArgumentTypeError
        If ``controller`` is not a zdcontrol controller, or ``name`` or
        ``precision`` is not a string.
    ArgumentError
        For a name or a parameter name that is not usable as a C identifier,
        a parameter named ``dt`` or ``tol`` (the struct's own fields), or a
        precision other than ``"double"``/``"float"``.
    OutputError
        If ``directory`` does not exist, is not a directory or cannot be
        written.
    OutputExistsError
        If ``<name>.c`` or ``<name>.h`` exists and zdcontrol did not write it
        (or it is a link), without ``overwrite``.
    UnsafeDirectoryError
        If others can write into ``directory``.

    Examples
    --------
    >>> import tempfile, zdcontrol as zd
    >>> from zdcontrol.digital import export_c
    >>> ctrl = zd.zd_controller(zd.plants.flexible_joint(), 10)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     c_file, h_file = export_c(ctrl, tmp, name="fj_zd")
    ...     header = h_file.read_text()
    ...     again = export_c(ctrl, tmp, name="fj_zd")  # zdcontrol's own files
    >>> c_file.name, h_file.name
    ('fj_zd.c', 'fj_zd.h')
    >>> "int fj_zd_step(const fj_zd_params *p" in header
    True
    """
    if isinstance(controller, SampledController):
        block, dt = controller, controller.period
    else:
        controller_law(controller)
        block, dt = sampled(controller, DEFAULT_DT, "zoh"), DEFAULT_DT
    ctype = check_choice(precision, "precision", ("double", "float"))
    if name is None:
        what = "the controller's name (pass name= to choose the C prefix)"
        stem = check_c_name(block.law.name, what)
    else:
        stem = check_c_name(name, "name")
    if not isinstance(directory, str | os.PathLike | OutputDirectory):
        raise ArgumentTypeError(
            f"directory must be a path, got {type(directory).__name__}"
        )
    folder = output_directory(directory, overwrite=overwrite, create=False)
    files = [f"{stem}.c", f"{stem}.h"]
    folder.check(files)
    source, header = _source(block, stem, _Printer(ctype), dt)
    return folder.write_text(files[0], source), folder.write_text(files[1], header)
