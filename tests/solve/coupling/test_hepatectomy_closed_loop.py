"""Partial hepatectomy in the closed loop (scenarios/hepatectomy/closed_loop_resected_*.yaml):
the gut still delivers the portal flow, so the portal pressure and the flow per gram of
remnant rise, as measured (data/hepatectomy/measurements.csv; the directions and magnitudes of
the liver issue). The remnant's sinusoids are recruited as its distending pressure rises
above the intact one, up to a ceiling (Cosim.Organs.LiverPortalFlow's one-sided law, the
loop's default), so at 75-80 % the portal pressure rises by +30 to +50 % (measured in pigs:
+20 to +40 %), and past the ceiling it climbs: it doubles at 90 % (measured +104 +/- 58 %).
The baroreflex of Cosim.Organs.Heart, with its splanchnic half on Cosim.Organs.Splanchnic,
holds the aortic pressure.

One ``cosim compare`` of the intact loop and the 80 % and 90 % resections, each to its periodic
state (the resections start near it: scenarios/closed_loop/write_closed_loop.py); the 30-75 %
resections are the same files with other masses (their figures: docs/hepatectomy.md)."""

import csv
from pathlib import Path

import pytest

from cosim.cli import main

REPO = Path(__file__).resolve().parents[3]
INTACT = REPO / "scenarios" / "closed_loop" / "closed_loop.yaml"
RESECTED = {p: REPO / "scenarios" / "hepatectomy" / f"closed_loop_resected_{p}.yaml"
            for p in (80, 90)}
SHOW = ["liver.P_pv", "liver.Q_pv", "liver.q_pv", "liver.Q_a", "heart.Q_ao", "liver.c_1",
        "heart.P_baro"]
MMHG = 133.322387415


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    out = tmp_path_factory.mktemp("hepatectomy")
    assert main(["compare", str(INTACT), *map(str, RESECTED.values()), "--show", *SHOW,
                 "--out", str(out), "--quiet"]) == 0
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    means = {(r["scenario"], r["quantity"]): float(r["mean"]) for r in rows}
    stops = {r["scenario"]: r["stop"] for r in rows}
    return means, stops, (out / "comparison.md").read_text()


def _generator():
    """scenarios/closed_loop/write_closed_loop.py, imported from its folder."""
    import sys
    sys.path.insert(0, str(REPO / "scenarios" / "closed_loop"))
    try:
        import write_closed_loop
    finally:
        sys.path.pop(0)
    return write_closed_loop


def _start_and_blood(w, components, liver):
    """A resection file's component start values, the blood [m3] they put into the
    components, and the intact start's blood with the same liver."""
    start = {c: {k: float(components[c]["parameters"][k]) for k in values}
             for c, values in w.PERIODIC_START.items()}
    return (start, sum(w._component_volumes(liver, start).values()),
            sum(w._component_volumes(liver, w.PERIODIC_START).values()))


def _mean(means, percent, quantity):
    name = INTACT.stem if percent == 0 else RESECTED[percent].stem
    return means[(name, quantity)]


@pytest.mark.slow
def test_every_run_reached_its_periodic_state(compared):
    """The intact loop and the 80 % and 90 % resections reach the tolerance (1e-3 of each
    point's pulse pressure from cycle to cycle) within their 60 cycles (docs/hepatectomy.md:
    24, 14 and 23 cycles)."""
    _, stops, _ = compared
    assert len(stops) == 3
    for scenario, stop in stops.items():
        assert stop.startswith("periodic state after"), (scenario, stop)


@pytest.mark.slow
def test_80_percent_resection_raises_portal_pressure_and_flow_per_gram(compared):
    """80 %: portal pressure +30 ... +50 % (Hammond et al. 2019, pigs: +40 %), flow per gram
    >= 2.5 x, total portal flow within -30 %/+5 %, hepatic-artery flow falling; the remnant's
    portal conductance per gram more than doubled by recruitment (intact: 1)."""
    means, _, _ = compared
    before = {q: _mean(means, 0, q) for q in SHOW}
    after = {q: _mean(means, 80, q) for q in SHOW}
    assert 1.30 * before["liver.P_pv"] <= after["liver.P_pv"] <= 1.50 * before["liver.P_pv"]
    assert after["liver.q_pv"] >= 2.5 * before["liver.q_pv"]            # per gram x>=2.5
    assert 0.70 * before["liver.Q_pv"] <= after["liver.Q_pv"] <= 1.05 * before["liver.Q_pv"]
    assert after["liver.Q_a"] < before["liver.Q_a"]                     # HA flow falls
    # the remnant is 20 % of the mass: the per-gram flow is the total over the remnant
    assert after["liver.q_pv"] == pytest.approx(after["liver.Q_pv"] / (0.2 * 1.5), rel=1e-6)
    assert 0.9 < before["liver.c_1"] < 1.1 and 2.0 < after["liver.c_1"] < 3.0
    # the baroreflex holds the (filtered) aortic pressure within 5 % (without it: -18 %)
    assert after["heart.P_baro"] > 0.95 * before["heart.P_baro"]


@pytest.mark.slow
def test_90_percent_resection_doubles_portal_pressure_and_compare_flags_only_above_20(compared):
    """Measured at 90 % in pigs: +104 +/- 58 % (Bucur et al. 2017). The recruited remnant is
    near its ceiling: the portal pressure doubles, to about 15-17 mmHg from a human 7.7 (a
    pig's 9.3 mmHg doubled is about 19); cosim compare flags a mean above the
    20 mmHg of post-hepatectomy liver failure, and only that (the rigid liver, a named mode,
    passes it: docs/hepatectomy.md)."""
    means, _, table = compared
    p_0, p_80, p_90 = (_mean(means, p, "liver.P_pv") for p in (0, 80, 90))
    assert p_90 >= 1.9 * p_0
    assert p_90 - p_80 > p_80 - p_0     # the last 10 % raise it more than the first 80 %
    assert 14 * MMHG < p_90 < 22 * MMHG
    assert _mean(means, 90, "liver.c_1") > 2.5     # near the ceiling c_max = 3
    flags = [ln for ln in table.splitlines() if ln.startswith("* ")]
    if p_90 > 20 * MMHG:
        assert len(flags) == 1, table
        assert flags[0].startswith(f"* {RESECTED[90].stem}: liver.P_pv = ")
        assert "above 20 mmHg" in flags[0] and "Allard" in flags[0]
    else:
        assert flags == [], table


def test_the_measured_changes_drawn_are_derived_from_the_measurements(tmp_path):
    """data/hepatectomy/relative_changes.csv (the points of docs/hepatectomy.md's figure) is
    what relative_changes.py derives from measurements.csv, nothing typed in."""
    import importlib.util
    path = REPO / "data" / "hepatectomy" / "relative_changes.py"
    spec = importlib.util.spec_from_file_location("relative_changes", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.write(tmp_path / "changes.csv")
    committed = (REPO / "data" / "hepatectomy" / "relative_changes.csv").read_text()
    assert (tmp_path / "changes.csv").read_text() == committed
    with open(tmp_path / "changes.csv") as f:
        rows = list(csv.DictReader(f))
    hammond = {r["quantity"]: float(r["change_percent"]) for r in rows
               if r["label"].startswith("hammond2019")}
    assert hammond["liver.P_pv"] == pytest.approx(100 * (13.0 / 9.3 - 1), abs=0.01)
    assert hammond["liver.q_pv"] == pytest.approx(400.0)
    assert not any("terlipressin" in r["derived_from"] or "human" in r["label"] for r in rows)


@pytest.mark.parametrize("percent", (30, 50, 70, 75, 80, 90))
def test_each_resection_holds_the_intact_blood_less_the_removed_tissue_s(percent):
    """The start values of each resected file (write_closed_loop.py) put into the components
    the blood of the intact loop's start with the resected liver (the removed tissue's blood
    leaves; nothing is infused), and its liver is the remnant with its resistances per gram."""
    import yaml
    w = _generator()
    path = REPO / "scenarios" / "hepatectomy" / f"closed_loop_resected_{percent}.yaml"
    components = yaml.safe_load(path.read_text())["components"]
    liver = w.resected_liver(percent)
    for key, value in liver.items():
        assert components["liver"]["parameters"][key] == pytest.approx(value, rel=1e-5), key
    assert components["liver"]["parameters"]["M"] == pytest.approx(1.5 * (1 - percent / 100))
    start, held, intact = _start_and_blood(w, components, liver)
    # the start is not the intact one: the splanchnic veins hold more blood
    assert start["splanchnic"]["P_v_gut_0"] > w.PERIODIC_START["splanchnic"]["P_v_gut_0"]
    assert held == pytest.approx(intact, rel=1e-5)


@pytest.mark.parametrize("percent", (30, 50, 70, 75, 80, 90))
def test_the_rigid_liver_is_a_named_mode(percent):
    """closed_loop_resected_<p>_rigid.yaml (write_closed_loop.py --rigid-liver): the same
    resection, the same start's blood, with the recruitment off (alpha_rec = 0: the remnant
    keeps its intact resistance per gram); the default files have it on."""
    import yaml
    folder = REPO / "scenarios" / "hepatectomy"
    rigid = yaml.safe_load((folder / f"closed_loop_resected_{percent}_rigid.yaml").read_text())
    default = yaml.safe_load((folder / f"closed_loop_resected_{percent}.yaml").read_text())
    liver_r = rigid["components"]["liver"]["parameters"]
    liver_d = default["components"]["liver"]["parameters"]
    assert liver_r["alpha_rec"] == 0 and liver_d["alpha_rec"] > 0 and liver_d["c_max"] > 1
    assert liver_d["law_rec"] == 2                   # the one-sided law
    for key in ("M", "M_1", "R_ha", "R_pv", "R_l"):
        assert liver_r[key] == liver_d[key], key
    for c in ("heart", "beds", "splanchnic"):          # the baroreflex in both
        assert rigid["components"][c].get("inputs") == default["components"][c].get("inputs")
    assert rigid["components"]["heart"]["parameters"]["G_R"] > 0


@pytest.mark.parametrize("percent", (75, 90))
def test_a_rigid_liver_file_holds_the_intact_blood_and_runs(percent):
    """A rigid-liver resection holds the intact loop's blood less the removed tissue's, like
    the default file, and runs: over its first cycle (from its start near its periodic
    state) the portal pressure sits above the recruiting liver's, past 20 mmHg at 90 % (the
    0-D loop: 23.7 mmHg)."""
    import numpy as np
    import yaml

    from cosim.io import loader
    from cosim.solve.observers import StopAfterCycles
    from cosim.solve.run_loop import run
    w = _generator()
    path = REPO / "scenarios" / "hepatectomy" / f"closed_loop_resected_{percent}_rigid.yaml"
    components = yaml.safe_load(path.read_text())["components"]
    _, held, intact = _start_and_blood(w, components, w.resected_liver(percent))
    assert held == pytest.approx(intact, rel=1e-5)
    scen = loader.load(path)
    res = run(scen.solver(), probes=scen.probes(), stop=StopAfterCycles(scen.period, 1),
              sample_interval=scen.sample_interval, period=scen.period)
    assert components["liver"]["parameters"]["alpha_rec"] == 0
    p_pv = float(np.mean(res.components.values("liver.P_pv"))) / MMHG
    print(f"{percent} % rigid: portal pressure {p_pv:.2f} mmHg over the first cycle")
    assert p_pv > {75: 13.0, 90: 20.0}[percent], p_pv   # recruiting: 10.3, 15.2 mmHg
