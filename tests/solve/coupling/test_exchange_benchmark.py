"""The coupling benchmark's exchange loops run what they say (their figures are not tested
here: speed figures live in ``benchmarks/``)."""

import math

from benchmarks import coupling as B


def test_the_exchange_loop_is_the_affine_step_and_its_floor_runs():
    """Vessel frozen, the RCR FMU's port settled affine: 7 FMI calls a step plus the
    recheck's 6 every AFFINE_RECHECK = 32 steps (and the feedthrough reads between), the same
    count as in a vessel run (test_interface.py); the floor loop's 7 calls succeed."""
    ns, calls = B.exchange_ns_per_step(steps=640, repeats=1)
    assert math.isfinite(ns) and ns > 0.0
    assert 7.0 < calls <= 7.0 + 7.0 / 32.0, calls
    assert B.exchange_fmi_floor_ns(steps=200, repeats=1) > 0.0
