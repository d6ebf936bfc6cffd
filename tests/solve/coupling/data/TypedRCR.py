import math
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String


class TypedRCR(Fmi2Slave):
    """An RCR terminal (flow in, pressure out) with inputs that are not Real: ``n_parallel``
    (Integer) identical proximal resistances in parallel, ``bypass`` (Boolean) shorts them, and
    ``mode`` (String) must read "windkessel" (else doStep fails)."""

    author = "cosim tests"
    description = "An RCR terminal with Integer, Boolean and String inputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.R_p = 1e7
        self.R_d = 1e8
        self.C = 1e-9
        self.P_out = 0.0
        self.Q_in = 0.0
        self.P_in = 0.0
        self.P_C = 0.0
        self.n_parallel = 1
        self.bypass = False
        self.mode = "none"
        for name in ("R_p", "R_d", "C", "P_out"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.register_variable(Real("Q_in", causality=Fmi2Causality.input))
        self.register_variable(Integer("n_parallel", causality=Fmi2Causality.input,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("bypass", causality=Fmi2Causality.input,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(String("mode", causality=Fmi2Causality.input,
                                      variability=Fmi2Variability.discrete))
        self.register_variable(Real("P_in", causality=Fmi2Causality.output))
        self.register_variable(Real("P_C", causality=Fmi2Causality.local))

    def _proximal(self):
        return 0.0 if self.bypass else self.R_p / self.n_parallel

    def exit_initialization_mode(self):
        self.P_in = self.P_C + self._proximal() * self.Q_in

    def do_step(self, current_time, step_size):
        if self.mode != "windkessel" or self.n_parallel < 1:
            return False
        e = math.exp(-step_size / (self.R_d * self.C))
        target = self.P_out + self.Q_in * self.R_d
        self.P_C = target + (self.P_C - target) * e
        self.P_in = self.P_C + self._proximal() * self.Q_in
        return True
