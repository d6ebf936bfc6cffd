within Cosim.Organs;
model Splanchnic "Gut and spleen vascular beds: two arterial ports (superior mesenteric and splenic arteries) draining into the portal-vein inlet port"
  // Bed b (b = gut, fed by the superior mesenteric artery; spl = spleen (and stomach/pancreas), fed by the splenic artery):
  //   P_art = P_a_b + R_p_b Q_art                          (port: flow Q_art in, pressure P_art out, as Cosim.Terminals.RCR)
  //   C_a_b dP_a_b/dt = Q_art - (P_a_b - P_v_b)/((1 + dR_baro) R_a_b)   (arterial compliance, arteriolar/capillary
  //                                                    resistance; dR_baro: the baroreflex's relative change of the
  //                                                    arteriolar resistances, an input from Cosim.Organs.Heart's
  //                                                    dR_baro_spl; 0 = no reflex)
  //   C_v_b dP_v_b/dt = (P_a_b - P_v_b)/((1 + dR_baro) R_a_b) - (P_v_b - P_pv_in)/R_v_b + w_b dV_s/dt
  //                                                    (capillary/venous compliance, venous resistance)
  //   tau_V dV_s/dt = dV_baro - V_s   (unstressed volume moved into the stressed volume, following the
  //                                    baroreflex's input dV_baro (Heart's dV_baro_spl), shared by the veins as
  //                                    their compliances, w_b = C_v_b/(C_v_gut + C_v_spl); V_s = dV_baro = 0: no reflex)
  //   Q_pv_out = (P_v_gut - P_pv_in)/R_v_gut + (P_v_spl - P_pv_in)/R_v_spl  (port: pressure P_pv_in in, flow out into the portal vein)
  //   V_total = V_0_gut + C_a_gut P_a_gut + C_v_gut P_v_gut + V_0_spl + C_a_spl P_a_spl + C_v_spl P_v_spl - V_s
  //   (the veins' unstressed volume V_0_gut + V_0_spl - V_s: a volume moved stays in the compartment)
  // Defaults (healthy adult at rest, cardiac output 5 l/min; docs/organ-models.md, "Cosim.Organs.Splanchnic"):
  //   flows: gut 14 % (0.70 l/min), spleen 6 % (0.30 l/min) of the cardiac output: portal flow 1.0 l/min
  //   (ICRP Publication 89; portal flow 70-80 % of a total hepatic flow of 1-1.5 l/min, Lautt 2009);
  //   R_p + R_a = (92 mmHg - P_v_b)/Q, R_p = 0.1 (R_p + R_a), venous drop 2 mmHg into a portal pressure of 7.5 mmHg;
  //   venous compliances gut 25 ml/mmHg, spleen 5 ml/mmHg, unstressed volumes 450 ml and 120 ml: the gut and spleen
  //   hold about 0.85 l, with the liver about 1.2 l, 20-25 % of the blood volume (Greenway & Lautt 1986; Gelman 2008).
  import Cosim.Units;
  parameter Units.HydraulicResistance R_p_gut(min = 0) = 94280000.0 "Proximal arterial resistance of the gut (superior mesenteric) bed (0.707 mmHg.s/ml)";
  parameter Units.HydraulicCompliance C_a_gut(min = 0) = 6.301e-10 "Arterial compliance of the gut (superior mesenteric) bed (0.0840 ml/mmHg)";
  parameter Units.HydraulicResistance R_a_gut(min = 0) = 848500000.0 "Arteriolar and capillary resistance of the gut (superior mesenteric) bed (6.364 mmHg.s/ml)";
  parameter Units.HydraulicCompliance C_v_gut(min = 0) = 1.875e-07 "Capillary and venous compliance of the gut (superior mesenteric) bed (25 ml/mmHg)";
  parameter Units.HydraulicResistance R_v_gut(min = 0) = 22860000.0 "Venous resistance from the gut (superior mesenteric) bed into the portal vein (0.1714 mmHg.s/ml)";
  parameter Units.Volume V_0_gut(min = 0) = 0.00045 "Unstressed volume of the gut (superior mesenteric) bed (450 ml)";
  parameter Units.HydraulicResistance R_p_spl(min = 0) = 220000000.0 "Proximal arterial resistance of the spleen (splenic) bed (1.650 mmHg.s/ml)";
  parameter Units.HydraulicCompliance C_a_spl(min = 0) = 2.7e-10 "Arterial compliance of the spleen (splenic) bed (0.0360 ml/mmHg)";
  parameter Units.HydraulicResistance R_a_spl(min = 0) = 1980000000.0 "Arteriolar and capillary resistance of the spleen (splenic) bed (14.850 mmHg.s/ml)";
  parameter Units.HydraulicCompliance C_v_spl(min = 0) = 3.75e-08 "Capillary and venous compliance of the spleen (splenic) bed (5 ml/mmHg)";
  parameter Units.HydraulicResistance R_v_spl(min = 0) = 53330000.0 "Venous resistance from the spleen (splenic) bed into the portal vein (0.4000 mmHg.s/ml)";
  parameter Units.Volume V_0_spl(min = 0) = 0.00012 "Unstressed volume of the spleen (splenic) bed (120 ml)";
  parameter Units.Time tau_V(min = 0) = 5 "Time constant of the venous unstressed-volume response to dV_baro (as Cosim.Organs.SystemicBeds)";
  parameter Units.Volume V_s_0 = 0 "Initial unstressed volume moved into the stressed volume, V_s(0)";
  parameter Units.Pressure P_a_gut_0 = 10321.5 "Initial arterial pressure of the gut (superior mesenteric) bed";
  parameter Units.Pressure P_v_gut_0 = 1335.52 "Initial venous pressure of the gut (superior mesenteric) bed";
  parameter Units.Pressure P_a_spl_0 = 10312.1 "Initial arterial pressure of the spleen (splenic) bed";
  parameter Units.Pressure P_v_spl_0 = 1334.86 "Initial venous pressure of the spleen (splenic) bed";
  input Units.VolumeFlowRate Q_sma(start = 1.167e-05) "Inflow from the end of the 1-D superior mesenteric artery (positive into the bed)";
  input Units.VolumeFlowRate Q_spl(start = 5e-06) "Inflow from the end of the 1-D splenic artery (positive into the bed)";
  input Real dR_baro(unit = "1", start = 0) "Relative change of the arteriolar resistances R_a_gut, R_a_spl, which become (1 + dR_baro) R_a_b (the baroreflex output dR_baro_spl of Cosim.Organs.Heart; 0 = none)";
  input Units.Volume dV_baro(start = 0) "Unstressed volume of the splanchnic veins to be moved into their stressed volume (the baroreflex output dV_baro_spl of Cosim.Organs.Heart; 0 = none)";
  input Units.Pressure P_pv_in(start = 999.92) "Pressure at the inlet of the 1-D portal vein";
  output Units.Pressure P_sma "Pressure at the end of the superior mesenteric artery, P_a_gut + R_p_gut Q_sma";
  output Units.Pressure P_spl "Pressure at the end of the splenic artery, P_a_spl + R_p_spl Q_spl";
  output Units.VolumeFlowRate Q_pv_out "Flow out of the beds into the inlet of the 1-D portal vein (positive out of the beds)";
  output Units.Pressure P_a_gut(start = P_a_gut_0, fixed = true) "Arterial pressure of the gut (superior mesenteric) bed";
  output Units.Pressure P_v_gut(start = P_v_gut_0, fixed = true) "Capillary/venous pressure of the gut (superior mesenteric) bed";
  output Units.Pressure P_a_spl(start = P_a_spl_0, fixed = true) "Arterial pressure of the spleen (splenic) bed";
  output Units.Pressure P_v_spl(start = P_v_spl_0, fixed = true) "Capillary/venous pressure of the spleen (splenic) bed";
  output Units.Volume V_s(start = V_s_0, fixed = true) "Unstressed volume moved into the stressed volume of the splanchnic veins, tau_V dV_s/dt = dV_baro - V_s";
  output Units.VolumeFlowRate Q_gut "Flow from the gut bed into the portal vein";
  output Units.VolumeFlowRate Q_spleen "Flow from the splenic bed into the portal vein";
  output Units.Volume V_total "Blood volume of the gut and splenic beds";
  output Units.Volume V_port_pv(start = 0, fixed = true)
    "Volume through the port since the start (the integral of Q_pv_out; its change over a step is the step's exact mean flow times the step, for a conservative exchange) (portal-vein port, out of the beds)";
equation
  assert(R_p_gut >= 0 and R_a_gut > 0 and R_v_gut > 0 and C_a_gut > 0 and C_v_gut > 0, "the gut bed needs R_a_gut, R_v_gut, C_a_gut, C_v_gut > 0");
  assert(tau_V > 0, "tau_V must be positive (time constant of the venous unstressed volume)");
  assert(R_p_spl >= 0 and R_a_spl > 0 and R_v_spl > 0 and C_a_spl > 0 and C_v_spl > 0, "the splenic bed needs R_a_spl, R_v_spl, C_a_spl, C_v_spl > 0");
  P_sma = P_a_gut + R_p_gut*Q_sma;
  P_spl = P_a_spl + R_p_spl*Q_spl;
  der(P_a_gut) = (Q_sma - (P_a_gut - P_v_gut)/((1 + dR_baro)*R_a_gut))/C_a_gut;
  der(P_v_gut) = ((P_a_gut - P_v_gut)/((1 + dR_baro)*R_a_gut) - (P_v_gut - P_pv_in)/R_v_gut + C_v_gut/(C_v_gut + C_v_spl)*(dV_baro - V_s)/tau_V)/C_v_gut;
  der(P_a_spl) = (Q_spl - (P_a_spl - P_v_spl)/((1 + dR_baro)*R_a_spl))/C_a_spl;
  der(P_v_spl) = ((P_a_spl - P_v_spl)/((1 + dR_baro)*R_a_spl) - (P_v_spl - P_pv_in)/R_v_spl + C_v_spl/(C_v_gut + C_v_spl)*(dV_baro - V_s)/tau_V)/C_v_spl;
  der(V_s) = (dV_baro - V_s)/tau_V;
  Q_gut = (P_v_gut - P_pv_in)/R_v_gut;
  Q_spleen = (P_v_spl - P_pv_in)/R_v_spl;
  Q_pv_out = Q_gut + Q_spleen;
  V_total = V_0_gut + C_a_gut*P_a_gut + C_v_gut*P_v_gut + V_0_spl + C_a_spl*P_a_spl + C_v_spl*P_v_spl - V_s;
  der(V_port_pv) = Q_pv_out;
end Splanchnic;
