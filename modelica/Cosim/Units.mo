within Cosim;
package Units "SI types used by the 0-D models (a dependency-free subset of Modelica.Units.SI)"
  type Pressure = Real(final quantity = "Pressure", final unit = "Pa", displayUnit = "mmHg")
    "Absolute or gauge pressure [Pa]";
  type VolumeFlowRate = Real(final quantity = "VolumeFlowRate", final unit = "m3/s")
    "Volume flow rate [m3/s]";
  type HydraulicResistance = Real(final quantity = "HydraulicResistance", final unit = "Pa.s/m3")
    "Hydraulic resistance, pressure drop per flow [Pa.s/m3]";
  type HydraulicCompliance = Real(final quantity = "HydraulicCompliance", final unit = "m3/Pa")
    "Hydraulic compliance (capacitance), volume per pressure [m3/Pa]";
  type SpecificCompliance = Real(final quantity = "SpecificHydraulicCompliance", final unit = "m3/(Pa.kg)")
    "Hydraulic compliance per unit tissue mass [m3/(Pa.kg)]";
  type Mass = Real(final quantity = "Mass", final unit = "kg", min = 0) "Mass [kg]";
end Units;
