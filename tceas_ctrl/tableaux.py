"""Explicit Runge-Kutta steppers as Butcher tableaux: data, emitted for each back end.

A :class:`Tableau` holds the coefficients; :meth:`Tableau.stage_source`
writes the lines of one step for a back end, on Python lists of floats (the
Python sample loop) or on NumPy arrays (the numba sample loop). Both forms
do the same operations in the same order on every element, so the two
sample loops of :func:`tceas_ctrl.simulate_sampled` agree bit for bit.

The stage times ``t + c_i h`` fall on a grid of ``points`` equal parts of
the step (two for the methods here: 0, h/2), on which the blocks of time
alone are tabulated ahead (:meth:`Tableau.table_index`).
"""

from dataclasses import dataclass
from fractions import Fraction

__all__ = ["Tableau", "RK4", "MIDPOINT", "TABLEAUX"]


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge-Kutta method ``(a, b, c)``.

    Attributes
    ----------
    name : str
    a : tuple of tuple of float
        Row ``i`` holds ``a[i][0..i-1]`` (the first row is empty).
    b : tuple of float
        Weights.
    c : tuple of float
        Nodes, each a fraction of the step.
    order : int
    """

    name: str
    a: tuple
    b: tuple
    c: tuple
    order: int

    @property
    def stages(self):
        return len(self.b)

    @property
    def points(self):
        """Parts of a step on which the nodes lie (the table's points per step)."""
        return max(Fraction(c).limit_denominator(64).denominator for c in self.c)

    def table_index(self, i):
        """Offset of stage `i`'s time from the step's first table point."""
        return round(self.c[i] * self.points)

    def stage_source(self, style, f, t="t", indent="    "):
        """Source lines of one step ``x -> x`` for a back end.

        Parameters
        ----------
        style : {'list', 'array'}
            ``'list'``: `x` and the slopes are lists of floats; ``'array'``:
            NumPy arrays.
        f : str
            The call of the right-hand side with ``{t}``, ``{x}`` and ``{s}``
            (the stage's table offset) to fill, for example
            ``'f({t}, {x}, u, s{s})'``.

        t : str
            The name of the step's start time.

        The lines read `t`, ``x`` and the names
        ``a{i}{j}``, ``b{i}`` and ``c{i}`` (the coefficients times the step,
        which the caller binds: :meth:`scaled`).
        """
        lines = []
        for i in range(self.stages):
            terms = [(f"a{i}{j}", f"k{j}") for j, a in enumerate(self.a[i]) if a != 0.0]
            time = t if self.c[i] == 0.0 else f"{t} + c{i}"
            lines.append(f"{indent}k{i} = " + f.format(
                t=time, x=_combination(style, terms), s=self.table_index(i)))
        terms = [(f"b{i}", f"k{i}") for i, b in enumerate(self.b) if b != 0.0]
        lines.append(f"{indent}x = {_combination(style, terms)}")
        return lines

    def scaled(self, h):
        """``{'a10': a[1][0] h, ..., 'b0': b[0] h, ..., 'c1': c[1] h}`` for a step `h`."""
        names = {f"a{i}{j}": a * h for i, row in enumerate(self.a) for j, a in enumerate(row)}
        names.update({f"b{i}": b * h for i, b in enumerate(self.b)})
        names.update({f"c{i}": c * h for i, c in enumerate(self.c)})
        return names


def _combination(style, terms):
    """``x + (a k + ...)``, elementwise, in the order of `terms`.

    The increments are summed before they are added to ``x``: one rounding
    at the size of the state per stage, not one per term.
    """
    if not terms:
        return "x"
    suffix = "" if style == "array" else "_"
    body = " + ".join(f"{c} * {k}{suffix}" for c, k in terms)
    body = body if len(terms) == 1 else f"({body})"
    if style == "array":
        return f"x + {body}"
    ks = [k for _, k in terms]
    return (f"[x_ + {body} for x_, " + ", ".join(f"{k}_" for k in ks)
            + f" in zip(x, {', '.join(ks)})]")


#: Classical fourth-order Runge-Kutta.
RK4 = Tableau("rk4", a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
              b=(1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0), c=(0.0, 0.5, 0.5, 1.0), order=4)
#: The explicit midpoint rule (second order, two stages).
MIDPOINT = Tableau("rk2", a=((), (0.5,)), b=(0.0, 1.0), c=(0.0, 0.5), order=2)
#: The steppers of :func:`tceas_ctrl.simulate_sampled`, by name.
TABLEAUX = {t.name: t for t in (RK4, MIDPOINT)}
