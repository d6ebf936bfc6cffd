import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class ThirdPartyRCR(Fmi2Slave):
    author = "cosim tests"
    description = "An RCR terminal written with pythonfmu: flow in, pressure out"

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
        for name in ("R_p", "R_d", "C", "P_out", "P_C_start"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.register_variable(Real("Q_in", causality=Fmi2Causality.input))
        self.register_variable(Real("P_in", causality=Fmi2Causality.output))
        self.register_variable(Real("P_C", causality=Fmi2Causality.local))

    def exit_initialization_mode(self):
        self.P_C = self.P_C_start
        self.P_in = self.P_C + self.R_p * self.Q_in

    def do_step(self, current_time, step_size):
        # exact for the input held over the step
        e = math.exp(-step_size / (self.R_d * self.C))
        target = self.P_out + self.Q_in * self.R_d
        self.P_C = target + (self.P_C - target) * e
        self.P_in = self.P_C + self.R_p * self.Q_in
        return True
