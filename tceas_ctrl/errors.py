"""The errors of the simulation core: a failed run, and a diagram that cannot be evaluated."""

__all__ = ["SimulationError", "AlgebraicLoopError"]


class SimulationError(RuntimeError):
    """A simulation failed; the message gives the solver's reason and the time reached.

    Attributes
    ----------
    t_reached : float
        Last time at which the right-hand side was evaluated, s.
    """

    def __init__(self, message, t_reached):
        super().__init__(message)
        self.t_reached = t_reached

    def __reduce__(self):
        # rebuilt with both arguments when it crosses a process pool
        return type(self), (str(self), self.t_reached)


class AlgebraicLoopError(ValueError):
    """The diagram has a cycle of blocks whose outputs depend on their inputs.

    Attributes
    ----------
    cycle : list of str
        Names of the blocks on the cycle, the first repeated at the end.
    """

    def __init__(self, cycle, assumed=()):
        self.cycle = list(cycle)
        message = ("algebraic loop: the outputs of " + " -> ".join(
            repr(name) for name in self.cycle) + " depend on each other at the same instant "
            "(every block on the cycle has direct feedthrough)")
        assumed = [name for name in dict.fromkeys(self.cycle) if name in assumed]
        if assumed:
            message += (f"; {assumed} are not tceas-ctrl blocks and were assumed to have "
                        "feedthrough: if their outputs depend only on their states, say so with "
                        f"feedthrough={{{assumed[0]!r}: False}} (compile_loop or simulate), or "
                        "use simulate(..., engine='interconnect')")
        else:
            message += "; break it with a block that has states"
        super().__init__(message)
