"""One benchmark figure per line, ``name: value unit``, with the calibrator beside each time.

For a time figure :func:`figure` prints three lines::

    openbf_cca_to_periodic_state: 0.447 s
    openbf_cca_to_periodic_state_calibrator: 41.3 ns/cell-step
    openbf_cca_to_periodic_state_scaled: 0.124 s

the figure, the calibrator kernel's time measured right after it (:mod:`benchmarks.calibrator`)
and the figure scaled to the reference machine, ``value * REFERENCE_NS / calibrator``: the
number to hold against the issues' targets. Ratios and counts are printed alone
(``scaled=False``).
"""

from __future__ import annotations

from benchmarks.calibrator import REFERENCE_NS, calibrator_ns


def figure(name: str, value: float, unit: str, fmt: str = ".3f", *, scaled: bool = True,
           note: str = "") -> float | None:
    """Print a figure (and, for a time, its calibrator and scaled value). Returns the scaled
    value (None when not scaled)."""
    tail = f" {note}" if note else ""
    print(f"{name}: {value:{fmt}} {unit}{tail}", flush=True)
    if not scaled:
        return None
    c = calibrator_ns()
    s = value * REFERENCE_NS / c
    print(f"{name}_calibrator: {c:.1f} ns/cell-step", flush=True)
    print(f"{name}_scaled: {s:{fmt}} {unit}", flush=True)
    return s
