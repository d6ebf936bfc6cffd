"""Speed figures of the clinical pipeline, one per line as ``name: value unit``.

``python -m benchmarks.clinical`` (also part of ``cosim benchmark`` without ``--quick``):

* ``calibrate_cohort_wall``: the bundled synthetic cohort (33 subjects, Algorithms 1-3, both
  chains, no twin cases) into a fresh folder with one process per core, and the simulations
  per second; target (issue 9) at most 120 s on the 2-core reference machine;
* ``calibrate_cohort_physiological_wall``: ``make run``'s pipeline, the forward-model cohort
  ``data/cohort/physiological_cohort.csv`` with the physiological chain (``docs/clinical.md``),
  target at most 120 s; ``calibrate_paper_era_cohort_physiological_wall``: the same chain on
  the paper-era ``synthetic_cohort.csv``;
* ``simulation_setup``: the per-simulation overhead (network, solver, warm start) against the
  whole wall time of a simulation, measured over the cohort's runs in one process;
* ``dask_speedup_2_vs_1_workers``: throughput of two local Dask worker processes against
  one, on 8 subjects after warming every worker (target >= 1.7; needs two idle cores).
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from cosim.core import resources
from benchmarks.report import figure
from cosim.clinical import cohort as coh
from cosim.clinical.config import Config
from cosim.clinical.runner import run_cohort

BUNDLED = resources.data() / "cohort" / "synthetic_cohort.csv"
FORWARD_MODEL = resources.data() / "cohort" / "physiological_cohort.csv"


def _subset(c, n):
    return coh.Cohort(c.source, c.subjects[:n], {}, c.synthetic)


def cohort_wall(workers: int | None = None) -> tuple[float, int]:
    c = coh.load(BUNDLED)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = run_cohort(c, Path(tmp) / "out", Config(), workers=workers)
        wall = time.perf_counter() - t0
    sims = sum(r.get("simulations", 0) for r in run.records.values())
    return wall, sims


def physiological_cohort_wall(workers: int | None = None,
                              path: Path = FORWARD_MODEL) -> tuple[float, int]:
    """``make run``'s pipeline: the forward-model cohort, physiological chain (the default),
    fresh folder, one process per core; target (issue) at most 120 s on the 2-core machine.
    With ``path=BUNDLED``: the paper-era cohort."""
    c = coh.load(path)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = run_cohort(c, Path(tmp) / "out", Config(), workers=workers, chain="physiological")
        wall = time.perf_counter() - t0
    return wall, sum(r.get("simulations", 0) for r in run.records.values())


def setup_overhead(n_subjects: int = 2) -> tuple[float, float, int]:
    """Mean set-up time and mean wall time per simulation [s] in this process."""
    from cosim.clinical import simulate
    from cosim.clinical.subject_run import calibrate_subject
    c = coh.load(BUNDLED)
    calibrate_subject(c.subjects[0], Config(), chains=("identifiable",))   # compile / load
    before = dict(simulate.COUNTER)
    for s in c.subjects[1:1 + n_subjects]:
        calibrate_subject(s, Config())
    n = simulate.COUNTER["runs"] - before["runs"]
    return ((simulate.COUNTER["setup_s"] - before["setup_s"]) / n,
            (simulate.COUNTER["wall_s"] - before["wall_s"]) / n, n)


def _warm() -> None:
    """Load the compiled kernels and the liver FMU in a worker."""
    from cosim.clinical import algorithms as alg
    from cosim.clinical.liver import liver_instance
    s = coh.load(BUNDLED).subjects[0]
    alg.simulate_arm(s, "h", "g", 1e8, alg.initial_total_resistance(s, "g", Config()), Config())
    liver_instance()


def dask_throughput(n_workers: int, n_subjects: int = 8) -> float:
    from distributed import Client, LocalCluster
    c = _subset(coh.load(BUNDLED), n_subjects)
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, tempfile.TemporaryDirectory() as tmp:
        with Client(cluster) as client:       # warm every worker first
            client.run(_warm)
        t0 = time.perf_counter()
        run_cohort(c, Path(tmp) / "out", Config(), scheduler=cluster.scheduler_address)
        return n_subjects / (time.perf_counter() - t0)


def main() -> int:
    setup, wall, n = setup_overhead()
    figure("simulation_setup", 1e3 * setup, "ms", ".2f")
    figure("simulation_wall_mean", 1e3 * wall, "ms", ".1f")
    figure("simulation_setup_share", 100 * setup / wall, "%", ".1f", scaled=False)
    w, sims = physiological_cohort_wall()
    figure("calibrate_cohort_physiological_wall", w, "s", ".1f", note=f"({sims} simulations)")
    w, sims = physiological_cohort_wall(path=BUNDLED)
    figure("calibrate_paper_era_cohort_physiological_wall", w, "s", ".1f",
           note=f"({sims} simulations)")
    w, sims = cohort_wall()
    figure("calibrate_cohort_wall", w, "s", ".1f")
    figure("calibrate_cohort_simulations_per_second", sims / w, "1/s", ".1f", scaled=False)
    figure("calibrate_cohort_workers", os.cpu_count(), "processes", "d", scaled=False)
    one, two = dask_throughput(1), dask_throughput(2)
    figure("dask_throughput_1_worker", 60 * one, "subjects/min", ".1f", scaled=False)
    figure("dask_throughput_2_workers", 60 * two, "subjects/min", ".1f", scaled=False)
    figure("dask_speedup_2_vs_1_workers", two / one, "x", ".2f", scaled=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
