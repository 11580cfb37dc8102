"""The exceptions OCCT raises through OCP, as one tuple for ``except`` clauses.

OCP translates each OCCT exception class into its own Python class derived from
``Exception``: ``Standard_OutOfRange``, ``StdFail_NotDone`` or ``gp_VectorWithNullMagnitude``
are not subclasses of ``Standard_Failure`` in Python, so ``except Standard_Failure`` lets
them through. :data:`OCCT_FAILURES` holds every such class of the OCP modules.
"""
from __future__ import annotations

import types

import OCP.OCP as _ocp
from OCP.Standard import Standard_Failure

__all__ = ["OCCT_FAILURES"]


#: OCCT's translations of process signals (interrupts) are not failures of a computation
_SIGNALS = ("OSD_SIG", "OSD_Exception_CTRL_BREAK")


def _failures() -> tuple[type[Exception], ...]:
    found: list[type[Exception]] = [Standard_Failure]
    for name in dir(_ocp):
        module = getattr(_ocp, name)
        if not isinstance(module, types.ModuleType):
            continue
        for attr in dir(module):
            obj = getattr(module, attr, None)
            if isinstance(obj, type) and issubclass(obj, Exception) and obj not in found and not attr.startswith(_SIGNALS):
                found.append(obj)
    return tuple(found)


#: every OCCT exception class OCP defines (``Standard_Failure`` first)
OCCT_FAILURES: tuple[type[Exception], ...] = _failures()
