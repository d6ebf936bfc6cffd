"""Cost of one co-simulation step of the cosim FMUs, called from Python through cosim's FMI layer.

``python -m benchmarks.fmu_python [FMU_DIR]`` prints, for each FMI 2.0 FMU, the wall time
per ``fmi2DoStep`` alone and per lockstep cycle (set one input, ``fmi2DoStep``, get one
output), over 20,000 steps of 1e-4 s, through :class:`cosim.fmi.instance.Stepper` (the FMU's
C functions with preallocated ctypes buffers, as :mod:`cosim.clinical.liver` steps its FMU).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from cosim.core import resources
from cosim.fmi.instance import FMUInstance

N_STEPS = 20_000


def step_cost(path: Path, n: int = N_STEPS) -> tuple[float, float]:
    """(seconds per doStep, seconds per set-input/doStep/get-output cycle)."""
    with FMUInstance(path) as fmu:
        inp = next(v for v in fmu.md.modelVariables if v.causality == "input")
        out = next(v for v in fmu.md.modelVariables if v.causality == "output")
        stepper = fmu.stepper((inp.name,), (out.name,))
        value = (float(inp.start or 0.0),)
        h = 1e-4
        t0 = time.perf_counter()
        for k in range(n):
            stepper.do_step(k * h, h)
        t1 = time.perf_counter()
        for k in range(n, 2 * n):
            stepper(value, k * h, h)
        t2 = time.perf_counter()
    return (t1 - t0) / n, (t2 - t1) / n


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else resources.fmus()
    for path in sorted((folder / "fmi2").glob("*.fmu")):
        a, b = step_cost(path)
        print(f"{path.name:42s} doStep {a * 1e6:6.2f} us   set+doStep+get {b * 1e6:6.2f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
