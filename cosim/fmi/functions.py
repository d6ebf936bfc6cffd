"""The FMI C functions that cosim's compiled loop calls, by slot.

An FMU component's address table (``int64[FN_SLOTS]``, filled by
:meth:`cosim.fmi.instance.FMUInstance.function_addresses`) holds one C function address per
slot; :mod:`cosim.numerics.fmi_calls` calls them from compiled code. The slots and their
functions in the two FMI versions:

=============  =================================  =====================================
slot           FMI 2.0                            FMI 3.0
=============  =================================  =====================================
FN_SET         fmi2SetReal                        fmi3SetFloat64
FN_GET         fmi2GetReal                        fmi3GetFloat64
FN_STEP        fmi2DoStep                         fmi3DoStep
FN_GET_STATE   fmi2GetFMUstate                    fmi3GetFMUState
FN_SET_STATE   fmi2SetFMUstate                    fmi3SetFMUState
FN_DERIV       fmi2GetDirectionalDerivative       fmi3GetDirectionalDerivative
=============  =================================  =====================================

``FMI2`` and ``FMI3`` are the version codes the compiled loop dispatches on.
"""

from __future__ import annotations

FMI2, FMI3 = 2, 3
"""Version codes of FMI 2.0 and FMI 3.0 (integers, for compiled code)."""

FN_SET, FN_GET, FN_STEP, FN_GET_STATE, FN_SET_STATE, FN_DERIV = range(6)
FN_SLOTS = 6

C_NAMES = {
    FMI2: ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SetFMUstate",
           "fmi2GetDirectionalDerivative"),
    FMI3: ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep", "fmi3GetFMUState",
           "fmi3SetFMUState", "fmi3GetDirectionalDerivative"),
}
"""The C function of each slot, per version code."""


def version_code(fmi_version: str) -> int:
    """:data:`FMI2` or :data:`FMI3` for a model description's ``fmiVersion`` ("2.0", "3.0")."""
    if fmi_version == "2.0":
        return FMI2
    if fmi_version == "3.0":
        return FMI3
    raise ValueError(f"unsupported FMI version {fmi_version!r}; allowed: 2.0, 3.0")
