import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class StatelessRCR(Fmi2Slave):
    """An RCR terminal (flow in, pressure out) built without --handle-state, so that it declares
    canGetAndSetFMUstate="false"; it counts the FMU-state calls it gets anyway in the Integer
    output ``state_calls`` (a master must never make them)."""

    author = "cosim tests"
    description = "An RCR terminal that cannot save its state and counts state calls"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.R_p = 1e7
        self.R_d = 1e8
        self.C = 1e-9
        self.P_out = 0.0
        self.P_C_start = 0.0
        self.Q_in = 0.0
        self.P_in = 0.0
        self.P_C = 0.0
        self.state_calls = 0
        for name in ("R_p", "R_d", "C", "P_out", "P_C_start"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.register_variable(Real("Q_in", causality=Fmi2Causality.input))
        self.register_variable(Real("P_in", causality=Fmi2Causality.output))
        self.register_variable(Real("P_C", causality=Fmi2Causality.local))
        self.register_variable(Integer("state_calls", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete))

    def exit_initialization_mode(self):
        self.P_C = self.P_C_start
        self.P_in = self.P_C + self.R_p * self.Q_in

    def do_step(self, current_time, step_size):
        e = math.exp(-step_size / (self.R_d * self.C))
        target = self.P_out + self.Q_in * self.R_d
        self.P_C = target + (self.P_C - target) * e
        self.P_in = self.P_C + self.R_p * self.Q_in
        return True

    def _get_fmu_state(self):
        self.state_calls += 1
        return super()._get_fmu_state()

    def _set_fmu_state(self, state):
        calls = self.state_calls
        super()._set_fmu_state(state)
        self.state_calls = calls + 1
