import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status


class FailingRCR(Fmi2Slave):
    """An RCR that refuses to step past t_fail (its do_step returns False), with an Integer
    output and a discrete output, for the bad-input tests."""

    author = "cosim tests"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.R_p = 2.4875e8
        self.R_d = 1.8697e9
        self.C = 1.7529e-10
        self.t_fail = 0.05
        self.Q_in = 0.0
        self.P_in = 0.0
        self.P_C = 0.0
        self.beats = 0
        self.P_sampled = 0.0
        for name in ("R_p", "R_d", "C", "t_fail"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.register_variable(Real("Q_in", causality=Fmi2Causality.input))
        self.register_variable(Real("P_in", causality=Fmi2Causality.output))
        self.register_variable(Real("P_C", causality=Fmi2Causality.local))
        self.register_variable(Integer("beats", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Real("P_sampled", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.discrete))

    def exit_initialization_mode(self):
        self.P_in = self.P_C + self.R_p * self.Q_in

    def do_step(self, current_time, step_size):
        if current_time + step_size > self.t_fail:
            self.log(f"FailingRCR: cannot step past t_fail = {self.t_fail} s", Fmi2Status.error)
            return False
        e = math.exp(-step_size / (self.R_d * self.C))
        target = self.Q_in * self.R_d
        self.P_C = target + (self.P_C - target) * e
        self.P_in = self.P_C + self.R_p * self.Q_in
        return True
