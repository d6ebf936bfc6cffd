within Cosim.Terminals;
model RCR "Three-element Windkessel terminal, flow in, pressure out (paper: 'Coupling an RCR circuit')"
  import Cosim.Units;
  parameter Units.HydraulicResistance R_p(min = 0) = 1.0e7
    "Proximal (near-end) resistance, between the vessel end and the capacitor";
  parameter Units.HydraulicResistance R_d(min = 0) = 1.0e8
    "Distal (remote) resistance, between the capacitor and the outflow pressure";
  parameter Units.HydraulicCompliance C(min = 0) = 1.0e-9
    "Compliance (capacitance) of the peripheral bed";
  parameter Units.Pressure P_out = 0
    "Outflow (venous) pressure downstream of R_d";
  parameter Units.Pressure P_C_0 = 0
    "Initial capacitor pressure P_C(0) (the paper's P_C^0 = 0, ERRATA item 8)";
  input Units.VolumeFlowRate Q_in(start = 0)
    "Inflow from the vessel end into the terminal";
  output Units.Pressure P_in
    "Pressure at the vessel end (terminal inlet), P_in = P_C + R_p Q_in";
  Units.Pressure P_C(start = P_C_0, fixed = true)
    "Pressure across the capacitor";
equation
  assert(R_d > 0, "R_d must be positive (distal resistance)");
  assert(C > 0, "C must be positive (compliance)");
  // C dP_C/dt = Q_in - (P_C - P_out)/R_d, written as der(x) = f for the Base Modelica route
  der(P_C) = (Q_in - (P_C - P_out)/R_d)/C;
  P_in = P_C + R_p*Q_in;
  annotation(Documentation(info="<html><p>
C dP_C/dt = Q_in - (P_C - P_out)/R_d,  P_in = P_C + R_p Q_in.
The paper integrates this with explicit Euler (eq:RCR_PC); the FMUs built from this
model use an exact/L-stable integrator instead (see docs/organ-models.md).
</p></html>"));
end RCR;
