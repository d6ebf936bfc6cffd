"""Settings of the clinical pipeline, with the paper's values and where they come from.

All values SI. ``docs/clinical.md`` explains every choice; the ERRATA items cited are those of
the project's reading notes on the paper (summarised in that document).
"""
from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

from cosim.core.version import __version__

MMHG = 133.322387415


@functools.lru_cache(maxsize=1)
def _code_hash() -> str:
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(__version__.encode())
    # every layer a subject's result depends on (a change in any of them recomputes the subject)
    for folder in ("clinical", "physics", "numerics", "fmi", "model", "solve"):
        for f in sorted((root / folder).rglob("*.py")):
            h.update(f.read_bytes())
    return h.hexdigest()

@dataclass(frozen=True)
class Config:
    # -- numerics of the 1-D runs (the paper: first order, dx = 1 mm, dt = 1e-4 s) -----------
    order: int = 1                     # the paper's first-order kinetic scheme
    dx: float = 1e-2                   # [m] 10 cells per 10-cm vessel (tested against 2.5 mm)
    tolerance: float = 1e-3            # periodic state: max |P_k - P_k-1| / pulse pressure
    max_cycles: int = 60
    sample_interval: float = 1e-3      # [s], made a divisor of the period
    # -- blood (paper; ERRATA item 5: mu = 0.04 P; rho 1.05 in Alg. 1, 1.06 in Alg. 2) -------
    rho_arm: float = 1050.0
    rho_abdomen: float = 1060.0
    mu: float = 0.004
    profile_order: float = 9.0         # K_f = 22 pi mu / rho
    P0: float = 1.0e4                  # reference pressure 1e5 dyn/cm^2 [Pa]
    # -- Algorithm 1 ---------------------------------------------------------------------
    arm_length: float = 0.10           # brachial, radial and ulnar segments [m] (paper: l = 10 cm)
    beta_paper_range: tuple = (1.0e6, 1.0e7)   # 1e5 .. 1e6 dyn/cm^3 in Pa/m (ERRATA item 6)
    beta_grid_points: int = 6          # log-spaced scan of the paper's range
    C_arm: float = 4.9e-11             # [m^3/Pa] radial/ulnar terminal (ADAN56 radial, 4.9e-6 cm^5/dyn)
    R_p_fraction: float = 0.1          # R_p = 0.1 R_tot, R_d = 0.9 R_tot (paper)
    P_venous: float = 0.0              # venous pressure behind the RCRs (paper: 0)
    default_MAP: float = 90 * MMHG     # used only when a subject has no cuff pressures
    # -- the identifiable estimator (beyond the paper) ---------------------------------------
    beta_range: tuple = (3.0e6, 3.0e8)  # [Pa/m] bounds of the bounded optimizer
    ptt_sd: float = 2e-3               # [s] standard deviation of a measured transit time
    beta_xtol: float = 0.01            # optimizer step tolerance on ln(beta) (sd is ~0.1)
    curvature_step: float = 0.05       # step in ln(beta) of the residual's central difference
    # -- Algorithm 2 ---------------------------------------------------------------------
    abdomen_length: float = 0.05       # abdominal aorta A, hepatic artery, aorta B [m] (Table)
    C_ha: float = 4.0e-10              # [m^3/Pa] 4e-5 cm^5/dyn (Table tab:alg_input_liver)
    ha_area_rule: str = "mean_brachial"   # ERRATA item 14: mean of the two brachial areas
    P_pv: float = 800.0                # [Pa] portal pressure: CVP estimate 0.4-1.2 kPa (paper)
    P_v: float = 450.0                 # [Pa] hepatic-vein pressure: IVC estimate 0.4-0.5 kPa
    portal_drop_fraction: float = 0.8  # P_pv - P_t = 0.8 (P_pv - P_v)
    portal_flow_ratio: float = 3.0     # Q_pv = 3 Q_a (ERRATA item 11)
    # -- Algorithm 3 ---------------------------------------------------------------------
    liver_set: str = "LiverPhysiological"   # C_l and lobe masses; "LiverPaper" = printed C_l
    liver_tolerance: float = 1e-6
    # -- measurement uncertainties for the propagated uncertainties ---------------------------
    flow_cv: float = 0.10              # relative sd of a Doppler volume flow
    map_sd: float = 5 * MMHG           # sd of a cuff mean pressure (x2 for the default MAP)
    venous_sd: float = 50.0            # [Pa] sd of the P_pv and P_v estimates

    def digest(self) -> str:
        """Hash of the settings, the cosim version and the pipeline's and solver's sources: a
        stored result is reused only if all of them are unchanged."""
        h = hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode())
        h.update(_code_hash().encode())
        return h.hexdigest()[:16]

    def to_dict(self) -> dict:
        return asdict(self)
