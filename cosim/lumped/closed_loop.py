"""A purely 0-D closed circulation built from cosim's organ models, for testing them together.

heart -> aorta -> arterial beds -> veins -> heart, with the splanchnic beds feeding a portal vein
into the liver:

    Heart.Q_ao -> [aortic root] -R- [distal aorta] -+-R,L-> SystemicBeds (8 arterial ports)
                                                    +-R,L-> Splanchnic.Q_sma, Splanchnic.Q_spl
                                                    +-R---> [hepatic artery] -> LiverPortalFlow.P_a
    Splanchnic.Q_pv_out -> [portal vein] -R,L-> LiverPortalFlow.Q_pv
    LiverPortalFlow.Q_v -> [hepatic vein] -R-> [vena cava] <- SystemicBeds.Q_ven
    [vena cava] -> Heart.P_vc

The organ models connect only to **stand-ins for the 1-D vessels**: *nodes* (a compliance ``C``
with an unstressed volume ``V_0``; state: the pressure ``P``, ``C dP/dt = sum of the flows in``)
and *branches* (a resistance ``R`` and an inertance ``L``; state: the flow ``Q``,
``L dQ/dt = P_up - P_down - R Q``; a branch between two nodes may have ``L = 0``, then
``Q = (P_up - P_down)/R``). A port whose input is a pressure (the heart's ``P_ao``, the liver's
``P_a``, ...) reads a node pressure and its flow output enters the node; a port whose input is a
flow (the beds' ``Q_k``, the liver's ``Q_pv``) reads a branch flow and its pressure output is the
branch's downstream pressure. Blood passes only through the stand-ins, as in the coupling to
1-D vessels; the one signal from model to model is the baroreflex (:attr:`Loop.links`: the
beds' ``dR_baro``, ``dV_baro`` are the heart's outputs of the same names, the splanchnic
beds' ``dR_baro``, ``dV_baro`` its ``dR_baro_spl``, ``dV_baro_spl``: functions of its states
only). Every
input is a state of the stand-ins or such an output: the assembled system is an explicit ODE.

Two ways to integrate the loop:

* :func:`simulate` assembles the symbolic models (:class:`~cosim.lumped.model.LumpedModel`, as
  compiled into the FMUs) and the stand-ins into one CasADi ODE and integrates it with CVODES
  (BDF, tolerances below). BDF methods conserve linear invariants, so the total blood volume is
  constant to round-off.
* :func:`simulate_fmus` steps the FMUs (fmpy, via :class:`~cosim.fmi.instance.FMUInstance`) in
  lockstep with the stand-ins, with the explicit (Jacobi) exchange: every FMU steps over
  ``[t, t + h]`` with the stand-in values at ``t``, the stand-ins step with the FMU outputs at
  ``t`` (branches: their own resistance implicit), a linked input takes its source's output
  at ``t``, and a node receives through each
  pressure port the volume the model integrated over the step (the change of its output
  ``V_port_*``), so the exchange conserves the blood volume to round-off. First order in ``h``.

Units: SI throughout (Pa, m3, m3/s, s); :data:`MMHG` and :data:`ML` convert.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

import casadi as ca
import numpy as np

from cosim.core import resources
from cosim.fmi.instance import FMUInstance

from .build import default_modelica_root, load_model

MMHG = 133.322387415  # Pa
ML = 1e-6  # m3
LPM = 1e-3 / 60.0  # m3/s per l/min


def double_hill_max(m_1: float, m_2: float, tau_1: float, tau_2: float, period: float) -> float:
    """max over t in [0, period) of g1/(1+g1)/(1+g2), g1 = (t/tau_1)^m_1, g2 = (t/tau_2)^m_2:
    the normalisation ``a_max_v``/``a_max_a`` of ``Cosim.Organs.Heart`` (Mynard et al. 2012)."""
    from scipy.optimize import minimize_scalar

    def shape(t):
        g1, g2 = (t / tau_1) ** m_1, (t / tau_2) ** m_2
        return g1 / (1.0 + g1) / (1.0 + g2)

    grid = np.linspace(0.0, period, 20001)
    k = int(np.argmax(shape(grid)))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = minimize_scalar(lambda t: -shape(t), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-13})
    return float(-res.fun)


# -- the loop's structure ---------------------------------------------------------------------
@dataclass(frozen=True)
class Node:
    """A compliant stand-in node: ``C dP/dt = sum of flows in``, volume ``V_0 + C P``."""

    name: str
    C: float
    V_0: float
    P_0: float


@dataclass(frozen=True)
class FlowPort:
    """A model port with flow input ``flow`` and pressure output ``pressure``."""

    component: str
    flow: str
    pressure: str


@dataclass(frozen=True)
class Branch:
    """A stand-in segment from node ``up`` to a node or a :class:`FlowPort` ``down``."""

    name: str
    up: str
    down: str | FlowPort
    R: float
    L: float = 0.0
    Q_0: float = 0.0


@dataclass(frozen=True)
class PressurePort:
    """A model port with pressure input ``pressure`` read from ``node``; its flow output
    ``flow`` leaves the node if ``into_component`` (else it enters the node); ``volume`` is
    the model's output ``V_port_*``, the integral of ``flow``."""

    component: str
    pressure: str
    flow: str
    node: str
    into_component: bool
    volume: str


@dataclass
class Loop:
    """Components (name -> Modelica class), their parameters, and the stand-ins."""

    components: dict[str, str]
    parameters: dict[str, dict[str, float]]
    nodes: list[Node]
    branches: list[Branch]
    pressure_ports: list[PressurePort]
    period: float = 0.8
    notes: list[str] = field(default_factory=list)
    #: component-to-component links, ``"<component>.<input>" -> "<source>.<output>"`` (the
    #: baroreflex: ``beds.dR_baro`` from ``heart.dR_baro``, ``beds.dV_baro`` from
    #: ``heart.dV_baro``, ``splanchnic.dR_baro`` from ``heart.dR_baro_spl``,
    #: ``splanchnic.dV_baro`` from ``heart.dV_baro_spl``); a source comes earlier in ``components`` and its output depends on
    #: its states only
    links: dict[str, str] = field(default_factory=dict)

    def copy(self) -> "Loop":
        return replace(self, parameters={k: dict(v) for k, v in self.parameters.items()},
                       nodes=list(self.nodes), branches=list(self.branches),
                       pressure_ports=list(self.pressure_ports), notes=list(self.notes),
                       links=dict(self.links))


def _poiseuille(length: float, radius: float, mu: float = 3.5e-3) -> float:
    return 8.0 * mu * length / (np.pi * radius ** 4)


def _inertance(length: float, radius: float, rho: float = 1050.0) -> float:
    return rho * length / (np.pi * radius ** 2)


#: systemic arterial outlets: branch name -> (port, length [m], radius [m], flow at the
#: start of a cycle of the periodic state [m3/s])
ARTERIES = {
    "carotid_l": (FlowPort("beds", "Q_car_l", "P_car_l"), 0.20, 0.0030, 3.6447e-06),
    "carotid_r": (FlowPort("beds", "Q_car_r", "P_car_r"), 0.20, 0.0030, 3.6447e-06),
    "brachial_l": (FlowPort("beds", "Q_bra_l", "P_bra_l"), 0.40, 0.0022, 2.1630e-06),
    "brachial_r": (FlowPort("beds", "Q_bra_r", "P_bra_r"), 0.40, 0.0022, 2.1630e-06),
    "renal_l": (FlowPort("beds", "Q_ren_l", "P_ren_l"), 0.03, 0.0026, 4.8837e-06),
    "renal_r": (FlowPort("beds", "Q_ren_r", "P_ren_r"), 0.03, 0.0026, 4.8837e-06),
    "iliac_l": (FlowPort("beds", "Q_ili_l", "P_ili_l"), 0.15, 0.0040, 6.9538e-06),
    "iliac_r": (FlowPort("beds", "Q_ili_r", "P_ili_r"), 0.15, 0.0040, 6.9538e-06),
    "sma": (FlowPort("splanchnic", "Q_sma", "P_sma"), 0.06, 0.0030, 6.7519e-06),
    "splenic": (FlowPort("splanchnic", "Q_spl", "P_spl"), 0.08, 0.0025, 2.8907e-06),
}


def standard_loop() -> Loop:
    """The closed loop of the module docstring with the models' defaults (the healthy-adult
    parameter sets of ``Cosim.ParameterSets``) and stand-ins with
    published sizes: an aorta of 2 x 0.5 ml/mmHg with 0.03 mmHg.s/ml between its root and
    its distal part, arteries as Poiseuille resistances with the inertance rho l/A of their
    length and radius, a portal vein of 8 cm x 6.5 mm, a vena cava of 10 ml/mmHg. The start
    values (the models' ``*_0`` parameters, the nodes' ``P_0``, the branches' ``Q_0``) are the
    periodic state at the onset of ventricular contraction, to 4 digits."""
    nodes = [
        Node("aortic_root", 0.5 * ML / MMHG, 40 * ML, 83.2 * MMHG),
        Node("aorta", 0.5 * ML / MMHG, 120 * ML, 82.45 * MMHG),
        Node("hepatic_artery", 0.02 * ML / MMHG, 2 * ML, 82.05 * MMHG),
        Node("portal_vein", 1.0 * ML / MMHG, 25 * ML, 7.845 * MMHG),
        Node("hepatic_vein", 1.0 * ML / MMHG, 10 * ML, 4.316 * MMHG),
        Node("vena_cava", 10.0 * ML / MMHG, 150 * ML, 4.225 * MMHG),
    ]
    branches = [Branch("aorta", "aortic_root", "aorta", 0.03 * MMHG / ML)]
    for name, (port, length, radius, q_0) in ARTERIES.items():
        branches.append(Branch(name, "aorta", port, _poiseuille(length, radius),
                               _inertance(length, radius), q_0))
    branches += [
        Branch("hepatic_artery", "aorta", "hepatic_artery", _poiseuille(0.05, 0.0025)),
        Branch("portal_vein", "portal_vein", FlowPort("liver", "Q_pv", "P_pv"),
               _poiseuille(0.08, 0.0065), _inertance(0.08, 0.0065), 1.6818e-05),
        Branch("hepatic_vein", "hepatic_vein", "vena_cava", 0.005 * MMHG / ML),
    ]
    ports = [
        PressurePort("heart", "P_ao", "Q_ao", "aortic_root", False, "V_port_ao"),
        PressurePort("heart", "P_vc", "Q_vc", "vena_cava", True, "V_port_vc"),
        PressurePort("liver", "P_a", "Q_a", "hepatic_artery", True, "V_port_a"),
        PressurePort("liver", "P_v", "Q_v", "hepatic_vein", False, "V_port_v"),
        PressurePort("splanchnic", "P_pv_in", "Q_pv_out", "portal_vein", False, "V_port_pv"),
        PressurePort("beds", "P_ven", "Q_ven", "vena_cava", False, "V_port_ven"),
    ]
    components = {"heart": "Cosim.Organs.Heart", "beds": "Cosim.Organs.SystemicBeds",
                  "splanchnic": "Cosim.Organs.Splanchnic", "liver": "Cosim.Organs.LiverPortalFlow"}
    return Loop(components, {c: {} for c in components}, nodes, branches, ports,
                links={"beds.dR_baro": "heart.dR_baro", "beds.dV_baro": "heart.dV_baro",
                       "splanchnic.dR_baro": "heart.dR_baro_spl",
                       "splanchnic.dV_baro": "heart.dV_baro_spl"})


def resect(loop: Loop, masses: tuple[float, float, float], habr_gain: float | None = None,
           alpha_rec: float | None = None) -> Loop:
    """The loop after a partial hepatectomy: the liver's lobe masses become ``masses`` (kg, 0 =
    resected) and its total resistances are scaled by M_before/M_after, so that each remaining
    lobe keeps its own resistances (docs/organ-models.md, "Partial hepatectomy")."""
    out = loop.copy()
    model = load("Cosim.Organs.LiverPortalFlow")
    defaults = {v.name: v.start for v in model.parameters}
    p = {**defaults, **out.parameters["liver"]}
    before, after = p["M"], float(sum(masses))
    scale = before / after
    out.parameters["liver"].update({
        "M_1": masses[0], "M_2": masses[1], "M_3": masses[2], "M": after,
        "R_ha": p["R_ha"] * scale, "R_pv": p["R_pv"] * scale, "R_l": p["R_l"] * scale})
    if habr_gain is not None:
        out.parameters["liver"]["k_habr"] = habr_gain
    if alpha_rec is not None:
        out.parameters["liver"]["alpha_rec"] = alpha_rec
    out.notes.append(f"resected to {after} kg of {before} kg (resistances x {scale:.4g})")
    return out


@functools.lru_cache(maxsize=None)
def load(class_name: str, mo_root: str | None = None):
    """The symbolic model of a class (translated from modelica/, cached)."""
    root = Path(mo_root) if mo_root else default_modelica_root()
    return load_model(class_name, root, log=lambda msg: None)


# -- the assembled ODE ------------------------------------------------------------------------
class Assembled:
    """The loop as one explicit ODE ``dz/dt = F(z)`` in CasADi, with every model output and
    stand-in quantity available as a named expression of ``z``.

    ``z`` holds, in order, the states of each component (named ``<component>.<state>``), the
    node pressures (``node.<name>``) and the flows of the branches with an inertance
    (``branch.<name>``). States are scaled (``z = x/scale``) for the integrator's tolerances.
    """

    def __init__(self, loop: Loop):
        self.loop = loop
        self.models = {c: load(cls) for c, cls in loop.components.items()}
        names, scales, syms = [], [], []
        comp_x = {}
        for c, m in self.models.items():
            xs = []
            for v in m.states:
                s = ca.SX.sym(f"{c}.{v.name}")
                names.append(f"{c}.{v.name}")
                scales.append(_scale(v.unit))
                syms.append(s)
                xs.append(s * scales[-1])
            comp_x[c] = xs
        node_p = {}
        for n in loop.nodes:
            s = ca.SX.sym(f"node.{n.name}")
            names.append(f"node.{n.name}"), scales.append(_scale("Pa")), syms.append(s)
            node_p[n.name] = s * scales[-1]
        branch_q = {}
        for b in loop.branches:
            if b.L > 0:
                s = ca.SX.sym(f"branch.{b.name}")
                names.append(f"branch.{b.name}"), scales.append(_scale("m3/s")), syms.append(s)
                branch_q[b.name] = s * scales[-1]
            elif isinstance(b.down, FlowPort):
                raise ValueError(f"branch {b.name} ends at a flow port and needs an inertance L > 0")
            else:
                branch_q[b.name] = (node_p[b.up] - node_p[b.down]) / b.R
        self.names, self.scale = names, np.array(scales)
        self.z = ca.vertcat(*syms)
        # inputs of every component
        u_expr: dict[str, dict[str, ca.SX]] = {c: {} for c in self.models}
        for pp in loop.pressure_ports:
            u_expr[pp.component][pp.pressure] = node_p[pp.node]
        for b in loop.branches:
            if isinstance(b.down, FlowPort):
                u_expr[b.down.component][b.down.flow] = branch_q[b.name]
        self.expr: dict[str, ca.SX] = {}
        ode = []
        for c, m in self.models.items():
            for target, source in loop.links.items():
                if target.split(".", 1)[0] == c:
                    if source not in self.expr:
                        raise ValueError(f"link {target} <- {source}: the source comes later")
                    u_expr[c][target.split(".", 1)[1]] = self.expr[source]
            missing = [v.name for v in m.inputs if v.name not in u_expr[c]]
            if missing:
                raise ValueError(f"{c}: inputs {missing} are not connected")
            p = self.parameter_vector(c)
            u = ca.vertcat(*[u_expr[c][v.name] for v in m.inputs])
            x = ca.vertcat(*comp_x[c]) if comp_x[c] else ca.SX(0, 1)
            f = ca.Function("f", [m.x, m.u, m.p], [m.ode, m.out])
            dx, y = f(x, u, ca.DM(p))
            for i, v in enumerate(m.states):
                self.expr[f"{c}.{v.name}"] = x[i]
                ode.append(dx[i])
            for i, v in enumerate(m.outputs):
                self.expr[f"{c}.{v.name}"] = y[i]
            for v in m.inputs:
                self.expr[f"{c}.{v.name}"] = u_expr[c][v.name]
        inflow = {n.name: 0 for n in loop.nodes}
        for pp in loop.pressure_ports:
            q = self.expr[f"{pp.component}.{pp.flow}"]
            inflow[pp.node] = inflow[pp.node] + (-q if pp.into_component else q)
        for b in loop.branches:
            inflow[b.up] = inflow[b.up] - branch_q[b.name]
            if not isinstance(b.down, FlowPort):
                inflow[b.down] = inflow[b.down] + branch_q[b.name]
        for n in loop.nodes:
            ode.append(inflow[n.name] / n.C)
            self.expr[f"node.{n.name}"] = node_p[n.name]
        for b in loop.branches:
            self.expr[f"branch.{b.name}"] = branch_q[b.name]
            if b.L > 0:
                down = (node_p[b.down] if not isinstance(b.down, FlowPort)
                        else self.expr[f"{b.down.component}.{b.down.pressure}"])
                ode.append((node_p[b.up] - down - b.R * branch_q[b.name]) / b.L)
        volume = sum(self.expr[f"{c}.V_total"] for c in self.models if f"{c}.V_total" in self.expr)
        volume = volume + sum(n.V_0 + n.C * node_p[n.name] for n in loop.nodes)
        self.expr["V_blood"] = volume
        self.ode = ca.vertcat(*ode) / ca.DM(self.scale)

    def parameter_vector(self, component: str) -> list[float]:
        m = self.models[component]
        given = self.loop.parameters.get(component, {})
        unknown = set(given) - {v.name for v in m.parameters}
        if unknown:
            raise KeyError(f"{component}: unknown parameters {sorted(unknown)}")
        return [float(given.get(v.name, v.start)) for v in m.parameters]

    def initial_state(self) -> np.ndarray:
        """z(0) from the models' start values (their ``*_0`` parameters) and the stand-ins."""
        values = []
        for c, m in self.models.items():
            x0 = np.array(ca.Function("x0", [m.p], [m.x0])(self.parameter_vector(c))).ravel()
            values += list(x0)
        values += [n.P_0 for n in self.loop.nodes]
        values += [b.Q_0 for b in self.loop.branches if b.L > 0]
        return np.array(values) / self.scale

    def function(self, names: list[str]) -> ca.Function:
        return ca.Function("y", [self.z], [ca.vertcat(*[self.expr[n] for n in names])])


def _scale(unit: str | None) -> float:
    return {"Pa": 1e3, "m3": 1e-4, "m3/s": 1e-5}.get(unit or "", 1.0)


@dataclass
class Run:
    """Samples of a run: ``t`` [s] and ``y[name]`` (SI), and the final state ``z_end``."""

    t: np.ndarray
    y: dict[str, np.ndarray]
    z_end: np.ndarray
    assembled: "Assembled | None" = None

    def last_cycle(self, period: float) -> "Run":
        keep = self.t >= self.t[-1] - period - 1e-12
        return Run(self.t[keep], {k: v[keep] for k, v in self.y.items()}, self.z_end,
                   self.assembled)

    def mean(self, name: str) -> float:
        """Time average over the samples (trapezoidal rule)."""
        y, t = self.y[name], self.t
        return float(np.sum((y[1:] + y[:-1]) * np.diff(t)) / 2.0 / (t[-1] - t[0]))


RECORD = ["heart.V_port_ao", "liver.V_port_a", "heart.Q_ao", "heart.Q_vc", "node.aortic_root", "node.aorta", "node.vena_cava",
          "node.hepatic_vein", "node.portal_vein", "node.hepatic_artery", "liver.P_pv",
          "liver.Q_a", "liver.Q_pv", "liver.Q_v", "liver.q_pv", "liver.h_habr", "liver.P_t_1",
          "liver.P_t_2", "liver.P_t_3", "heart.P_lv", "heart.P_la", "heart.P_ra", "heart.P_rv",
          "heart.P_pa", "heart.V_lv", "splanchnic.Q_pv_out", "splanchnic.P_v_gut",
          "beds.P_sv", "beds.Q_ven", "V_blood", "heart.V_total", "beds.V_total",
          "splanchnic.V_total", "liver.V_total"]


def simulate(loop: Loop, t_end: float, z0: np.ndarray | None = None, samples_per_cycle: int = 400,
             rtol: float = 1e-9, atol: float = 1e-9, record: list[str] | None = None) -> Run:
    """Integrate the assembled loop from ``z0`` (default: the start values) to ``t_end`` with
    CVODES (BDF, Newton, dense direct linear solver; ``rtol``, ``atol`` on the scaled states)."""
    asm = Assembled(loop)
    record = record or [n for n in RECORD if n in asm.expr]
    z0 = asm.initial_state() if z0 is None else np.asarray(z0, dtype=float)
    n = int(round(t_end / loop.period * samples_per_cycle))
    grid = np.linspace(0.0, t_end, n + 1)
    integ = ca.integrator("loop", "cvodes", {"x": asm.z, "ode": asm.ode}, 0.0, list(grid[1:]),
                          {"reltol": rtol, "abstol": atol, "max_num_steps": 10 ** 7,
                           "linear_multistep_method": "bdf", "newton_scheme": "direct"})
    zs = np.hstack([z0[:, None], np.array(integ(x0=z0)["xf"])])
    ys = np.array(asm.function(record).map(zs.shape[1])(zs))
    return Run(grid, {name: ys[i] for i, name in enumerate(record)}, zs[:, -1], asm)


def periodic_state(loop: Loop, cycles: int = 60, z0: np.ndarray | None = None) -> np.ndarray:
    """The state at the start of a cycle after ``cycles`` cycles (near the periodic state)."""
    return simulate(loop, cycles * loop.period, z0, samples_per_cycle=4).z_end


@dataclass
class Figures:
    """What the tests assert, over one cycle (flows in l/min, pressures in mmHg)."""

    cardiac_output: float
    p_ao_sys: float
    p_ao_dia: float
    p_ao_mean: float
    hepatic_flow: float
    portal_flow: float
    arterial_flow: float
    portal_fraction: float
    hepatic_fraction_of_co: float
    portal_pressure: float
    hepatic_vein_pressure: float
    vena_cava_pressure: float
    right_atrial_pressure: float
    portal_flow_per_kg: float
    volume: float
    volume_drift_per_cycle: float

    def table(self) -> str:
        return "\n".join(f"{k:28s} {v:.6g}" for k, v in self.__dict__.items())


def figures(run: Run, period: float) -> Figures:
    """The figures of the last cycle of ``run``."""
    c = run.last_cycle(period)
    span = c.t[-1] - c.t[0]
    # mean flows through the pressure ports from the port volumes (exact for the FMUs' steps)
    co = (c.y["heart.V_port_ao"][-1] - c.y["heart.V_port_ao"][0]) / span
    q_a = (c.y["liver.V_port_a"][-1] - c.y["liver.V_port_a"][0]) / span
    q_pv = c.mean("liver.Q_pv")
    v = c.y["V_blood"]
    return Figures(
        cardiac_output=co / LPM, p_ao_sys=c.y["node.aortic_root"].max() / MMHG,
        p_ao_dia=c.y["node.aortic_root"].min() / MMHG, p_ao_mean=c.mean("node.aortic_root") / MMHG,
        hepatic_flow=(q_a + q_pv) / LPM, portal_flow=q_pv / LPM, arterial_flow=q_a / LPM,
        portal_fraction=q_pv / (q_a + q_pv), hepatic_fraction_of_co=(q_a + q_pv) / co,
        portal_pressure=c.mean("liver.P_pv") / MMHG,
        hepatic_vein_pressure=c.mean("node.hepatic_vein") / MMHG,
        vena_cava_pressure=c.mean("node.vena_cava") / MMHG,
        right_atrial_pressure=c.mean("heart.P_ra") / MMHG,
        portal_flow_per_kg=c.mean("liver.q_pv") / LPM,
        volume=float(v[0]), volume_drift_per_cycle=float(abs(v[-1] - v[0]) / v[0]))


# -- the FMUs in lockstep ---------------------------------------------------------------------
def simulate_fmus(loop: Loop, fmu_dir: Path, fmi_version: str, h: float, t_end: float,
                  z0: np.ndarray | None = None, record: list[str] | None = None,
                  record_every: int = 10) -> Run:
    """Step the models' FMUs in lockstep with the stand-ins (module docstring), from the state
    ``z0`` of :class:`Assembled` (default: the start values), with step ``h`` to ``t_end``."""
    asm = Assembled(loop)
    z0 = asm.initial_state() if z0 is None else np.asarray(z0, dtype=float)
    x0 = dict(zip(asm.names, z0 * asm.scale))
    nodes = {n.name: n for n in loop.nodes}
    p_node = {n.name: x0[f"node.{n.name}"] for n in loop.nodes}
    q_branch = {b.name: x0[f"branch.{b.name}"] for b in loop.branches if b.L > 0}
    inst: dict[str, FMUInstance] = {}
    inputs: dict[str, list[tuple[str, str, str]]] = {c: [] for c in loop.components}
    for pp in loop.pressure_ports:
        inputs[pp.component].append((pp.pressure, "node", pp.node))
    for b in loop.branches:
        if isinstance(b.down, FlowPort):
            inputs[b.down.component].append((b.down.flow, "branch", b.name))
    for target, source in loop.links.items():
        c, name = target.split(".", 1)
        inputs[c].append((name, "link", source))
    linked: dict[str, float] = {}

    def input_values(c):
        return {name: (p_node[src] if kind == "node" else
                       q_branch[src] if kind == "branch" else linked[src])
                for name, kind, src in inputs[c]}

    try:
        for c, cls in loop.components.items():
            m = asm.models[c]
            params = dict(zip([v.name for v in m.parameters], asm.parameter_vector(c)))
            for v in m.states:
                if f"{v.name}_0" in params:  # not the port volumes, which start at 0
                    params[f"{v.name}_0"] = x0[f"{c}.{v.name}"]
            path = resources.fmu_file(cls, fmi_version, Path(fmu_dir))
            for target, source in loop.links.items():
                if target.startswith(c + "."):
                    linked[source] = inst[source.split(".", 1)[0]].get(source.split(".", 1)[1])[0]
            inst[c] = FMUInstance(path, parameters=params, inputs=input_values(c))
        out_names = {c: sorted({pp.volume for pp in loop.pressure_ports if pp.component == c}
                               | {s.split(".", 1)[1] for s in loop.links.values()
                                  if s.split(".", 1)[0] == c}
                               | {b.down.pressure for b in loop.branches
                                  if isinstance(b.down, FlowPort) and b.down.component == c}
                               | ({"V_total"} if any(v.name == "V_total" for v in asm.models[c].outputs)
                                  else set()))
                     for c in loop.components}
        record = record or RECORD
        extra = {c: sorted({r.split(".", 1)[1] for r in record if r.startswith(c + ".")}
                           - set(out_names[c])) for c in loop.components}
        n_steps = int(round(t_end / h))
        ts, ys = [], {r: [] for r in record}
        for k in range(n_steps + 1):
            y = {}
            for c, fmu in inst.items():
                names = out_names[c] + extra[c]
                y.update({f"{c}.{n}": v for n, v in zip(names, fmu.get(*names))})
            if loop.links:     # linked inputs: the source's output at the start of the step
                linked.update({s: y[s] for s in loop.links.values()})
                for target, source in loop.links.items():
                    c, name = target.split(".", 1)
                    inst[c].set({name: linked[source]})
            if k % record_every == 0 or k == n_steps:
                vol = sum(y[f"{c}.V_total"] for c in inst if f"{c}.V_total" in y)
                vol += sum(n.V_0 + n.C * p_node[n.name] for n in loop.nodes)
                vals = {**y, **{f"node.{n}": p for n, p in p_node.items()},
                        **{f"branch.{b}": q for b, q in q_branch.items()}, "V_blood": vol}
                ts.append(k * h)
                for r in record:
                    ys[r].append(vals[r])
            if k == n_steps:
                break
            # the stand-ins over [t, t + h] with the outputs at t; the volumes through the
            # pressure ports are added after the FMUs' step
            inflow = {n: 0.0 for n in p_node}
            new_q = {}
            for b in loop.branches:
                if b.L > 0:
                    down = (p_node[b.down] if not isinstance(b.down, FlowPort)
                            else y[f"{b.down.component}.{b.down.pressure}"])
                    q = q_branch[b.name]
                    new_q[b.name] = (q + h / b.L * (p_node[b.up] - down)) / (1.0 + h * b.R / b.L)
                else:
                    q = (p_node[b.up] - p_node[b.down]) / b.R
                inflow[b.up] -= q
                if not isinstance(b.down, FlowPort):
                    inflow[b.down] += q
            for c, fmu in inst.items():
                fmu.step(h)
            volume_in = {n: h * inflow[n] for n in p_node}
            for pp in loop.pressure_ports:
                name = f"{pp.component}.{pp.volume}"
                dv = inst[pp.component].get(pp.volume)[0] - y[name]
                volume_in[pp.node] += -dv if pp.into_component else dv
            for n in p_node:
                p_node[n] += volume_in[n] / nodes[n].C
            q_branch.update(new_q)
            for c, fmu in inst.items():
                fmu.set(input_values(c))
        return Run(np.array(ts), {r: np.array(v) for r, v in ys.items()}, np.array([]), asm)
    finally:
        for fmu in inst.values():
            fmu.close()


def state_dict(asm: Assembled, z: np.ndarray) -> dict[str, float]:
    """``{name: value}`` (SI) of a state vector of :class:`Assembled`."""
    return dict(zip(asm.names, np.asarray(z) * asm.scale))


def initial_parameters(asm: Assembled, z: np.ndarray) -> Mapping[str, dict[str, float]]:
    """The ``<state>_0`` parameters of every component that start it at ``z``."""
    x = state_dict(asm, z)
    return {c: {f"{v.name}_0": x[f"{c}.{v.name}"] for v in m.states}
            for c, m in asm.models.items()}
