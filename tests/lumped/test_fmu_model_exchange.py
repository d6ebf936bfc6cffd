"""Model Exchange interfaces: fmpy's own solvers integrate the FMUs' derivatives; the result
agrees with the closed forms to the solver tolerance (this checks the ME functions, not
our integrator)."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

VERSIONS = ("2.0", "3.0")


@pytest.mark.parametrize("version", VERSIONS)
def test_rcr_model_exchange_with_cvode(fmu_path, version):
    R_p, R_d, C, Q = 1.2e7, 1.08e8, 1.0e-8, 5e-6
    res = simulate_fmu(str(fmu_path("Cosim.Terminals.RCR", version)), fmi_type="ModelExchange",
                       solver="CVode", relative_tolerance=1e-10, stop_time=2.0,
                       output_interval=0.1, start_values={"R_p": R_p, "R_d": R_d, "C": C,
                                                          "Q_in": Q},
                       output=["P_C", "P_in"])
    t = res["time"]
    p_c = R_d * Q * (1 - np.exp(-t / (R_d * C)))
    np.testing.assert_allclose(res["P_C"], p_c, rtol=1e-6, atol=1e-6 * p_c.max())
    np.testing.assert_allclose(res["P_in"], p_c + R_p * Q, rtol=1e-6)


@pytest.mark.parametrize("version", VERSIONS)
def test_liver_model_exchange_with_cvode(fmu_path, version):
    res = simulate_fmu(str(fmu_path("Cosim.Organs.Liver", version)), fmi_type="ModelExchange",
                       solver="CVode", relative_tolerance=1e-10, stop_time=0.3,
                       output_interval=0.01, start_values={"P_t_1_0": 0.0},
                       output=["P_t_1", "Q_v"])
    # defaults: R_ha, R_pv, R_l, C_l M = 1.125e-8 m3/Pa; inputs at their start values
    g = 1 / 1.8304e9 + 1 / 2.3466666666666668e7 + 1 / 4.4e6
    p_eq = (12000 / 1.8304e9 + 1000 / 2.3466666666666668e7 + 450 / 4.4e6) / g
    p = p_eq + (0.0 - p_eq) * np.exp(-g / 1.125e-8 * res["time"])
    np.testing.assert_allclose(res["P_t_1"], p, rtol=1e-6, atol=1e-6 * p_eq)
