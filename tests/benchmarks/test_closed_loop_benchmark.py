"""The closed-loop benchmark's open loop (benchmarks/closed_loop.py) has exactly the closed
loop's vessels and cells, RCR terminals at the arterial outlets, and its veins' ends carry the given flows
and pressures at the given step."""

import yaml

from benchmarks import closed_loop as B
from cosim.io import loader


def test_the_open_loop_has_the_closed_loop_s_vessels_and_cells(tmp_path):
    spec = yaml.safe_load((B.LOOP / "closed_loop.yaml").read_text())
    veins = {v["name"]: (1e-5 * (k + 1), 600.0 + k)
             for k, v in enumerate(spec["vessels"]) if v.get("law") == "vein"}
    assert len(veins) == 4
    dt = 1e-3 / 7
    paths = B.open_loop_scenarios(tmp_path, veins, dt)
    assert len(paths) == 3                  # the tree, the portal vein, the venous tree
    parts = [loader.load(p).solver() for p in paths]
    closed = loader.load(B.LOOP / "closed_loop.yaml").solver()
    names = [n for s in parts for n in s.names]
    assert sorted(names) == sorted(closed.names) and len(names) == len(closed.names)
    assert sum(int(s.A.size) for s in parts) == int(closed.A.size)
    assert len(parts[0].components) == 11 and not parts[1].components + parts[2].components
    for s in parts:
        assert all(c.fmu.model_name == "Cosim.Terminals.RCR" for c in s.components)
        for i, name in enumerate(s.names):
            j = closed.names.index(name)
            assert s.network.vessels[i].n_cells == closed.network.vessels[j].n_cells
            assert s.network.vessels[i].dx == closed.network.vessels[j].dx
            assert s.network.vessels[i].law.name == closed.network.vessels[j].law.name
    assert parts[0].fixed_dt is False and all(s.fixed_dt and s.dt == dt for s in parts[1:])
    text = "".join(p.read_text() for p in paths)
    for name, (q, p) in veins.items():
        v = next(v for v in spec["vessels"] if v["name"] == name)
        if v["from"] in spec["nodes"]:
            assert f"{v['from']}: {{type: flow, flow: {q!r} m^3/s}}" in text
        if v["to"] in spec["nodes"]:
            assert f"{v['to']}: {{type: pressure, pressure: {p!r} Pa}}" in text


def test_the_fixed_cost_network_is_one_short_vein_at_the_given_step(tmp_path):
    s = loader.load(B.fixed_cost_scenario(tmp_path, 1e-3 / 7)).solver()
    assert len(s.names) == 1 and int(s.A.size) == 3 and not s.components
    assert s.fixed_dt and s.dt == 1e-3 / 7
    assert s.network.vessels[0].law.name == "vein"
