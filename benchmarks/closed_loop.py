"""Speed figures of the closed-loop circulation (``scenarios/closed_loop/closed_loop.yaml``;
part of ``cosim benchmark``).

* ``closed_loop_cycle_vs_open_loop``: one cardiac cycle of the closed loop (heart, 21 arteries,
  4 veins, the systemic, splanchnic and liver FMUs: six pressure ports and eleven flow ports
  joined to vessel ends) over one cycle of the **same arteries** in an open loop: the arterial
  tree (the same stiffness, cells and cell sizes) fed by ADAN56's aortic inflow with an RCR
  FMU at every outlet (``write_open_loop.py``'s terminals). The loop's four veins cannot stand
  alone in an open network (they are not connected to the tree but through the components),
  so the open loop lacks their cells (``..._cells`` gives both counts): the ratio is what the
  heart, the beds, the liver and the veins cost over RCR terminals (target <= 1.5). Each is
  the best of a few cycles after a first; ``closed_loop_steps_per_cycle`` gives both step
  counts (the same time step: the difference is the cost per step);
* ``closed_loop_to_periodic_state``: ``cosim run`` of the closed loop from its start
  (``PERIODIC_START``) to its periodic state (the scenario's own rule), wall time of the run;
  ``closed_loop_cycles``: the cycles it took (target: under a minute).
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

from cosim.core import resources
from benchmarks.report import figure

LOOP = resources.scenarios() / "closed_loop"


def open_loop_scenario(folder: Path) -> Path:
    """The closed loop's arteries in an open loop (module docstring), written into ``folder``."""
    sys.path.insert(0, str(LOOP))
    try:
        import write_closed_loop as cl
        import write_open_loop as ol
    finally:
        sys.path.remove(str(LOOP))
    tree = json.loads((LOOP / "tree.json").read_text())
    lines = ["name: the closed loop's arteries, open loop (benchmark)",
             "blood: {rho: 1060 kg/m^3, mu: 4e-3 Pa*s, profile_order: 2}", "vessels:"]
    lines += [ol.vessel_line(v, cl.STIFFNESS) for v in tree["vessels"]]
    lines.append("nodes:")
    inlet = (LOOP / "data" / "adan56_inlet.dat").resolve()
    lines.append(f"  n1: {{type: flow, flow: {{table: {inlet}, unit: m^3/s}}}}")
    for v in tree["vessels"]:
        t = v["terminal"]
        if t:
            lines.append("  n%d: {type: rcr, R_p: %.4g Pa*s/m^3, R_d: %.4g Pa*s/m^3, "
                         "C: %.4g m^3/Pa, P_out: %g mmHg, P_C0: 90 mmHg}"
                         % (v["to"], t["R_p"], t["R_total"] - t["R_p"], t["C"], ol.P_VENOUS))
    lines += ["numerics: {order: 2, limiter: mc}", "run:", "  period: 0.8 s",
              "  periodic: {tolerance: 1e-3, max_cycles: 30}", "  sample_interval: 1 ms", ""]
    path = folder / "closed_loop_arteries_open_loop.yaml"
    path.write_text("\n".join(lines))
    return path


def cycle_seconds(path: Path, repeats: int) -> tuple[float, int, int]:
    """Best wall time [s] of one cycle of a scenario over ``repeats`` runs (after a first),
    its number of cells and its vessel steps per cycle."""
    from cosim.io import loader
    from cosim.solve.observers import StopAfterCycles
    from cosim.solve.run_loop import run
    scen = loader.load(path)
    best, cells, steps = math.inf, 0, 0
    for _ in range(repeats + 1):
        s = scen.solver()
        res = run(s, probes=scen.probes(), stop=StopAfterCycles(scen.period, 1),
                  sample_interval=scen.sample_interval, period=scen.period)
        best, cells = min(best, res.wall_time), int(s.A.size)
        steps = int(res.summary()["counters"]["steps"])
    return best, cells, steps


def to_periodic_state(path: Path) -> tuple[float, int]:
    """Wall time [s] and cycles of a run of ``path`` to its periodic state."""
    from cosim.io import loader
    from cosim.solve.run_loop import run
    scen = loader.load(path)
    res = run(scen.solver(), probes=scen.probes(), stop=scen.stop,
              sample_interval=scen.sample_interval, period=scen.period)
    return res.wall_time, int(round(res.summary()["cycles_run"]))


def main(quick: bool = False) -> None:
    repeats = 1 if quick else 3
    closed, n_closed, steps_closed = cycle_seconds(LOOP / "closed_loop.yaml", repeats)
    with tempfile.TemporaryDirectory() as tmp:
        opened, n_open, steps_open = cycle_seconds(open_loop_scenario(Path(tmp)), repeats)
    figure("closed_loop_cycle", closed, "s")
    figure("closed_loop_arteries_open_loop_cycle", opened, "s")
    figure("closed_loop_cycle_vs_open_loop", closed / opened, "ratio", ".2f", scaled=False)
    print(f"closed_loop_cells: {n_closed} cells (open loop {n_open})")
    print(f"closed_loop_steps_per_cycle: {steps_closed} steps (open loop {steps_open})")
    wall, cycles = to_periodic_state(LOOP / "closed_loop.yaml")
    figure("closed_loop_to_periodic_state", wall, "s", ".1f")
    print(f"closed_loop_cycles: {cycles} cycles")


if __name__ == "__main__":
    main()
