"""Speed figures of the closed-loop circulation (``scenarios/closed_loop/closed_loop.yaml``;
part of ``cosim benchmark``).

* ``closed_loop_cycle_vs_open_loop``: one cardiac cycle of the closed loop (heart, 21 arteries,
  4 veins, the systemic, splanchnic and liver FMUs: six pressure ports and eleven flow ports
  joined to vessel ends) over one cycle of the **same vessels** (the closed loop's 25 vessel
  lines, copied: the same laws, stiffness, cells and cell sizes, the veins' junction) in an
  open loop (:func:`open_loop_scenarios`): the arterial tree fed by ADAN56's aortic inflow
  with an RCR at every arterial outlet (``write_open_loop.py``'s terminals, run as cosim's RCR
  FMU: the default ``terminals: fmu``), and each vein standing alone, its inlet fed by a constant flow equal to its mean
  inflow over the closed loop's measured cycle and its outlet at a constant pressure equal to
  its mean outlet pressure over that cycle (``type: flow`` and ``type: pressure`` nodes).
  Without the components the veins are not connected to the tree, and cosim runs one
  connected network per scenario: the open loop is three runs (the tree at its CFL step, which
  is the closed loop's; the portal vein; the hepatic vein with the vena cava, both at the
  closed loop's step) and its figure the sum of their cycles less two runs' fixed cost (the
  cost of a run that is not its vessels': one cycle of a one-vessel, three-cell network at
  the closed loop's step, :func:`fixed_cost_scenario`, printed as
  ``closed_loop_open_loop_run_fixed_cost``; the sum before that correction is printed too).
  The ratio is what the heart, the beds and the liver cost over RCR terminals and
  native vein ends on the same cells (target <= 1.5). Each is the best of a few cycles after a first;
  ``closed_loop_cells`` and ``closed_loop_steps_per_cycle`` give the counts (the same cells;
  the steps: the same time step, so the difference is the cost per step);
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

import numpy as np
import yaml

from cosim.core import resources
from benchmarks.report import figure

LOOP = resources.scenarios() / "closed_loop"


def vein_ends(result) -> dict[str, tuple[float, float]]:
    """{vein: (mean inflow at x = 0 [m^3/s], mean pressure at x = L [Pa])} over the last
    cycle of a closed-loop run's result (its standard probes ``<vein>@x0``, ``<vein>@x4``)."""
    spec = yaml.safe_load((LOOP / "closed_loop.yaml").read_text())
    cyc = result.last_cycle()
    out = {}
    for v in spec["vessels"]:
        if v.get("law") == "vein":
            q = result.probe(f"{v['name']}@x0")["Q"][cyc]
            p = result.probe(f"{v['name']}@x4")["P"][cyc]
            out[v["name"]] = (float(np.mean(q)), float(np.mean(p)))
    return out


def _parts(vessels: list[dict]) -> list[list[dict]]:
    """The vessels grouped into connected networks (vessels that share a node), in order."""
    parts: list[list[dict]] = []
    for v in vessels:
        mine = [p for p in parts if any({v["from"], v["to"]} & {w["from"], w["to"]} for w in p)]
        for p in mine:
            parts.remove(p)
        parts.append([w for p in mine for w in p] + [v])
    return sorted(parts, key=lambda p: vessels.index(p[0]))


def open_loop_scenarios(folder: Path, veins: dict[str, tuple[float, float]],
                        dt: float) -> list[Path]:
    """The closed loop's vessels in an open loop (module docstring),
    written into ``folder``: one scenario per connected part (cosim runs one connected
    network per scenario; the arterial tree, the portal vein, the hepatic vein and vena cava).
    ``veins``: each vein's (inflow [m^3/s], outlet pressure [Pa]) (:func:`vein_ends`); ``dt``:
    the closed loop's step [s], kept fixed in the veins' parts (the tree's own CFL step is the
    closed loop's: its stiffest vessels are arteries). Every component node of the closed loop
    becomes an end of the open network: the heart's aortic outflow ADAN56's inflow, an arterial
    outlet its RCR from ``tree.json``, a vein's inlet its constant flow, a vein's outlet its
    constant pressure."""
    sys.path.insert(0, str(LOOP))
    try:
        import write_open_loop as ol
    finally:
        sys.path.remove(str(LOOP))
    spec = yaml.safe_load((LOOP / "closed_loop.yaml").read_text())
    tree = json.loads((LOOP / "tree.json").read_text())
    rcr = {f"n{v['to']}": v["terminal"] for v in tree["vessels"] if v["terminal"]}
    inlet = (LOOP / "data" / "adan56_inlet.dat").resolve()
    paths = []
    for k, part in enumerate(_parts(spec["vessels"])):
        lines = [f"name: the closed loop's vessels, open loop, part {k} (benchmark)",
                 "blood: " + json.dumps(spec["blood"]), "vessels:"]
        lines += ["  - " + json.dumps(v) for v in part]
        lines.append("nodes:")
        veined = any(v.get("law") == "vein" for v in part)
        for node in spec["nodes"]:
            starts = [v for v in part if v["from"] == node]
            ends = [v for v in part if v["to"] == node]
            if not starts + ends:
                continue
            (v,) = starts + ends                    # a component node is one vessel's end
            if v.get("law") == "vein":
                q, p = veins[v["name"]]
                lines.append(f"  {node}: {{type: flow, flow: {q!r} m^3/s}}" if starts else
                             f"  {node}: {{type: pressure, pressure: {p!r} Pa}}")
            elif starts:
                lines.append(f"  {node}: {{type: flow, flow: {{table: {inlet}, unit: m^3/s}}}}")
            else:
                t = rcr[node]
                lines.append("  %s: {type: rcr, R_p: %.4g Pa*s/m^3, R_d: %.4g Pa*s/m^3, "
                             "C: %.4g m^3/Pa, P_out: %g mmHg, P_C0: 90 mmHg}"
                             % (node, t["R_p"], t["R_total"] - t["R_p"], t["C"], ol.P_VENOUS))
        numerics = dict(spec["numerics"], **({"dt": f"{dt!r} s"} if veined else {}))
        lines += ["numerics: " + json.dumps(numerics), "run:", "  period: 0.8 s",
                  "  periodic: {tolerance: 1e-3, max_cycles: 30}", "  sample_interval: 1 ms",
                  ""]
        path = folder / f"closed_loop_vessels_open_loop_{k}.yaml"
        path.write_text("\n".join(lines))
        paths.append(path)
    return paths


def fixed_cost_scenario(folder: Path, dt: float) -> Path:
    """A network that is almost only a run's fixed cost: one vein of three cells (the portal
    vein's law and size, a constant inflow, a constant outlet pressure) stepped at ``dt`` [s]
    with the closed loop's sampling, written into ``folder``."""
    spec = yaml.safe_load((LOOP / "closed_loop.yaml").read_text())
    v = next(v for v in spec["vessels"] if v.get("law") == "vein")
    one = dict(v, **{"from": "a", "to": "b", "length": "0.015 m", "dx": "0.005 m"})
    lines = ["name: a run's fixed cost (benchmark)", "blood: " + json.dumps(spec["blood"]),
             "vessels:", "  - " + json.dumps(one), "nodes:",
             "  a: {type: flow, flow: 1e-5 m^3/s}", "  b: {type: pressure, pressure: 1000 Pa}",
             "numerics: " + json.dumps(dict(spec["numerics"], dt=f"{dt!r} s")), "run:",
             "  period: 0.8 s", "  periodic: {tolerance: 1e-3, max_cycles: 30}",
             "  sample_interval: 1 ms", ""]
    path = folder / "run_fixed_cost.yaml"
    path.write_text("\n".join(lines))
    return path


def cycle_seconds(path: Path, repeats: int) -> tuple[float, int, int, object]:
    """Best wall time [s] of one cycle of a scenario over ``repeats`` runs (after a first),
    its number of cells, its vessel steps per cycle and the last run's result."""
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
    return best, cells, steps, res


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
    closed, n_closed, steps_closed, res = cycle_seconds(LOOP / "closed_loop.yaml", repeats)
    opened, n_open, steps_open, walls = 0.0, 0, [], []
    with tempfile.TemporaryDirectory() as tmp:
        for path in open_loop_scenarios(Path(tmp), vein_ends(res), res.solver.dt):
            wall, n, steps, _ = cycle_seconds(path, repeats)
            opened, n_open, steps_open = opened + wall, n_open + n, steps_open + [steps]
            walls.append(f"{wall:.3g} s")
        fixed = cycle_seconds(fixed_cost_scenario(Path(tmp), res.solver.dt), repeats)[0]
    raw, opened = opened, opened - (len(walls) - 1) * fixed
    if n_open != n_closed:
        raise RuntimeError(f"the open loop has {n_open} cells, the closed loop {n_closed}")
    figure("closed_loop_cycle", closed, "s")
    figure("closed_loop_vessels_open_loop_cycle", opened, "s")
    figure("closed_loop_cycle_vs_open_loop", closed / opened, "ratio", ".2f", scaled=False)
    print(f"closed_loop_vessels_open_loop_parts: {', '.join(walls)} (tree, portal vein, "
          f"hepatic vein and vena cava; sum {raw:.3g} s)")
    print(f"closed_loop_open_loop_run_fixed_cost: {fixed:.3g} s a cycle")
    print(f"closed_loop_cells: {n_closed} cells (open loop {n_open})")
    print(f"closed_loop_steps_per_cycle: {steps_closed} steps (open loop, each part: "
          f"{', '.join(map(str, steps_open))})")
    wall, cycles = to_periodic_state(LOOP / "closed_loop.yaml")
    figure("closed_loop_to_periodic_state", wall, "s", ".1f")
    print(f"closed_loop_cycles: {cycles} cycles")


if __name__ == "__main__":
    main()
