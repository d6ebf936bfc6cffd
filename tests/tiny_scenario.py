"""The tiny scenario the command-line, scenario and start-up tests share: one 20-cell artery,
2 cycles of 0.8 s, a tabulated inflow and an RCR outlet (a fraction of a second per run)."""

from pathlib import Path

import numpy as np

TINY = {
    "name": "tiny",
    "blood": {"rho": "1060 kg/m^3", "mu": "4 mPa*s"},
    "vessels": [{"name": "radial", "length": "5 cm", "radius": "2 mm", "E": "400 kPa",
                 "h0": "0.4 mm", "dx": "2.5 mm"}],
    "inlet": {"type": "flow", "flow": {"table": "q.csv", "unit": "ml/s"}},
    "outlet": {"type": "rcr", "R_p": "0.5 mmHg*s/ml", "R_d": "4 mmHg*s/ml", "C": "0.01 ml/mmHg"},
    "probes": [{"name": "mid", "x": "2.5 cm"}],
    "run": {"cycles": 2, "sample_interval": "2 ms"},
}


def write_inflow(folder: Path) -> None:
    """The inflow table ``q.csv`` [ml/s] that TINY's inlet reads, into ``folder``."""
    t = np.linspace(0, 0.8, 81)
    q = 2.0 + 3.0 * np.sin(np.pi * t / 0.3) ** 2 * (t < 0.3)
    np.savetxt(Path(folder) / "q.csv", np.column_stack([t, q]), delimiter=",")
