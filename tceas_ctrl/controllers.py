"""Controllers named in text: the paper's three by name, yours as ``"module:function"``.

A campaign spec (``"controllers": ["ARSTC", "mypkg.ctrl:make_pd"]``) or a
command line names a controller as text, so that it can be stored and sent
to worker processes. :func:`controller_block` turns such a name into what
:func:`tceas_ctrl.closed_loop` takes: one of the paper's names as it is, or
the block that ``function()`` of ``module`` returns.

The function may take, by keyword, what the run knows and the controller
might need: ``controller_model`` (the :class:`~tceas_ctrl.PlantParams` the
controller believes: a campaign's drawn model error) and ``digital`` (the
:class:`~tceas_ctrl.DigitalParams` of a sampled loop, whose controller is a
discrete-time block at ``digital.Ts``). It receives those it names.

Examples
--------
>>> is_user_controller("ARSTC"), is_user_controller("mypkg.ctrl:make_pd")
(False, True)
"""

import importlib
import inspect

import control as ct

from .blocks.contract import check_role

__all__ = ["PAPER_CONTROLLERS", "is_user_controller", "controller_factory", "controller_block"]

#: The paper's controllers, by name.
PAPER_CONTROLLERS = ("ARSTC", "ARSC", "ARC")
#: What a controller's function may take by keyword.
OFFERED = ("controller_model", "digital")


def is_user_controller(name):
    """Whether `name` names a function (``"module:function"``) rather than a paper's controller."""
    return isinstance(name, str) and ":" in name


def controller_factory(name):
    """The function that ``"module:function"`` names, imported.

    Raises
    ------
    ValueError
        If `name` is not of the form ``"module:function"``, the module cannot
        be imported, or it has no such callable.
    """
    if not is_user_controller(name):
        raise ValueError(f"controller = {name!r} is not allowed: must be one of "
                         + ", ".join(repr(c) for c in PAPER_CONTROLLERS)
                         + " or 'module:function' (a function that returns a controller block)")
    module_name, _, attribute = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f"controller = {name!r}: module {module_name!r} cannot be imported "
                         f"({error}); is it on sys.path (PYTHONPATH, or the working "
                         "directory)?") from None
    factory = module
    for part in attribute.split("."):
        factory = getattr(factory, part, None)
    if not callable(factory):
        raise ValueError(f"controller = {name!r}: module {module_name!r} has no function "
                         f"{attribute!r}")
    return factory


def controller_block(name, controller_model=None, digital=None):
    """What :func:`tceas_ctrl.closed_loop` takes for the controller named `name`.

    Parameters
    ----------
    name : str
        ``'ARSTC'``, ``'ARSC'``, ``'ARC'`` (returned as they are), or
        ``"module:function"``.
    controller_model : PlantParams, optional
        Passed to the function if it takes ``controller_model``.
    digital : DigitalParams, optional
        Passed to the function if it takes ``digital``; with it the block
        must be discrete-time at ``digital.Ts``.

    Returns
    -------
    str or control.NonlinearIOSystem

    Raises
    ------
    ValueError
        For an unknown name, a function that cannot be found, or a block that
        does not fit the controller's contract
        (:class:`~tceas_ctrl.blocks.contract.ContractError`).
    TypeError
        If the function does not return a :class:`control.NonlinearIOSystem`.
    """
    if isinstance(name, str) and name.upper() in PAPER_CONTROLLERS:
        return name.upper()
    factory = controller_factory(name)
    offered = {"controller_model": controller_model, "digital": digital}
    try:
        accepted = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        accepted = {}
    kwargs = {k: v for k, v in offered.items() if k in accepted and v is not None}
    block = factory(**kwargs)
    if not isinstance(block, ct.NonlinearIOSystem):
        raise TypeError(f"controller = {name!r}: the function returned {block!r}, not a "
                        "control.NonlinearIOSystem block")
    return check_role("controller", block, dt=0 if digital is None else digital.Ts)
