"""The co-simulation master's FMU side: what the solver's coupling asks of its FMUs.

The 1-D solver is the master. Each communication step is one vessel step; inside the compiled
loop (:func:`cosim.numerics.stepper.advance`) the vessel ends exchange with the components
without lag and the components step after the vessels, through the FMUs' own C functions
(:mod:`cosim.numerics.ports`, :mod:`cosim.numerics.fmi_calls`). The solver's side of that loop
is its :class:`cosim.solve.coupling.Coupling`; this module holds the operations on the FMUs
themselves, which know nothing of the solver:

* :func:`feedthrough` -- a port's direct feedthrough ``D = d(output)/d(input)`` (the FMU's
  directional derivative, a secant over trial steps with rollback, or for an FMU that cannot
  roll back a secant measured once at the start by restarting it);
* :func:`save_fmu_states` / :func:`restore_fmu_states` -- FMU states at the start of a chunk
  (into each component's chunk-snapshot handle), through the FMUs' C functions; an FMU that
  cannot save its state is never asked to;
* :class:`ComponentError` -- an FMU that returned Discard, Error or Fatal, or an interface
  solve that did not converge.

The readable twin of the whole exchange, in plain Python, is
:mod:`cosim.solve.master_reference`.
"""

from __future__ import annotations

from cosim.core.errors import InputError, NumericalError
from cosim.fmi.instance import FMUError
from cosim.numerics import codes
from cosim.numerics import ports as P
from cosim.numerics.fmi_calls import fmi_get_state, fmi_set_state


class ComponentError(NumericalError):
    """An FMU returned Discard, Error or Fatal, or its interface solve did not converge."""


def feedthrough(comp, port, h: float = 1e-9, restart=None) -> float:
    """d(output)/d(input) of a port in the component's current state: the FMU's directional
    derivative; for FMUs without one, a secant over two trial steps of ``h`` seconds with
    rollback; for FMUs that cannot roll back, the same secant measured once at the start by
    restarting the FMU (``restart = (t0, inputs, dt)``: see :func:`_restarted_feedthrough`),
    else 0."""
    inst = comp.fmu.instance
    if comp.fmu.has_derivatives:
        return float(inst.directional([port.output.name], [port.input.name], [1.0])[0])
    if not (comp.fmu.can_state and comp.fmu.variable_step):
        return 0.0 if restart is None else _restarted_feedthrough(comp, port, *restart)
    x0 = inst.get(port.input.name)[0]
    dx = _secant_dx(port, x0)
    ys = []
    state = inst.get_state()
    try:
        for x in (x0, x0 + dx):
            inst.set({port.input.name: x})
            inst.step(h)
            ys.append(inst.get(port.output.name)[0])
            inst.set_state(state)
    finally:
        inst.free_state(state)
    inst.set({port.input.name: x0})
    return float((ys[1] - ys[0]) / dx)


def _secant_dx(port, x0):
    return 1e-6 * max(abs(x0), 1e-6 if port.kind == codes.END_PORT_P else 1.0)


def _restarted_feedthrough(comp, port, t0, inputs, dt) -> float:
    """The feedthrough of an FMU that cannot save its state, measured at the start: initialize
    it with the port input ``x0`` and with ``x0 + dx``, step each once, and take the secant
    ``(y1 - y0) / dx`` of the port output; then initialize it again with ``inputs`` (FMI's
    reset: no FMU state is saved or restored). The trial step is 1 ns if the FMU takes variable
    communication steps, else the run's step ``dt`` (for an RCR: ``R_p + R_d (1 - exp(-dt /
    (R_d C)))``, R_p to O(dt)). It makes the lagged exchange's affine response
    ``y = y_n + D (x - x_n)`` (:mod:`cosim.numerics.ports`) see the component's direct
    feedthrough."""
    h = 1e-9 if comp.fmu.variable_step else float(dt)
    x0 = float(inputs[port.input.name])
    dx = _secant_dx(port, x0)
    ys = []
    try:
        for x in (x0, x0 + dx):
            comp.fmu.start(t0, {**inputs, port.input.name: x}, comp.initial_parameters)
            try:
                comp.fmu.instance.step(h)
            except FMUError as err:
                raise InputError(f"component {comp.name!r} ({comp.fmu.path.name}): the trial "
                                 f"step that measures its feedthrough failed: {err}",
                                 source=comp.fmu.source, key=comp.key) from None
            ys.append(comp.fmu.get(port.output.name))
    finally:
        comp.fmu.start(t0, inputs, comp.initial_parameters)
    return float((ys[1] - ys[0]) / dx)


STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
"""FMI status codes by number."""


def save_fmu_states(ports, components, *, vessel: str, time: float) -> list[int]:
    """Save the FMU state of every component that can save it into its chunk-snapshot handle
    (``ports.comp_state[c, 1]``); returns the indices saved. An FMU that declares
    ``canGetAndSetFMUstate="false"`` is never asked. A failed call raises
    :class:`ComponentError` (naming ``vessel`` and ``time`` [s])."""
    saved = []
    for c, comp in enumerate(components):
        if not comp.fmu.can_state:
            continue
        st = fmi_get_state(int(ports.comp_version[c]), ports.comp_fn[c],
                           int(ports.comp_inst[c]), ports.comp_state[c, 1:2])
        _check(comp, st, "get FMU state", vessel, time)
        saved.append(c)
    return saved


def restore_fmu_states(ports, components, saved: list[int], *, vessel: str, time: float):
    """Set the FMU states saved by :func:`save_fmu_states` again (one rollback counted per
    component)."""
    for c in saved:
        st = fmi_set_state(int(ports.comp_version[c]), ports.comp_fn[c],
                           int(ports.comp_inst[c]), int(ports.comp_state[c, 1]))
        _check(components[c], st, "set FMU state", vessel, time)
        ports.comp_count[c, P.CNT_ROLLBACKS] += 1


def _check(comp, status, call, vessel, time):
    if status >= 2:
        raise ComponentError(
            f"FMU call '{call}' of component {comp.name!r} ({comp.fmu.path.name}) returned "
            f"{STATUS_NAMES[status]}", vessel=vessel, time=time,
            hint=f"FMU log: {comp.fmu.log_tail()}")
