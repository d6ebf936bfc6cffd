"""Small vessels with FMU or native terminals, shared by the co-simulation tests."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from cosim.model.boundary_conditions import RCR, Flow, PeriodicTable
from cosim.model.components import Component, FMUComponent, Port
from cosim.model.components.library import model_fmu
from cosim.physics import Blood
from cosim.solve.solver import VesselSolver
from cosim.model.vessel import Vessel

REPO = Path(__file__).resolve().parents[3]
BLOOD = Blood(rho=1060.0, mu=4e-3, profile_order=2)
RCR_CCA = dict(R_p=2.4875e8, R_d=1.8697e9, C=1.7529e-10)


def carotid(dx=2e-3):
    return Vessel.artery("carotid", 0.126, dx, math.pi * 2.6485e-3**2, E=700e3, h0=0.24e-3)


def cca_inflow():
    return PeriodicTable.from_file(REPO / "scenarios" / "data" / "cca_inlet.dat")


def rcr_port(fmi="2.0", name="rcr", path=None, **pars):
    fmu = FMUComponent(path or model_fmu("Cosim.Terminals.RCR", fmi), name, pars or RCR_CCA)
    return Port(Component(fmu), flow="Q_in", pressure="P_in")


def cca_solver(outlet, *, order=2, dt=None, dx=2e-3, interface="implicit", cfl=None):
    return VesselSolver(carotid(dx), BLOOD, Flow(cca_inflow()), outlet, order=order,
                        limiter="mc", dt=dt, interface=interface, cfl=cfl)


def native_rcr():
    return RCR(**RCR_CCA)


def build_pythonfmu(script: str, out: Path, *, state: bool = True) -> Path:
    """Build the test FMU ``tests/solve/coupling/data/<script>.py`` with pythonfmu into ``out``."""
    cmd = [sys.executable, "-m", "pythonfmu", "build", "-f",
           str(Path(__file__).parent / "data" / f"{script}.py"), "--no-external-tool",
           "-d", str(out)] + (["--handle-state"] if state else [])
    subprocess.run(cmd, check=True, capture_output=True)
    return out / f"{script}.fmu"


def csv_columns(path: Path) -> dict[str, np.ndarray]:
    """A result CSV of cosim (header row, then numbers) as columns by name."""
    with open(path) as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, k] for k, name in enumerate(rows[0])}
