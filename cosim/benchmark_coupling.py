"""Speed figures of the co-simulation master (part of ``cosim benchmark``).

* ``fmu_rcr_c_driver``: the RCR FMU's own cost per communication step (set the input, step,
  get the output) in a C program without cosim (``benchmarks/fmu_step_driver.c``, compiled
  with gcc on first use);
* ``fmu_rcr_coupling_per_step``: what an FMU terminal adds to a vessel step inside cosim's
  compiled loop -- the step time of a 150-cell artery with the RCR FMU minus the same with the
  native RCR (the set, step and get calls, the trial step with rollback of the interface solve,
  the feedthrough); target <= 1.5x the C driver's figure;
* ``openbf_ibif_fmu_terminals`` / ``..._native_terminals``: openBF's aortic bifurcation to its
  periodic state with the RCR outlets as FMUs and native (target ratio <= 1.2);
* ``hepatic_liver_cycle``: one cardiac cycle of the hepatic network with the liver FMU
  (``scenarios/paper_abdominal_aorta_liver.yaml``; target <= 0.1 s);
* ``fmi_<call>_rcr``: each FMI call of the RCR FMU from compiled code (set, get, doStep, get and
  set FMU state, directional derivative), the parts of the coupling's cost.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description

REPO = Path(__file__).resolve().parent.parent
DRIVER = REPO / "benchmarks" / "fmu_step_driver.c"


def _driver_binary() -> Path | None:
    from cosim._jit import numba
    cache = Path(numba.config.CACHE_DIR).parent.parent / "drivers"
    exe = cache / "fmu_step_driver"
    if not exe.exists() or exe.stat().st_mtime < DRIVER.stat().st_mtime:
        cache.mkdir(parents=True, exist_ok=True)
        if shutil.which("gcc") is None:
            return None
        subprocess.run(["gcc", "-O2", "-o", str(exe), str(DRIVER), "-ldl"], check=True)
    return exe


def c_driver_ns(fmu: Path, inp: str, out: str, n: int = 200_000, h: float = 1e-4) -> float:
    """ns per set+doStep+get cycle of an FMI 2.0 FMU in the C driver (best of 5)."""
    exe = _driver_binary()
    if exe is None:
        return math.nan
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    tmp = Path(tempfile.mkdtemp(prefix="cosim-bench-"))
    try:
        d = Path(extract(str(fmu), unzipdir=str(tmp)))
        ident = md.coSimulation.modelIdentifier
        so = d / "binaries" / "linux64" / f"{ident}.so"
        res = subprocess.run([str(exe), str(so), md.guid, (d / "resources").as_uri(),
                              str(vr[inp]), str(vr[out]), str(n), str(h)],
                             check=True, capture_output=True, text=True)
        return float(res.stdout.strip())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def coupling_ns_per_step(steps: int = 20_000, repeats: int = 5) -> tuple[float, float]:
    """(ns per step added by an RCR FMU terminal, ns per step of the native run) on a
    150-cell artery, order 2, dt = 5e-5 s."""
    from cosim.benchmark import _solver, seconds_per_step
    from cosim.components import Component, FMUComponent, Port
    from cosim.components.library import model_fmu
    best = {}
    for kind in ("native", "fmu"):
        s = _solver(150, 2, dt=5e-5)
        if kind == "fmu":
            from cosim.solver import VesselSolver
            r = s.conditions[1]
            port = Port(Component(FMUComponent(model_fmu("Cosim.Terminals.RCR"), "rcr",
                                               {"R_p": r.R_p, "R_d": r.R_d, "C": r.C})),
                        flow="Q_in", pressure="P_in")
            s = VesselSolver(s.vessel, s.blood, s.left, port, order=2, dt=5e-5)
        s.advance(200)
        best[kind] = seconds_per_step(s, steps, repeats) * 1e9
    return best["fmu"] - best["native"], best["native"]


def periodic_wall(path: Path, terminals: str) -> float:
    from cosim import scenario
    from cosim.run import run
    scen = scenario.load(path)
    s = scen.solver(terminals=terminals)
    s.advance(2)
    scen = scenario.load(path)
    s = scen.solver(terminals=terminals)
    res = run(s, probes=scen.probes(), stop=scen.stop, sample_interval=scen.sample_interval,
              period=scen.period)
    return res.wall_time


def liver_cycle_seconds(repeats: int = 3) -> float:
    from cosim import scenario
    from cosim.observers import StopAfterCycles
    from cosim.run import run
    path = REPO / "scenarios" / "paper_abdominal_aorta_liver.yaml"
    best = math.inf
    scen = scenario.load(path)
    for _ in range(repeats + 1):
        s = scen.solver()
        res = run(s, probes=scen.probes(), stop=StopAfterCycles(scen.period, 1),
                  sample_interval=scen.sample_interval, period=scen.period)
        best = min(best, res.wall_time)
    return best


def _fmi_loop_source():
    from cosim._jit import njit
    from cosim.numerics import fmi_calls as F

    @njit(cache=False)
    def loop(which, ver, fn, inst, vin, vout, n, sc, cell, h):
        t = 0.0
        for _ in range(n):
            if which == 0:
                F.fmi_set(ver, fn, inst, vin, 1e-6, sc)
            elif which == 1:
                F.fmi_get(ver, fn, inst, vout, sc)
            elif which == 2:
                F.fmi_step(ver, fn, inst, t, h, sc)
                t += h
            elif which == 3:
                F.fmi_get_state(ver, fn, inst, cell)
            elif which == 4:
                F.fmi_set_state(ver, fn, inst, cell[0])
            else:
                F.fmi_derivative(ver, fn, inst, vout, vin, sc)
        return t
    return loop


def fmi_call_ns(n: int = 100_000) -> dict[str, float]:
    """ns per FMI call of the RCR FMU, called from compiled code."""
    import numpy as np
    from cosim.components import FMUComponent
    from cosim.components.library import model_fmu
    loop = _fmi_loop_source()
    out = {}
    for which, name in enumerate(("set", "get", "doStep", "get_state", "set_state",
                                  "directional_derivative")):
        c = FMUComponent(model_fmu("Cosim.Terminals.RCR"), "bench", {"R_p": 1e7})
        c.start(0.0, {"Q_in": 0.0})
        ver, fn, inst = c.addresses()
        vin, vout = c.variables["Q_in"].vr, c.variables["P_in"].vr
        sc, cell = np.zeros(8), np.zeros(1, dtype=np.int64)
        loop(3, ver, fn, inst, vin, vout, 1, sc, cell, 1e-4)        # a state to restore
        loop(which, ver, fn, inst, vin, vout, 10, sc, cell, 1e-4)   # compile, warm up
        t0 = time.perf_counter()
        loop(which, ver, fn, inst, vin, vout, n, sc, cell, 1e-4)
        out[name] = (time.perf_counter() - t0) / n * 1e9
        c.close()
    return out


def main(quick: bool = False):
    from cosim.components.library import model_fmu
    rep = 2 if quick else 5
    c_ns = c_driver_ns(model_fmu("Cosim.Terminals.RCR"), "Q_in", "P_in",
                       n=50_000 if quick else 200_000)
    added, native = coupling_ns_per_step(5000 if quick else 20_000, rep)
    print(f"fmu_rcr_c_driver_set_step_get: {c_ns / 1000:.3f} us")
    print(f"fmu_rcr_coupling_per_step: {added / 1000:.3f} us")
    print(f"fmu_rcr_coupling_vs_c_driver: {added / c_ns:.2f} x")
    print(f"vessel_150_cells_order2_step: {native / 1000:.3f} us")
    ibif = REPO / "scenarios" / "openbf" / "boileau2015" / "ibif" / "ibif.yaml"
    w_fmu, w_nat = periodic_wall(ibif, "fmu"), periodic_wall(ibif, "native")
    print(f"openbf_ibif_fmu_terminals_to_periodic_state: {w_fmu:.3f} s")
    print(f"openbf_ibif_native_terminals_to_periodic_state: {w_nat:.3f} s")
    print(f"openbf_ibif_fmu_vs_native: {w_fmu / w_nat:.2f} x")
    print(f"hepatic_network_liver_fmu_one_cycle: {liver_cycle_seconds(rep):.3f} s")
    for name, ns in fmi_call_ns(20_000 if quick else 100_000).items():
        print(f"fmi_{name}_rcr: {ns:.0f} ns")
