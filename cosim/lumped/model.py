"""The symbolic 0-D model shared by every route (rumoca translation, Python fallback).

A model is an explicit ODE with outputs, in SI units,

    dx/dt = f(x, u, p),    y = g(x, u, p),    x(t0) = x0(p),    c_k(p) = 1 for every check k,

with states ``x``, inputs ``u``, parameters ``p``, algebraic outputs ``y`` and checks ``c``
(the model's ``assert`` statements, evaluated by the FMU at the end of initialization).
A state may also be an output (its FMI variable then has causality ``output``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .errors import BuildError


@dataclass(frozen=True)
class Variable:
    """Metadata of one scalar model variable (SI unit, Modelica description)."""

    name: str
    description: str
    unit: str | None = None
    quantity: str | None = None
    start: float | None = None  # parameters and inputs: the default value
    min: float | None = None
    max: float | None = None
    nominal: float | None = None


@dataclass(frozen=True)
class Check:
    """A parameter check c(p) (an ``assert`` of the model) and its error message."""

    message: str


@dataclass
class LumpedModel:
    """Symbolic model; see the module docstring for the equations.

    Attributes:
        class_name: the Modelica class, e.g. ``Cosim.Organs.Liver``.
        description: the class description string.
        parameters, inputs, states, outputs: variable metadata; ``outputs`` are the
            algebraic outputs only, ``state_outputs`` the names of states that are outputs.
        x, u, p: CasADi SX column vectors of the states, inputs and parameters (in the
            order of the metadata lists).
        ode: f(x, u, p), same length as ``x``.
        out: g(x, u, p), same length as ``outputs``.
        x0: x0(p), the start values of the states.
        checks: c(p) in {0, 1}, one entry per element of ``check_info``.
        route: which route produced the model ("rumoca+casadi" or "casadi-fallback").
    """

    class_name: str
    description: str
    parameters: list[Variable]
    inputs: list[Variable]
    states: list[Variable]
    outputs: list[Variable]
    state_outputs: set[str]
    x: ca.SX
    u: ca.SX
    p: ca.SX
    ode: ca.SX
    out: ca.SX
    x0: ca.SX
    checks: ca.SX
    check_info: list[Check]
    route: str
    notes: list[str] = field(default_factory=list)

    @property
    def short_name(self) -> str:
        """Last component of the class name (the FMU's model identifier)."""
        return self.class_name.rsplit(".", 1)[-1]

    def functions(self, prefix: str = "cm_") -> dict[str, ca.Function]:
        """CasADi functions of the model, with dense outputs (as compiled into the FMU).

        ``cm_ode(x,u,p) -> dx``, ``cm_out(x,u,p) -> y``, ``cm_x0(p) -> x0``,
        ``cm_chk(p) -> c`` and ``cm_jac(x,u,p) -> (df/dp, df/du, df/dx, dg/dp, dg/du, dg/dx)``
        (the keys; the functions are named ``prefix + "ode"`` and so on).
        """
        x, u, p = self.x, self.u, self.p
        f, g = self.ode, self.out
        jac = [ca.densify(ca.jacobian(e, v)) for e in (f, g) for v in (p, u, x)]
        n = {k: prefix + k for k in ("ode", "out", "jac", "x0", "chk")}
        return {
            "cm_ode": ca.Function(n["ode"], [x, u, p], [ca.densify(f)], ["x", "u", "p"], ["dx"]),
            "cm_out": ca.Function(n["out"], [x, u, p], [ca.densify(g)], ["x", "u", "p"], ["y"]),
            "cm_jac": ca.Function(
                n["jac"], [x, u, p], jac, ["x", "u", "p"],
                ["dfdp", "dfdu", "dfdx", "dgdp", "dgdu", "dgdx"]),
            "cm_x0": ca.Function(n["x0"], [p], [ca.densify(self.x0)], ["p"], ["x0"]),
            "cm_chk": ca.Function(n["chk"], [p], [ca.densify(self.checks)], ["p"], ["c"]),
        }

    def default_parameters(self) -> np.ndarray:
        """The parameter start values, in model order."""
        return np.array([v.start for v in self.parameters], dtype=float)

    def dependencies(self) -> tuple[np.ndarray, np.ndarray]:
        """Structural dependency (boolean matrices) of f and g on (x, u), from the sparsity
        of their Jacobians; columns are the states, then the inputs."""
        xu = ca.vertcat(self.x, self.u)

        def pattern(expr: ca.SX) -> np.ndarray:
            sp = ca.jacobian(expr, xu).sparsity()
            dense = np.zeros((expr.numel(), xu.numel()), dtype=bool)
            for r, c in zip(sp.get_triplet()[0], sp.get_triplet()[1]):
                dense[r, c] = True
            return dense

        return pattern(self.ode), pattern(self.out)

    def validate(self) -> None:
        """Check sizes and that parameters and inputs have finite start values."""
        sizes = {
            "x": (self.x.numel(), len(self.states)),
            "u": (self.u.numel(), len(self.inputs)),
            "p": (self.p.numel(), len(self.parameters)),
            "ode": (self.ode.numel(), len(self.states)),
            "out": (self.out.numel(), len(self.outputs)),
            "x0": (self.x0.numel(), len(self.states)),
            "checks": (self.checks.numel(), len(self.check_info)),
        }
        for what, (n_sym, n_meta) in sizes.items():
            if n_sym != n_meta:
                raise BuildError(f"{self.class_name}: {what} has {n_sym} entries, expected {n_meta}")
        for v in self.parameters + self.inputs:
            if v.start is None or not np.isfinite(v.start):
                raise BuildError(f"{self.class_name}: {v.name} has no finite start value")
        free = ca.symvar(ca.vertcat(self.x0, self.checks))
        allowed = {s.name() for s in ca.symvar(self.p)}
        for s in free:
            if s.name() not in allowed:
                raise BuildError(
                    f"{self.class_name}: start values and asserts may depend on parameters only, "
                    f"not on {s.name()}")
