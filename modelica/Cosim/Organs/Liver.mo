within Cosim.Organs;
model Liver "Three-lobe liver: parallel RC circuits fed by the hepatic artery and portal vein (paper: 'Modeling a liver')"
  import Cosim.Units;
  // The defaults are the physiological set (Cosim.ParameterSets.LiverPhysiological): see that model for their derivation.
  parameter Units.HydraulicResistance R_ha(min = 0) = 1.8304e9
    "Total resistance of the hepatic-artery (HA) tree; lobe i has R_ha*M/M_i (eq:liver_system_1)";
  parameter Units.HydraulicResistance R_pv(min = 0) = 2.346666666666667e7
    "Total resistance of the portal-vein (PV) tree; lobe i has R_pv*M/M_i (eq:liver_system_2)";
  parameter Units.HydraulicResistance R_l(min = 0) = 4.4e6
    "Total resistance of the hepatic-vein (HV) tree; lobe i has R_l*M/M_i (eq:liver_system_3)";
  parameter Units.SpecificCompliance C_l(min = 0) = 7.5e-9
    "Compliance per unit liver mass; lobe i has C_l*M_i, the whole liver C_l*M (eq:liver_system_4, ERRATA item 9)";
  parameter Units.Mass M(min = 0) = 1.5
    "Total liver mass, must equal M_1 + M_2 + M_3";
  parameter Units.Mass M_1(min = 0) = 0.9
    "Mass of lobe 1 (0 = resected lobe)";
  parameter Units.Mass M_2(min = 0) = 0.45
    "Mass of lobe 2 (0 = resected lobe)";
  parameter Units.Mass M_3(min = 0) = 0.15
    "Mass of lobe 3 (0 = resected lobe)";
  parameter Units.Pressure P_t_1_0 = 560
    "Initial pressure of lobe 1, P_t,1(0)";
  parameter Units.Pressure P_t_2_0 = 560
    "Initial pressure of lobe 2, P_t,2(0)";
  parameter Units.Pressure P_t_3_0 = 560
    "Initial pressure of lobe 3, P_t,3(0)";
  input Units.Pressure P_a(start = 12000)
    "Hepatic-artery inlet pressure";
  input Units.Pressure P_pv(start = 1000)
    "Portal-vein inlet pressure";
  input Units.Pressure P_v(start = 450)
    "Hepatic-vein outlet pressure (inferior vena cava side)";
  output Units.Pressure P_t_1(start = P_t_1_0, fixed = true)
    "Tissue pressure of lobe 1, P_t,1";
  output Units.Pressure P_t_2(start = P_t_2_0, fixed = true)
    "Tissue pressure of lobe 2, P_t,2";
  output Units.Pressure P_t_3(start = P_t_3_0, fixed = true)
    "Tissue pressure of lobe 3, P_t,3";
  output Units.VolumeFlowRate Q_a_1 "Hepatic-artery flow into lobe 1, Q_a,1";
  output Units.VolumeFlowRate Q_a_2 "Hepatic-artery flow into lobe 2, Q_a,2";
  output Units.VolumeFlowRate Q_a_3 "Hepatic-artery flow into lobe 3, Q_a,3";
  output Units.VolumeFlowRate Q_pv_1 "Portal-vein flow into lobe 1, Q_pv,1";
  output Units.VolumeFlowRate Q_pv_2 "Portal-vein flow into lobe 2, Q_pv,2";
  output Units.VolumeFlowRate Q_pv_3 "Portal-vein flow into lobe 3, Q_pv,3";
  output Units.VolumeFlowRate Q_v_1 "Hepatic-vein flow out of lobe 1, Q_v,1";
  output Units.VolumeFlowRate Q_v_2 "Hepatic-vein flow out of lobe 2, Q_v,2";
  output Units.VolumeFlowRate Q_v_3 "Hepatic-vein flow out of lobe 3, Q_v,3";
  output Units.VolumeFlowRate Q_a "Total hepatic-artery inflow, Q_a = sum_i Q_a,i";
  output Units.VolumeFlowRate Q_pv "Total portal-vein inflow, Q_pv = sum_i Q_pv,i";
  output Units.VolumeFlowRate Q_v "Total hepatic-vein outflow, Q_v = sum_i Q_v,i";
equation
  assert(R_ha > 0, "R_ha must be positive (hepatic-artery resistance)");
  assert(R_pv > 0, "R_pv must be positive (portal-vein resistance)");
  assert(R_l > 0, "R_l must be positive (hepatic-vein resistance)");
  assert(C_l > 0, "C_l must be positive (specific liver compliance)");
  assert(M > 0, "M must be positive (total liver mass)");
  assert(abs(M_1 + M_2 + M_3 - M) <= 1e-9*M, "M_1 + M_2 + M_3 must equal M (lobe masses do not sum to the total liver mass)");
  // eq:liver_system_1..3 solved for the lobe flows
  Q_a_1 = M_1/M*(P_a - P_t_1)/R_ha;
  Q_a_2 = M_2/M*(P_a - P_t_2)/R_ha;
  Q_a_3 = M_3/M*(P_a - P_t_3)/R_ha;
  Q_pv_1 = M_1/M*(P_pv - P_t_1)/R_pv;
  Q_pv_2 = M_2/M*(P_pv - P_t_2)/R_pv;
  Q_pv_3 = M_3/M*(P_pv - P_t_3)/R_pv;
  Q_v_1 = M_1/M*(P_t_1 - P_v)/R_l;
  Q_v_2 = M_2/M*(P_t_2 - P_v)/R_l;
  Q_v_3 = M_3/M*(P_t_3 - P_v)/R_l;
  // eq:liver_system_4, C_l M_i dP_t,i/dt = Q_a,i + Q_pv,i - Q_v,i, divided by C_l M_i:
  // the factor M_i/M of the lobe flows cancels, so the form below also holds for a
  // resected lobe (M_i = 0), whose flows are then zero (ERRATA item 9).
  der(P_t_1) = ((P_a - P_t_1)/R_ha + (P_pv - P_t_1)/R_pv - (P_t_1 - P_v)/R_l)/(C_l*M);
  der(P_t_2) = ((P_a - P_t_2)/R_ha + (P_pv - P_t_2)/R_pv - (P_t_2 - P_v)/R_l)/(C_l*M);
  der(P_t_3) = ((P_a - P_t_3)/R_ha + (P_pv - P_t_3)/R_pv - (P_t_3 - P_v)/R_l)/(C_l*M);
  Q_a = Q_a_1 + Q_a_2 + Q_a_3;
  Q_pv = Q_pv_1 + Q_pv_2 + Q_pv_3;
  Q_v = Q_v_1 + Q_v_2 + Q_v_3;
end Liver;
