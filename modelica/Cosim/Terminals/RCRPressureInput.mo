within Cosim.Terminals;
model RCRPressureInput "Three-element Windkessel terminal, pressure in, flow out"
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
    "Initial capacitor pressure P_C(0)";
  input Units.Pressure P_in(start = 0)
    "Pressure at the vessel end (terminal inlet)";
  output Units.VolumeFlowRate Q_in
    "Inflow from the vessel end into the terminal, Q_in = (P_in - P_C)/R_p";
  Units.Pressure P_C(start = P_C_0, fixed = true)
    "Pressure across the capacitor";
equation
  assert(R_p > 0, "R_p must be positive (proximal resistance; the pressure-input form divides by it)");
  assert(R_d > 0, "R_d must be positive (distal resistance)");
  assert(C > 0, "C must be positive (compliance)");
  Q_in = (P_in - P_C)/R_p;
  der(P_C) = ((P_in - P_C)/R_p - (P_C - P_out)/R_d)/C;
end RCRPressureInput;
