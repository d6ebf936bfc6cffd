within Cosim.Terminals;
model Resistance "Purely resistive terminal, flow in, pressure out"
  import Cosim.Units;
  parameter Units.HydraulicResistance R(min = 0) = 1.0e8
    "Terminal resistance";
  parameter Units.Pressure P_out = 0
    "Outflow pressure downstream of R";
  input Units.VolumeFlowRate Q_in(start = 0)
    "Inflow from the vessel end into the terminal";
  output Units.Pressure P_in
    "Pressure at the vessel end, P_in = P_out + R Q_in";
equation
  P_in = P_out + R*Q_in;
end Resistance;
