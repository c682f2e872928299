"""The reference block: the commanded angles and their derivatives (spec section 9)."""

from ..signals.reference import as_reference
from ._base import REFERENCE_SIGNALS, JitForm, Kernel, make_block

__all__ = ["reference_block"]


def reference_block(signal="positioning", name="reference", dt=0):
    """A reference signal as a python-control block with no inputs and no states.

    Parameters
    ----------
    signal : {'positioning', 'servo'}, ReferenceSignal or callable
        The paper's positioning or servo command, any
        :class:`~tceas_ctrl.signals.ReferenceSignal` (e.g. a
        :class:`~tceas_ctrl.signals.SampledReference`), or a callable
        ``t -> (xd, vd, ad)``.
    name : str, optional
        Block name (default ``'reference'``).
    dt : float, optional
        Sample time of a digital controller's trajectory generator (the
        signal evaluated at the samples); 0 (default): continuous time.

    Returns
    -------
    control.NonlinearIOSystem
        Outputs ``xdh, xda`` (rad), ``vdh, vda`` (rad/s), ``adh, ada``
        (rad/s^2). The signal object is ``block.tceas.params``.

    Examples
    --------
    >>> ref = reference_block("servo")
    >>> ref.output_labels
    ['xdh', 'xda', 'vdh', 'vda', 'adh', 'ada']
    """
    signal = as_reference(signal)
    evaluate, evaluate_many = signal.evaluate, signal.evaluate_many

    def output(t, x, u):
        return evaluate(t)

    def output_many(t, x, u):
        return evaluate_many(t)

    form = signal.compiled_form()
    jit = JitForm(output=form[0], constants=form[1]) if form is not None else None
    return make_block(Kernel(output=output, output_many=output_many, jit=jit), (),
                      REFERENCE_SIGNALS, (),
                      name, "reference", feedthrough=False, params=signal, dt=dt)
