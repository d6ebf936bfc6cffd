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
* ``kernels_cosim_run_cca``: the kernels a ``cosim run --no-plots`` of ``cca`` loads, as that
  process loads them: the wall time of every kernel's first call (numba's dispatcher loading it
  from the cache), summed; ``..._count``: how many kernels;
* ``plot_cca`` (in-process, matplotlib already imported): drawing and writing ``waveforms.png``
  of a ``cca`` run, best of several; ``matplotlib_import``: importing what the plot uses, in a
  fresh process that has numpy already (``python -X importtime``);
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


def import_seconds(args: list[str], module: str | None = None, exclude: tuple = ()) -> float:
    """Import time [s] from ``python -X importtime args``: of ``module`` (cumulative), or of
    every top-level import but those named in ``exclude`` summed when ``module`` is None."""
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
        if module is None and not indent and name not in exclude:
            total += cumulative
    if module is not None:
        raise RuntimeError(f"{module} not in the import times of {' '.join(args)}")
    return total * 1e-6


def best_import_seconds(args: list[str], repeats: int, module: str | None = None,
                        exclude: tuple = ()) -> float:
    return min(import_seconds(args, module, exclude) for _ in range(repeats))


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


_KERNEL_TIMER = """
import sys, time
import numba.core.dispatcher as d
loads = []
first_call = d.Dispatcher._compile_for_args
def timed(self, *args, **kws):
    t0 = time.perf_counter()
    try:
        return first_call(self, *args, **kws)
    finally:
        loads.append(time.perf_counter() - t0)
d.Dispatcher._compile_for_args = timed
import cosim.cli
code = cosim.cli.main(sys.argv[1:])
print(len(loads), sum(loads))
sys.exit(code)
"""


def kernels_of_run(args: list[str], repeats: int) -> tuple[int, float]:
    """(kernels, best wall time [s] of their loads) of the run ``cosim args...`` in fresh
    processes: every first call of a kernel, which numba's dispatcher loads from the cache (or
    compiles: run once before, so that the cache holds them)."""
    best, count = math.inf, 0
    for _ in range(repeats + 1):
        proc = subprocess.run([sys.executable, "-c", _KERNEL_TIMER, *args],
                              stdin=subprocess.DEVNULL, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"cosim {' '.join(args)} exited {proc.returncode}: "
                               f"{proc.stderr[-2000:]}")
        n, took = proc.stdout.split()[-2:]
        count, best = int(n), min(best, float(took))
    return count, best


def plot_seconds(repeats: int) -> float:
    """Best wall time [s] of drawing and writing ``waveforms.png`` of a ``cca`` run (FMU
    terminal), in this process, matplotlib imported by a first, unmeasured plot."""
    from cosim.io import loader
    from cosim.io.results import plot_waveforms
    from cosim.solve.run_loop import run
    scen = loader.load(CCA)
    result = run(scen.solver(), probes=scen.probes(), stop=scen.stop,
                 sample_interval=scen.sample_interval, period=scen.period)
    best = math.inf
    with tempfile.TemporaryDirectory(prefix="cosim-bench-plot-") as tmp:
        for k in range(repeats + 1):
            t0 = time.perf_counter()
            plot_waveforms(result, Path(tmp) / "waveforms.png")
            if k:
                best = min(best, time.perf_counter() - t0)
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
        n, took = kernels_of_run(cca_run_args(out, '--no-plots')[2:], rep)
        figure("kernels_cosim_run_cca", took, "s")
        figure("kernels_cosim_run_cca_count", n, "kernels", "d", scaled=False)
        figure("matplotlib_import", best_import_seconds(     # numpy: a run has it already
            ["-c", "import numpy, matplotlib.figure, matplotlib.backends.backend_agg"], rep,
            exclude=("numpy",)), "s")
    figure("plot_cca", plot_seconds(rep), "s")
    figure("kernels_from_cache", kernels_from_cache(rep), "s")
    figure("fmu_terminal_start", fmu_terminal_start(rep) * 1e3, "ms", ".1f")
    return 0


if __name__ == "__main__":
    sys.exit(main(quick="--quick" in sys.argv[1:]))
