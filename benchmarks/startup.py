"""Speed figures of a whole ``cosim run`` process, printed one per line as ``name: value unit``.

``main(quick)`` is called by ``cosim benchmark``; ``python -m benchmarks.startup [--quick]``
prints these figures alone. Each process figure is the best of several fresh processes (the
machine may be shared: best of, not mean), after one unmeasured run that fills the caches:

* ``cosim_run_cca_process``: wall time of ``cosim run`` on openBF's ``cca`` (FMU terminals, the
  default), from the start of the process to its exit with every file written (target of issue
  11: <= 0.8 s); ``..._cpu``: its CPU time (user + system, all threads);
* ``cosim_run_cca_process_no_plots``: the same with ``--no-plots``; ``plots_cca`` (wall) and
  ``plots_cca_cpu``: the differences of the two bests, i.e. what ``waveforms.png`` costs
  (matplotlib's import included; on a shared machine the CPU figure is the steadier one);
* ``import_cosim_cli``: the imports of ``cosim.cli`` (``python -X importtime``: the command's own
  start, before any work);
* ``imports_cosim_run_cca``: every import a ``cosim run --no-plots`` of ``cca`` makes (numpy,
  numba, pydantic, fmpy, ...), summed from ``python -X importtime``;
* ``kernels_from_cache``: in a fresh process, loading every compiled kernel from numba's cache
  (``cosim.app.warmup.warm_up`` on a tiny network, after its imports: numba's start-up, the cache
  look-ups, a few steps);
* ``fmu_terminal_start``: reading, extracting and instantiating the RCR FMU once (in-process).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cosim.core import resources
from benchmarks.report import figure

CCA = resources.scenarios() / "openbf" / "boileau2015" / "cca" / "cca.yaml"


def _process(args: list[str]) -> tuple[float, float]:
    """(wall, CPU) [s] of one process ``python args...``; raises if it fails."""
    before = os.times()
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, *args], stdin=subprocess.DEVNULL,
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = os.times()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} exited {proc.returncode}: {proc.stderr[-2000:]}")
    cpu = (after.children_user - before.children_user) + (after.children_system
                                                          - before.children_system)
    return wall, cpu


def best_process(args: list[str], repeats: int) -> tuple[float, float]:
    """Best wall and best CPU time [s] of ``repeats`` fresh processes, after one warm-up."""
    _process(args)
    best_wall = best_cpu = math.inf
    for _ in range(repeats):
        wall, cpu = _process(args)
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    return best_wall, best_cpu


def cca_run_args(out: Path, *extra: str) -> list[str]:
    return ["-m", "cosim.cli", "run", str(CCA), "--out", str(out), "--quiet", *extra]


def import_seconds(args: list[str], module: str | None = None) -> float:
    """Import time [s] from ``python -X importtime args``: of ``module`` (cumulative), or of
    every top-level import summed when ``module`` is None."""
    proc = subprocess.run([sys.executable, "-X", "importtime", *args],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} exited {proc.returncode}: {proc.stderr[-2000:]}")
    total = 0
    for line in proc.stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \| ( *)(\S+)$", line)
        if m is None:
            continue
        cumulative, indent, name = int(m[1]), m[2], m[3]
        if module is not None and name == module and not indent:
            return cumulative * 1e-6
        if module is None and not indent:
            total += cumulative
    if module is not None:
        raise RuntimeError(f"{module} not in the import times of {' '.join(args)}")
    return total * 1e-6


def best_import_seconds(args: list[str], repeats: int, module: str | None = None) -> float:
    return min(import_seconds(args, module) for _ in range(repeats))


def kernels_from_cache(repeats: int) -> float:
    """Best time [s], in fresh processes, of :func:`cosim.app.warmup.warm_up` once its modules are
    imported: numba's start-up, loading every kernel from the cache, a few steps."""
    code = "import cosim.app.warmup as j; print(j.warm_up())"
    best = math.inf
    for _ in range(repeats + 1):
        proc = subprocess.run([sys.executable, "-c", code], stdin=subprocess.DEVNULL,
                              capture_output=True, text=True, check=True)
        best = min(best, float(proc.stdout.split()[-1]))
    return best


def fmu_terminal_start(repeats: int) -> float:
    """Best wall time [s] of reading, extracting, instantiating and freeing the RCR FMU."""
    from cosim.fmi.fmu import FMUComponent
    from cosim.model.components.library import model_fmu
    path = model_fmu("Cosim.Terminals.RCR")
    pars = {"R_p": 2.4875e8, "R_d": 1.8697e9, "C": 1.7529e-10, "P_out": 0.0, "P_C_0": 0.0}
    best = math.inf
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        fmu = FMUComponent(path, "terminal", pars)
        fmu.start(0.0, {"Q_in": 0.0})
        fmu.close()
        best = min(best, time.perf_counter() - t0)
    return best


def main(quick: bool = False) -> int:
    rep = 2 if quick else 5
    with tempfile.TemporaryDirectory(prefix="cosim-bench-startup-") as tmp:
        out = Path(tmp) / "cca"
        wall, cpu = best_process(cca_run_args(out), rep)
        wall_np, cpu_np = best_process(cca_run_args(out, "--no-plots"), rep)
        figure("cosim_run_cca_process", wall, "s")
        figure("cosim_run_cca_process_cpu", cpu, "s")
        figure("cosim_run_cca_process_no_plots", wall_np, "s")
        figure("cosim_run_cca_process_no_plots_cpu", cpu_np, "s")
        figure("plots_cca", wall - wall_np, "s")
        figure("plots_cca_cpu", cpu - cpu_np, "s")
        figure("import_cosim_cli",
               best_import_seconds(['-c', 'import cosim.cli'], rep, 'cosim.cli'), "s")
        figure("imports_cosim_run_cca",
               best_import_seconds(cca_run_args(out, '--no-plots'), rep), "s")
    figure("kernels_from_cache", kernels_from_cache(rep), "s")
    figure("fmu_terminal_start", fmu_terminal_start(rep) * 1e3, "ms", ".1f")
    return 0


if __name__ == "__main__":
    sys.exit(main(quick="--quick" in sys.argv[1:]))
