"""Two math backends for the kernels: plain floats (fast) and numpy arrays (vectorized).

A kernel written against ``xp`` runs on floats with :data:`SCALAR`, inside
every right-hand-side evaluation, and on whole trajectories with
:data:`ARRAY`, when the compiled loop reconstructs the outputs from the
states in one pass. The same arithmetic serves both, so the two cannot
drift apart.

Examples
--------
>>> import numpy as np
>>> from tceas_ctrl.backend import ARRAY, SCALAR
>>> def f(v, xp=SCALAR):
...     return xp.tanh(2.0 * v) + xp.maximum(v, 0.0)
>>> float(f(0.5)) == float(f(np.array([0.5]), ARRAY)[0])
True
"""

import math

import numpy as np

__all__ = ["SCALAR", "ARRAY", "MathBackend"]


class MathBackend:
    """A named set of math functions (``sin``, ``tanh``, ``clip``, ...) for the kernels.

    Its own class (not a plain namespace) so that :mod:`tceas_ctrl.jit` can
    teach numba what :data:`SCALAR` is and compile the same kernels.
    """

    def __init__(self, name, **functions):
        self.name = name
        self.__dict__.update(functions)

    def __repr__(self):
        return f"<MathBackend {self.name!r}>"


def _clip(value, low, high):
    return low if value < low else high if value > high else value


#: Functions of Python floats (the :mod:`math` module, ``max``, ``min``).
SCALAR = MathBackend(
    "scalar", sin=math.sin, cos=math.cos, tanh=math.tanh, exp=math.exp, sqrt=math.sqrt,
    floor=math.floor,
    abs=abs, maximum=max, minimum=min, clip=_clip, any=bool, where=lambda c, a, b: a if c else b,
    logical_and=lambda a, b: a and b, logical_or=lambda a, b: a or b, zeros=np.zeros)

#: The same functions on numpy arrays, element-wise.
ARRAY = MathBackend(
    "array", sin=np.sin, cos=np.cos, tanh=np.tanh, exp=np.exp, sqrt=np.sqrt, floor=np.floor,
    abs=np.abs, maximum=np.maximum, minimum=np.minimum, clip=np.clip,
    any=lambda c: bool(np.any(c)), where=np.where, logical_and=np.logical_and,
    logical_or=np.logical_or, zeros=np.zeros)
