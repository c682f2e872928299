"""C99 from a traced step: the instructions of the CasADi function, one statement each.

CasADi traces the kernels and simplifies the graph (common subexpressions,
constants folded); this module writes that graph as straight-line C, one
assignment per instruction, in one ``static`` function, with ``<math.h>``
only. CasADi's own generator (``Function.generate``) was measured on the
same function first: its 525 lines export 20 functions with a work-array
interface (``casadi_f0(arg, res, iw, w, mem)``) and do not compile with
``-Wall -Wextra -Werror`` (unused parameters ``iw``, ``w``, ``mem``). The
instruction list is CasADi's public API (``instruction_id``,
``instruction_input``, ...), the same the Python Jacobian emitter of
:mod:`tceas_ctrl.symbolic` reads.

Precision: ``double`` (the simulation's arithmetic) or ``float``; every
literal and math function is typed to it, so no expression is promoted to
double in single precision.
"""

import math

__all__ = ["Precision", "PRECISIONS", "step_body", "c_literal"]


class Precision:
    """How a C type writes its literals and names its math functions."""

    def __init__(self, name, ctype, suffix, digits):
        self.name, self.ctype, self.suffix, self.digits = name, ctype, suffix, digits

    def literal(self, value):
        return c_literal(value, self)

    def fn(self, name):
        """The math.h function `name` of this precision (``tanh`` or ``tanhf``)."""
        return name + self.suffix

    def __repr__(self):
        return f"Precision({self.name!r})"


#: ``double``: 17 significant digits round-trip every double; ``float``: 9.
PRECISIONS = {"double": Precision("double", "double", "", 17),
              "single": Precision("single", "float", "f", 9)}


def c_literal(value, precision):
    """`value` as a C literal of `precision` (``1.5``, ``1.5f``, ``(-2.0)``, ``INFINITY``)."""
    value = float(value)
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    if math.isnan(value):
        raise ValueError("a NaN constant cannot be written as C")
    text = f"{value:.{precision.digits}g}"
    if "e" not in text and "." not in text:
        text += ".0"
    text += "f" if precision.suffix == "f" else ""
    return f"({text})" if value < 0 else text


def _operations(precision):
    import casadi as ca
    f, one, zero = precision.fn, precision.literal(1.0), precision.literal(0.0)
    two = precision.literal(2.0)
    truth = f"? {one} : {zero})"
    table = {
        "ASSIGN": "{0}", "ADD": "{0} + {1}", "SUB": "{0} - {1}", "MUL": "{0} * {1}",
        "DIV": "{0} / {1}", "NEG": "-{0}", "TWICE": two + " * {0}", "SQ": "{0} * {0}",
        "INV": one + " / {0}", "POW": f("pow") + "({0}, {1})",
        "CONSTPOW": f("pow") + "({0}, {1})", "EXP": f("exp") + "({0})",
        "LOG": f("log") + "({0})", "SQRT": f("sqrt") + "({0})", "SIN": f("sin") + "({0})",
        "COS": f("cos") + "({0})", "TAN": f("tan") + "({0})", "ASIN": f("asin") + "({0})",
        "ACOS": f("acos") + "({0})", "ATAN": f("atan") + "({0})",
        "SINH": f("sinh") + "({0})", "COSH": f("cosh") + "({0})",
        "TANH": f("tanh") + "({0})", "ATAN2": f("atan2") + "({0}, {1})",
        "FABS": f("fabs") + "({0})", "FMIN": f("fmin") + "({0}, {1})",
        "FMAX": f("fmax") + "({0}, {1})", "FLOOR": f("floor") + "({0})",
        "CEIL": f("ceil") + "({0})", "COPYSIGN": f("copysign") + "({0}, {1})",
        "ERF": f("erf") + "({0})", "FMOD": f("fmod") + "({0}, {1})",
        # CasADi's sign, comparisons and logic give 1 or 0 (reals), as in the simulation
        "SIGN": "({0} > " + zero + " ? " + one + " : ({0} < " + zero + " ? -" + one
                + " : " + zero + "))",
        "LT": "({0} < {1} " + truth, "LE": "({0} <= {1} " + truth,
        "EQ": "({0} == {1} " + truth, "NE": "({0} != {1} " + truth,
        "NOT": "({0} == " + zero + " " + truth,
        "AND": "({0} != " + zero + " && {1} != " + zero + " " + truth,
        "OR": "({0} != " + zero + " || {1} != " + zero + " " + truth,
        "IF_ELSE_ZERO": "({0} != " + zero + " ? {1} : " + zero + ")",
    }
    return {getattr(ca, "OP_" + name): text for name, text in table.items()}


def step_body(step, precision, inputs, outputs, indent="    "):
    """The statements of one sample: C that reads `inputs` and writes `outputs`.

    Parameters
    ----------
    step : DigitalStep
    precision : Precision
    inputs : sequence of callable
        For the function's inputs ``t, x, u, y_time, P``: ``f(nz) -> C
        expression`` of entry `nz` (a parameter that is not tunable is written
        as its literal by the caller's callable).
    outputs : sequence of callable
        For ``x_next, y``: ``f(nz) -> C lvalue``.

    Returns
    -------
    list of str
    """
    import casadi as ca
    fn, ops = step.function, _operations(precision)
    lines, width = [], fn.sz_w()
    ctype = precision.ctype
    for k in range(fn.n_instructions()):
        op, out = fn.instruction_id(k), fn.instruction_output(k)
        args = fn.instruction_input(k)
        if op == ca.OP_OUTPUT:
            which, nz = out
            lines.append(f"{indent}{outputs[which](nz)} = w[{args[0]}];")
            continue
        if not 0 <= out[0] < width:
            raise ValueError(f"instruction {k} writes w[{out[0]}], outside the work vector "
                             f"of {width}")
        if op == ca.OP_CONST:
            value = precision.literal(fn.instruction_constant(k))
            lines.append(f"{indent}w[{out[0]}] = {value};")
        elif op == ca.OP_INPUT:
            which, nz = args
            lines.append(f"{indent}w[{out[0]}] = {inputs[which](nz)};")
        elif op in ops:
            lines.append(f"{indent}w[{out[0]}] = "
                         + ops[op].format(*[f"w[{a}]" for a in args]) + ";")
        else:
            raise ValueError(f"CasADi operation {op} has no C form here")
    return [f"{indent}{ctype} w[{max(width, 1)}];"] + lines
