"""SSP 1.0 export of a calibrated liver, run in another SSP tool (Ecos, through ecospy)."""
import zipfile

import pytest

from cosim.clinical.config import Config
from cosim.clinical.liver import fmu_path, liver_parameters
from cosim.clinical.ssp import export_liver, liver_values
from cosim.lumped import parameter_sets
from cosim.fmi.instance import FMUInstance

ecospy = pytest.importorskip("ecospy")

CHAIN = {"R_ha": 7.2e9, "R_pv": 6.1e7, "R_l": 1.15e7, "P_t": 520.0, "P_a": 12500.0}


def test_archive_layout(tmp_path):
    cfg = Config()
    values = liver_values(CHAIN, cfg, dict(parameter_sets.get(cfg.liver_set).parameters))
    p = export_liver(tmp_path / "S1.ssp", values, name="S1")
    names = zipfile.ZipFile(p).namelist()
    assert set(names) == {"SystemStructure.ssd", "resources/S1.ssv",
                          "resources/Cosim_Organs_Liver.fmu"}
    ssd = zipfile.ZipFile(p).read("SystemStructure.ssd").decode()
    assert 'source="resources/S1.ssv"' in ssd and 'version="1.0"' in ssd
    assert zipfile.ZipFile(p).read("resources/Cosim_Organs_Liver.fmu") == fmu_path().read_bytes()


def test_ecos_runs_the_archive_like_cosim(tmp_path):
    cfg = Config()
    values = liver_values(CHAIN, cfg, dict(parameter_sets.get(cfg.liver_set).parameters))
    p = export_liver(tmp_path / "S1.ssp", values, name="S1")
    from ecospy import EcosSimulation
    sim = EcosSimulation(ssp_path=str(p), step_size=1e-3)
    sim.init(parameter_set="S1")
    sim.step(500)
    ecos = [sim.get_real(f"liver::{k}") for k in ("Q_a", "Q_pv", "Q_v", "P_t_1")]
    sim.terminate()
    params = liver_parameters(CHAIN["R_ha"], CHAIN["R_pv"], CHAIN["R_l"], CHAIN["P_t"],
                              cfg.liver_set)
    with FMUInstance(fmu_path(), parameters=params,
                     inputs={"P_a": CHAIN["P_a"], "P_pv": cfg.P_pv, "P_v": cfg.P_v}) as inst:
        for _ in range(500):
            inst.step(1e-3)
        own = inst.get("Q_a", "Q_pv", "Q_v", "P_t_1")
    assert ecos == pytest.approx(list(own), rel=1e-12)
    # the subject's resistances were applied (the FMU's defaults give another flow)
    assert ecos[0] == pytest.approx((CHAIN["P_a"] - ecos[3]) / CHAIN["R_ha"], rel=1e-9)
