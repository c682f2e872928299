"""The error a failed simulation raises, whichever driver and engine ran it."""

__all__ = ["SimulationError"]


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
