"""The cosim models built symbolically with CasADi in Python: the fallback of the build.

Used by :func:`cosim.lumped.build.build_fmus` when a class of ``modelica/`` cannot be
translated by the rumoca -> Base Modelica -> CasADi route. Each builder repeats the equations
and the metadata of its Modelica class; ``tests/lumped/test_lumped_fallback.py`` checks that
both routes give the same model (equations, Jacobians, start values, checks and metadata),
so the Modelica source stays the single place where a change is made.
"""
from __future__ import annotations

from typing import Callable

import casadi as ca

from .model import Check, LumpedModel, Variable

R_UNIT, C_UNIT, P_UNIT, Q_UNIT = "Pa.s/m3", "m3/Pa", "Pa", "m3/s"


def _res(name, value, description):
    return Variable(name, description, R_UNIT, "HydraulicResistance", value, min=0.0)


def _pressure(name, value, description):
    return Variable(name, description, P_UNIT, "Pressure", value)


def _flow(name, description, start=None):
    return Variable(name, description, Q_UNIT, "VolumeFlowRate", start)


def _sym(vs: list[Variable]) -> tuple[ca.SX, dict[str, ca.SX]]:
    syms = [ca.SX.sym(v.name) for v in vs]
    return (ca.vertcat(*syms) if syms else ca.SX(0, 1)), {v.name: s for v, s in zip(vs, syms)}


def _positive(sym: ca.SX) -> ca.SX:
    return ca.if_else(sym > 0, 1.0, 0.0)


def _rcr_parameters() -> list[Variable]:
    return [
        _res("R_p", 1.0e7, "Proximal (near-end) resistance, between the vessel end and the capacitor"),
        _res("R_d", 1.0e8, "Distal (remote) resistance, between the capacitor and the outflow pressure"),
        Variable("C", "Compliance (capacitance) of the peripheral bed", C_UNIT,
                 "HydraulicCompliance", 1.0e-9, min=0.0),
        _pressure("P_out", 0.0, "Outflow (venous) pressure downstream of R_d"),
    ]


def rcr() -> LumpedModel:
    """Cosim.Terminals.RCR: C dP_C/dt = Q_in - (P_C - P_out)/R_d, P_in = P_C + R_p Q_in."""
    params = _rcr_parameters() + [_pressure(
        "P_C_0", 0.0, "Initial capacitor pressure P_C(0) (the paper's P_C^0 = 0, ERRATA item 8)")]
    inputs = [_flow("Q_in", "Inflow from the vessel end into the terminal", 0.0)]
    states = [_pressure("P_C", None, "Pressure across the capacitor")]
    outputs = [_pressure("P_in", None,
                         "Pressure at the vessel end (terminal inlet), P_in = P_C + R_p Q_in")]
    p, ps = _sym(params)
    u, us = _sym(inputs)
    x, xs = _sym(states)
    R_p, R_d, C, P_out = ps["R_p"], ps["R_d"], ps["C"], ps["P_out"]
    Q_in, P_C = us["Q_in"], xs["P_C"]
    return LumpedModel(
        "Cosim.Terminals.RCR",
        "Three-element Windkessel terminal, flow in, pressure out (paper: 'Coupling an RCR circuit')",
        params, inputs, states, outputs, set(), x, u, p,
        ode=(Q_in - (P_C - P_out) / R_d) / C,
        out=P_C + R_p * Q_in,
        x0=ps["P_C_0"],
        checks=ca.vertcat(_positive(R_d), _positive(C)),
        check_info=[Check("R_d must be positive (distal resistance)"),
                    Check("C must be positive (compliance)")],
        route="casadi-fallback")


def rcr_pressure_input() -> LumpedModel:
    """Cosim.Terminals.RCRPressureInput: Q_in = (P_in - P_C)/R_p, C dP_C/dt = Q_in - (P_C - P_out)/R_d."""
    params = _rcr_parameters() + [_pressure("P_C_0", 0.0, "Initial capacitor pressure P_C(0)")]
    inputs = [_pressure("P_in", 0.0, "Pressure at the vessel end (terminal inlet)")]
    states = [_pressure("P_C", None, "Pressure across the capacitor")]
    outputs = [_flow("Q_in", "Inflow from the vessel end into the terminal, Q_in = (P_in - P_C)/R_p")]
    p, ps = _sym(params)
    u, us = _sym(inputs)
    x, xs = _sym(states)
    R_p, R_d, C, P_out = ps["R_p"], ps["R_d"], ps["C"], ps["P_out"]
    P_in, P_C = us["P_in"], xs["P_C"]
    Q_in = (P_in - P_C) / R_p
    return LumpedModel(
        "Cosim.Terminals.RCRPressureInput",
        "Three-element Windkessel terminal, pressure in, flow out",
        params, inputs, states, outputs, set(), x, u, p,
        ode=(Q_in - (P_C - P_out) / R_d) / C, out=Q_in, x0=ps["P_C_0"],
        checks=ca.vertcat(_positive(R_p), _positive(R_d), _positive(C)),
        check_info=[Check("R_p must be positive (proximal resistance; the pressure-input form "
                          "divides by it)"),
                    Check("R_d must be positive (distal resistance)"),
                    Check("C must be positive (compliance)")],
        route="casadi-fallback")


def resistance() -> LumpedModel:
    """Cosim.Terminals.Resistance: P_in = P_out + R Q_in (no state)."""
    params = [_res("R", 1.0e8, "Terminal resistance"),
              _pressure("P_out", 0.0, "Outflow pressure downstream of R")]
    inputs = [_flow("Q_in", "Inflow from the vessel end into the terminal", 0.0)]
    outputs = [_pressure("P_in", None, "Pressure at the vessel end, P_in = P_out + R Q_in")]
    p, ps = _sym(params)
    u, us = _sym(inputs)
    empty = ca.SX(0, 1)
    return LumpedModel(
        "Cosim.Terminals.Resistance", "Purely resistive terminal, flow in, pressure out",
        params, inputs, [], outputs, set(), empty, u, p, ode=empty,
        out=ps["P_out"] + ps["R"] * us["Q_in"], x0=empty, checks=empty, check_info=[],
        route="casadi-fallback")


def liver() -> LumpedModel:
    """Cosim.Organs.Liver: three lobes in parallel (eq:liver_system_1..4, ERRATA items 9-13).

    For lobe i (i = 1, 2, 3), with the totals R_ha, R_pv, R_l and the specific compliance C_l:
        Q_a,i = (M_i/M)(P_a - P_t,i)/R_ha,  Q_pv,i = (M_i/M)(P_pv - P_t,i)/R_pv,
        Q_v,i = (M_i/M)(P_t,i - P_v)/R_l,
        dP_t,i/dt = ((P_a - P_t,i)/R_ha + (P_pv - P_t,i)/R_pv - (P_t,i - P_v)/R_l)/(C_l M),
    i.e. eq:liver_system_4 divided by C_l M_i, which also holds for a resected lobe (M_i = 0).
    """
    mass = lambda n, v, d: Variable(n, d, "kg", "Mass", v, min=0.0)  # noqa: E731
    params = [
        _res("R_ha", 1.8304e9, "Total resistance of the hepatic-artery (HA) tree; lobe i has "
             "R_ha*M/M_i (eq:liver_system_1)"),
        _res("R_pv", 2.346666666666667e7, "Total resistance of the portal-vein (PV) tree; lobe i "
             "has R_pv*M/M_i (eq:liver_system_2)"),
        _res("R_l", 4.4e6, "Total resistance of the hepatic-vein (HV) tree; lobe i has R_l*M/M_i "
             "(eq:liver_system_3)"),
        Variable("C_l", "Compliance per unit liver mass; lobe i has C_l*M_i, the whole liver "
                 "C_l*M (eq:liver_system_4, ERRATA item 9)", "m3/(Pa.kg)",
                 "SpecificHydraulicCompliance", 7.5e-9, min=0.0),
        mass("M", 1.5, "Total liver mass, must equal M_1 + M_2 + M_3"),
        mass("M_1", 0.9, "Mass of lobe 1 (0 = resected lobe)"),
        mass("M_2", 0.45, "Mass of lobe 2 (0 = resected lobe)"),
        mass("M_3", 0.15, "Mass of lobe 3 (0 = resected lobe)"),
    ] + [_pressure(f"P_t_{i}_0", 560.0, f"Initial pressure of lobe {i}, P_t,{i}(0)")
         for i in (1, 2, 3)]
    inputs = [_pressure("P_a", 12000.0, "Hepatic-artery inlet pressure"),
              _pressure("P_pv", 1000.0, "Portal-vein inlet pressure"),
              _pressure("P_v", 450.0, "Hepatic-vein outlet pressure (inferior vena cava side)")]
    states = [_pressure(f"P_t_{i}", None, f"Tissue pressure of lobe {i}, P_t,{i}") for i in (1, 2, 3)]
    outputs = (
        [_flow(f"Q_a_{i}", f"Hepatic-artery flow into lobe {i}, Q_a,{i}") for i in (1, 2, 3)]
        + [_flow(f"Q_pv_{i}", f"Portal-vein flow into lobe {i}, Q_pv,{i}") for i in (1, 2, 3)]
        + [_flow(f"Q_v_{i}", f"Hepatic-vein flow out of lobe {i}, Q_v,{i}") for i in (1, 2, 3)]
        + [_flow("Q_a", "Total hepatic-artery inflow, Q_a = sum_i Q_a,i"),
           _flow("Q_pv", "Total portal-vein inflow, Q_pv = sum_i Q_pv,i"),
           _flow("Q_v", "Total hepatic-vein outflow, Q_v = sum_i Q_v,i")])
    p, ps = _sym(params)
    u, us = _sym(inputs)
    x, xs = _sym(states)
    R_ha, R_pv, R_l, C_l, M = (ps[n] for n in ("R_ha", "R_pv", "R_l", "C_l", "M"))
    P_a, P_pv, P_v = us["P_a"], us["P_pv"], us["P_v"]
    lobes = (1, 2, 3)
    Pt = {i: xs[f"P_t_{i}"] for i in lobes}
    Mi = {i: ps[f"M_{i}"] for i in lobes}
    Qa = {i: Mi[i] / M * (P_a - Pt[i]) / R_ha for i in lobes}
    Qpv = {i: Mi[i] / M * (P_pv - Pt[i]) / R_pv for i in lobes}
    Qv = {i: Mi[i] / M * (Pt[i] - P_v) / R_l for i in lobes}
    ode = [((P_a - Pt[i]) / R_ha + (P_pv - Pt[i]) / R_pv - (Pt[i] - P_v) / R_l) / (C_l * M)
           for i in lobes]
    out = ([Qa[i] for i in lobes] + [Qpv[i] for i in lobes] + [Qv[i] for i in lobes]
           + [Qa[1] + Qa[2] + Qa[3], Qpv[1] + Qpv[2] + Qpv[3], Qv[1] + Qv[2] + Qv[3]])
    mass_sum = ca.if_else(ca.fabs(Mi[1] + Mi[2] + Mi[3] - M) <= 1e-9 * M, 1.0, 0.0)
    return LumpedModel(
        "Cosim.Organs.Liver",
        "Three-lobe liver: parallel RC circuits fed by the hepatic artery and portal vein "
        "(paper: 'Modeling a liver')",
        params, inputs, states, outputs, {f"P_t_{i}" for i in lobes}, x, u, p,
        ode=ca.vertcat(*ode), out=ca.vertcat(*out),
        x0=ca.vertcat(*[ps[f"P_t_{i}_0"] for i in lobes]),
        checks=ca.vertcat(_positive(R_ha), _positive(R_pv), _positive(R_l), _positive(C_l),
                          _positive(M), mass_sum),
        check_info=[Check("R_ha must be positive (hepatic-artery resistance)"),
                    Check("R_pv must be positive (portal-vein resistance)"),
                    Check("R_l must be positive (hepatic-vein resistance)"),
                    Check("C_l must be positive (specific liver compliance)"),
                    Check("M must be positive (total liver mass)"),
                    Check("M_1 + M_2 + M_3 must equal M (lobe masses do not sum to the total "
                          "liver mass)")],
        route="casadi-fallback")


#: Modelica class -> builder of the same model in Python
FALLBACKS: dict[str, Callable[[], LumpedModel]] = {
    "Cosim.Terminals.RCR": rcr,
    "Cosim.Terminals.RCRPressureInput": rcr_pressure_input,
    "Cosim.Terminals.Resistance": resistance,
    "Cosim.Organs.Liver": liver,
}
