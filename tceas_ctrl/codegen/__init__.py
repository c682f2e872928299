"""From the toolbox to the drive: the digital controller as generated C code.

* :mod:`~tceas_ctrl.codegen.step`: the sample step of a
  :class:`~tceas_ctrl.SampledLoop`'s digital controller, traced from the
  kernels the simulations run (:func:`digital_step`);
* :mod:`~tceas_ctrl.codegen.c_code`: that step as straight-line C99;
* :mod:`~tceas_ctrl.codegen.library`: the library's files, its build with the
  system's ``cc``, and :class:`CController` (ctypes);
* :mod:`~tceas_ctrl.codegen.pil`: the generated code as the controller of a
  sampled-data simulation (processor in the loop).

Needs CasADi (the ``[fast]`` extra) to trace, and a C compiler to build.
"""

from .library import CFLAGS, CController, build_shared, write_library
from .step import DigitalStep, digital_step

__all__ = ["digital_step", "DigitalStep", "write_library", "build_shared", "CController",
           "CFLAGS"]
