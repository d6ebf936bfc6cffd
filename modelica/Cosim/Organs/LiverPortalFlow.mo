within Cosim.Organs;
model LiverPortalFlow "Three-lobe liver fed by a portal FLOW (portal pressure an output), with optional hepatic arterial buffer response and recruitable portal resistance"
  // The lobes of Cosim.Organs.Liver (paper: 'Modeling a liver'), with the portal-vein port turned
  // round: the portal flow Q_pv is an input (the gut delivers it), the portal pressure P_pv an output.
  // Lobe i (i = 1, 2, 3), w_i = M_i/M:
  //   portal conductance   G_pv,i = w_i c_i/R_pv
  //   recruitment, law_rec = 2 (the default; one-sided, the whole distending pressure filtered):
  //                        tau_rec dP_d,i/dt = P_t,i + beta_rec (P_pv - P_t,i) - P_d,i
  //                        (the distending pressure of the bed, lobe pressure and portal pressure
  //                        weighted, low-pass filtered: the beat's pulsation averaged out, explicit)
  //                        s_i = max(alpha_rec (P_d,i - P_t_ref), 0)
  //                        c_i = 1 + (c_max - 1) s_i^2/(1 + s_i^2)
  //                        (c_i = 1 at and below the reference distending pressure P_t_ref: no
  //                        derecruitment; above it a smooth (C1: dc/dP_d = 0 at P_t_ref from both
  //                        sides) monotone rise to the ceiling c_max of a fully recruited and dilated
  //                        sinusoidal bed, half of it at P_d,i = P_t_ref + 1/alpha_rec; alpha_rec = 0: c_i = 1)
  //   recruitment, law_rec = 1 (the previous law, kept reachable):
  //                        c_i = 1 + d_i/sqrt(1 + (k_sat d_i)^2),
  //                        d_i = (1 + alpha_rec (P_s,i - P_t_ref))^4 - 1,
  //                        P_s,i = P_t,i + beta_rec (P_rec - P_t,i)   (only the portal pressure filtered)
  //   recruiting pressure  tau_rec dP_rec/dt = P_pv - P_rec   (the portal pressure, low-pass filtered)
  //                        (law 1 is the distensible-vessel law of Linehan et al. 1992, 1 + d_i, capped
  //                        smoothly at c_max = 1 + 1/k_sat; k_sat = 0 and beta_rec = 0: Linehan's law of
  //                        the lobe pressure; it derecruits below P_t_ref and is not monotone where
  //                        1 + alpha_rec (P_s,i - P_t_ref) < 0)
  //   portal pressure      P_pv = (Q_pv + sum_i G_pv,i P_t,i) / sum_i G_pv,i   (from sum_i Q_pv,i = Q_pv)
  //   HABR factor          h = 2/(1 + exp(k_habr (Q_pv/M - q_pv_ref)/q_pv_ref))   (h = 1 when k_habr = 0)
  //   lobe flows           Q_a,i = w_i h (P_a - P_t,i)/R_ha,  Q_pv,i = G_pv,i (P_pv - P_t,i),  Q_v,i = w_i (P_t,i - P_v)/R_l
  //   lobe pressures       dP_t,i/dt = (h (P_a - P_t,i)/R_ha + c_i (P_pv - P_t,i)/R_pv - (P_t,i - P_v)/R_l)/(C_l M)
  //                        (C_l M_i dP_t,i/dt = Q_a,i + Q_pv,i - Q_v,i divided by C_l M_i, as in Cosim.Organs.Liver)
  //   volume               V_total = sum_i M_i (v_0 + C_l P_t,i)
  // With k_habr = 0 and alpha_rec = 0 (either law) the model is Cosim.Organs.Liver driven by the P_pv it outputs
  // (tested to round-off: tests/lumped/test_liver_portal_flow.py).
  // HABR: the hepatic-artery conductance falls when the portal flow per unit liver mass rises above
  // q_pv_ref and rises when it falls (Lautt 1985; Eipel et al. 2010, World J Gastroenterol 16:6046).
  // Near q_pv_ref the buffer capacity -dQ_a/dQ_pv (at constant pressures) is k_habr Q_a/(2 Q_pv):
  // Lautt's 25-60 % with Q_pv = 3 Q_a is k_habr = 1.5 ... 3.6.
  import Cosim.Units;
  parameter Units.HydraulicResistance R_ha(min = 0) = 1.8304e9
    "Total resistance of the hepatic-artery (HA) tree at h = 1; lobe i has R_ha*M/(M_i h)";
  parameter Units.HydraulicResistance R_pv(min = 0) = 2.346666666666667e7
    "Total resistance of the portal-vein (PV) tree at c_i = 1; lobe i has R_pv*M/(M_i c_i)";
  parameter Units.HydraulicResistance R_l(min = 0) = 4.4e6
    "Total resistance of the hepatic-vein (HV) tree; lobe i has R_l*M/M_i";
  parameter Units.SpecificCompliance C_l(min = 0) = 7.5e-9
    "Compliance per unit liver mass; lobe i has C_l*M_i, the whole liver C_l*M";
  parameter Units.SpecificVolume v_0(min = 0) = 2.5e-4
    "Unstressed blood volume per unit liver mass (0.25 ml/g; liver blood volume 25-30 ml/100 g, Lautt 2009)";
  parameter Units.Mass M(min = 0) = 1.5
    "Total liver mass, must equal M_1 + M_2 + M_3";
  parameter Units.Mass M_1(min = 0) = 0.9
    "Mass of lobe 1 (0 = resected lobe)";
  parameter Units.Mass M_2(min = 0) = 0.45
    "Mass of lobe 2 (0 = resected lobe)";
  parameter Units.Mass M_3(min = 0) = 0.15
    "Mass of lobe 3 (0 = resected lobe)";
  parameter Real k_habr(unit = "1", min = 0) = 0
    "Gain of the hepatic arterial buffer response (0 = off; buffer capacity k_habr Q_a/(2 Q_pv) at q_pv_ref)";
  parameter Units.SpecificVolumeFlowRate q_pv_ref(min = 0) = 1.25e-5
    "Reference portal flow per unit liver mass, at which the HABR factor is 1 (0.75 l/min/kg: 1.125 l/min into 1.5 kg)";
  parameter Real law_rec(unit = "1", min = 1, max = 2) = 2
    "Recruitment law: 2 = one-sided, c_i = 1 + (c_max - 1) s_i^2/(1 + s_i^2) of the filtered distending pressure P_d,i; 1 = the previous law, Linehan's (1 + alpha_rec (P_s,i - P_t_ref))^4 capped by k_sat";
  parameter Units.InversePressure alpha_rec(min = 0) = 0
    "Steepness of the recruitment (0 = off). law_rec = 2: s_i = alpha_rec (P_d,i - P_t_ref), half the rise to c_max at 1/alpha_rec above P_t_ref; law_rec = 1: Linehan's distensibility (1.5e-4 1/Pa = 0.02 1/mmHg, Linehan et al. 1992)";
  parameter Real c_max(unit = "1", min = 1) = 3
    "law_rec = 2: ceiling of the portal conductance factor, a fully recruited and dilated bed (1 = no recruitment)";
  parameter Real k_sat(unit = "1", min = 0) = 0
    "law_rec = 1: saturation of the recruitment, the conductance factor tends to 1 + 1/k_sat (0 = no ceiling: Linehan's law)";
  parameter Real beta_rec(unit = "1", min = 0, max = 1) = 0
    "Weight of the portal pressure in the distending pressure: law_rec = 2, P_t,i + beta_rec (P_pv - P_t,i) (filtered: P_d,i); law_rec = 1, P_s,i = P_t,i + beta_rec (P_rec - P_t,i) (0 = the lobe pressure)";
  parameter Units.Time tau_rec(min = 0) = 1
    "Time constant of the low-pass filters of the recruitment, P_d,i (law_rec = 2) and P_rec (law_rec = 1)";
  parameter Units.Pressure P_rec_0 = 1040
    "Initial filtered portal pressure, P_rec(0)";
  parameter Units.Pressure P_d_1_0 = 560
    "Initial filtered distending pressure of lobe 1, P_d,1(0)";
  parameter Units.Pressure P_d_2_0 = 560
    "Initial filtered distending pressure of lobe 2, P_d,2(0)";
  parameter Units.Pressure P_d_3_0 = 560
    "Initial filtered distending pressure of lobe 3, P_d,3(0)";
  parameter Units.Pressure P_t_ref = 560
    "Reference distending pressure: the portal resistance is R_pv at (law_rec = 1) or at and below it (law_rec = 2)";
  parameter Units.Pressure P_t_1_0 = 655.743
    "Initial pressure of lobe 1, P_t,1(0)";
  parameter Units.Pressure P_t_2_0 = 655.743
    "Initial pressure of lobe 2, P_t,2(0)";
  parameter Units.Pressure P_t_3_0 = 655.743
    "Initial pressure of lobe 3, P_t,3(0)";
  input Units.Pressure P_a(start = 12000)
    "Hepatic-artery inlet pressure (the end of the 1-D hepatic artery)";
  input Units.VolumeFlowRate Q_pv(start = 1.875e-5)
    "Portal-vein inflow (from the end of the 1-D portal vein, positive into the liver)";
  input Units.Pressure P_v(start = 450)
    "Hepatic-vein outlet pressure (the inlet of the 1-D hepatic vein / inferior vena cava)";
  output Units.Pressure P_t_1(start = P_t_1_0, fixed = true)
    "Tissue pressure of lobe 1, P_t,1";
  output Units.Pressure P_t_2(start = P_t_2_0, fixed = true)
    "Tissue pressure of lobe 2, P_t,2";
  output Units.Pressure P_t_3(start = P_t_3_0, fixed = true)
    "Tissue pressure of lobe 3, P_t,3";
  output Units.Pressure P_rec(start = P_rec_0, fixed = true)
    "Low-pass filtered portal pressure, tau_rec dP_rec/dt = P_pv - P_rec";
  output Units.Pressure P_d_1(start = P_d_1_0, fixed = true)
    "Filtered distending pressure of lobe 1, tau_rec dP_d,1/dt = P_t,1 + beta_rec (P_pv - P_t,1) - P_d,1";
  output Units.Pressure P_d_2(start = P_d_2_0, fixed = true)
    "Filtered distending pressure of lobe 2, tau_rec dP_d,2/dt = P_t,2 + beta_rec (P_pv - P_t,2) - P_d,2";
  output Units.Pressure P_d_3(start = P_d_3_0, fixed = true)
    "Filtered distending pressure of lobe 3, tau_rec dP_d,3/dt = P_t,3 + beta_rec (P_pv - P_t,3) - P_d,3";
  output Units.Pressure P_pv "Portal-vein pressure at the liver inlet, P_pv = (Q_pv + sum_i G_pv,i P_t,i)/sum_i G_pv,i";
  output Units.VolumeFlowRate Q_a_1 "Hepatic-artery flow into lobe 1, Q_a,1";
  output Units.VolumeFlowRate Q_a_2 "Hepatic-artery flow into lobe 2, Q_a,2";
  output Units.VolumeFlowRate Q_a_3 "Hepatic-artery flow into lobe 3, Q_a,3";
  output Units.VolumeFlowRate Q_pv_1 "Portal-vein flow into lobe 1, Q_pv,1";
  output Units.VolumeFlowRate Q_pv_2 "Portal-vein flow into lobe 2, Q_pv,2";
  output Units.VolumeFlowRate Q_pv_3 "Portal-vein flow into lobe 3, Q_pv,3";
  output Units.VolumeFlowRate Q_v_1 "Hepatic-vein flow out of lobe 1, Q_v,1";
  output Units.VolumeFlowRate Q_v_2 "Hepatic-vein flow out of lobe 2, Q_v,2";
  output Units.VolumeFlowRate Q_v_3 "Hepatic-vein flow out of lobe 3, Q_v,3";
  output Units.VolumeFlowRate Q_a "Total hepatic-artery inflow, Q_a = sum_i Q_a,i (positive into the liver)";
  output Units.VolumeFlowRate Q_v "Total hepatic-vein outflow, Q_v = sum_i Q_v,i (positive out of the liver into the hepatic vein)";
  output Units.SpecificVolumeFlowRate q_pv "Portal flow per unit liver mass, Q_pv/M";
  output Real h_habr(unit = "1") "Hepatic arterial buffer factor h (1 = no buffer response)";
  output Real c_1(unit = "1") "Portal conductance factor c_1 of lobe 1 (1 = no recruitment)";
  output Real c_2(unit = "1") "Portal conductance factor c_2 of lobe 2 (1 = no recruitment)";
  output Real c_3(unit = "1") "Portal conductance factor c_3 of lobe 3 (1 = no recruitment)";
  output Units.Volume V_total "Blood volume of the liver, sum_i M_i (v_0 + C_l P_t,i)";
  Real d_1(unit = "1") "law_rec = 1: conductance change of lobe 1 under Linehan's law, (1 + alpha_rec (P_s,1 - P_t_ref))^4 - 1";
  Real s_1(unit = "1") "law_rec = 2: relative excess distending pressure of lobe 1, max(alpha_rec (P_d,1 - P_t_ref), 0)";
  Real d_2(unit = "1") "law_rec = 1: conductance change of lobe 2 under Linehan's law, (1 + alpha_rec (P_s,2 - P_t_ref))^4 - 1";
  Real s_2(unit = "1") "law_rec = 2: relative excess distending pressure of lobe 2, max(alpha_rec (P_d,2 - P_t_ref), 0)";
  Real d_3(unit = "1") "law_rec = 1: conductance change of lobe 3 under Linehan's law, (1 + alpha_rec (P_s,3 - P_t_ref))^4 - 1";
  Real s_3(unit = "1") "law_rec = 2: relative excess distending pressure of lobe 3, max(alpha_rec (P_d,3 - P_t_ref), 0)";
  Units.HydraulicConductance G_pv_1 "Portal conductance of lobe 1, (M_1/M) c_1/R_pv";
  Units.HydraulicConductance G_pv_2 "Portal conductance of lobe 2, (M_2/M) c_2/R_pv";
  Units.HydraulicConductance G_pv_3 "Portal conductance of lobe 3, (M_3/M) c_3/R_pv";
  output Units.Volume V_port_a(start = 0, fixed = true)
    "Volume through the port since the start (the integral of Q_a; its change over a step is the step's exact mean flow times the step, for a conservative exchange) (hepatic-artery port, into the liver)";
  output Units.Volume V_port_v(start = 0, fixed = true)
    "Volume through the port since the start (the integral of Q_v; its change over a step is the step's exact mean flow times the step, for a conservative exchange) (hepatic-vein port, out of the liver)";
equation
  assert(R_ha > 0, "R_ha must be positive (hepatic-artery resistance)");
  assert(R_pv > 0, "R_pv must be positive (portal-vein resistance)");
  assert(R_l > 0, "R_l must be positive (hepatic-vein resistance)");
  assert(C_l > 0, "C_l must be positive (specific liver compliance)");
  assert(M > 0, "M must be positive (total liver mass)");
  assert(abs(M_1 + M_2 + M_3 - M) <= 1e-9*M, "M_1 + M_2 + M_3 must equal M (lobe masses do not sum to the total liver mass)");
  assert(tau_rec > 0, "tau_rec must be positive (time constant of the recruiting pressure)");
  assert((law_rec - 1)*(law_rec - 2) == 0, "law_rec must be 1 (the previous law) or 2 (the one-sided law)");
  assert(c_max >= 1, "c_max must be at least 1 (ceiling of the portal conductance factor)");
  assert(q_pv_ref > 0, "q_pv_ref must be positive (reference portal flow per unit mass)");
  d_1 = (1 + alpha_rec*(P_t_1 + beta_rec*(P_rec - P_t_1) - P_t_ref))^4 - 1;
  s_1 = (alpha_rec*(P_d_1 - P_t_ref) + abs(alpha_rec*(P_d_1 - P_t_ref)))/2;
  c_1 = if law_rec < 1.5 then 1 + d_1/sqrt(1 + (k_sat*d_1)^2) else 1 + (c_max - 1)*s_1^2/(1 + s_1^2);
  d_2 = (1 + alpha_rec*(P_t_2 + beta_rec*(P_rec - P_t_2) - P_t_ref))^4 - 1;
  s_2 = (alpha_rec*(P_d_2 - P_t_ref) + abs(alpha_rec*(P_d_2 - P_t_ref)))/2;
  c_2 = if law_rec < 1.5 then 1 + d_2/sqrt(1 + (k_sat*d_2)^2) else 1 + (c_max - 1)*s_2^2/(1 + s_2^2);
  d_3 = (1 + alpha_rec*(P_t_3 + beta_rec*(P_rec - P_t_3) - P_t_ref))^4 - 1;
  s_3 = (alpha_rec*(P_d_3 - P_t_ref) + abs(alpha_rec*(P_d_3 - P_t_ref)))/2;
  c_3 = if law_rec < 1.5 then 1 + d_3/sqrt(1 + (k_sat*d_3)^2) else 1 + (c_max - 1)*s_3^2/(1 + s_3^2);
  G_pv_1 = M_1/M*c_1/R_pv;
  G_pv_2 = M_2/M*c_2/R_pv;
  G_pv_3 = M_3/M*c_3/R_pv;
  P_pv = (Q_pv + G_pv_1*P_t_1 + G_pv_2*P_t_2 + G_pv_3*P_t_3)/(G_pv_1 + G_pv_2 + G_pv_3);
  q_pv = Q_pv/M;
  h_habr = 2/(1 + exp(k_habr*(q_pv - q_pv_ref)/q_pv_ref));
  Q_a_1 = M_1/M*h_habr*(P_a - P_t_1)/R_ha;
  Q_a_2 = M_2/M*h_habr*(P_a - P_t_2)/R_ha;
  Q_a_3 = M_3/M*h_habr*(P_a - P_t_3)/R_ha;
  Q_pv_1 = G_pv_1*(P_pv - P_t_1);
  Q_pv_2 = G_pv_2*(P_pv - P_t_2);
  Q_pv_3 = G_pv_3*(P_pv - P_t_3);
  Q_v_1 = M_1/M*(P_t_1 - P_v)/R_l;
  Q_v_2 = M_2/M*(P_t_2 - P_v)/R_l;
  Q_v_3 = M_3/M*(P_t_3 - P_v)/R_l;
  der(P_t_1) = (h_habr*(P_a - P_t_1)/R_ha + c_1*(P_pv - P_t_1)/R_pv - (P_t_1 - P_v)/R_l)/(C_l*M);
  der(P_t_2) = (h_habr*(P_a - P_t_2)/R_ha + c_2*(P_pv - P_t_2)/R_pv - (P_t_2 - P_v)/R_l)/(C_l*M);
  der(P_t_3) = (h_habr*(P_a - P_t_3)/R_ha + c_3*(P_pv - P_t_3)/R_pv - (P_t_3 - P_v)/R_l)/(C_l*M);
  Q_a = Q_a_1 + Q_a_2 + Q_a_3;
  Q_v = Q_v_1 + Q_v_2 + Q_v_3;
  V_total = M_1*(v_0 + C_l*P_t_1) + M_2*(v_0 + C_l*P_t_2) + M_3*(v_0 + C_l*P_t_3);
  der(P_rec) = (P_pv - P_rec)/tau_rec;
  der(P_d_1) = (P_t_1 + beta_rec*(P_pv - P_t_1) - P_d_1)/tau_rec;
  der(P_d_2) = (P_t_2 + beta_rec*(P_pv - P_t_2) - P_d_2)/tau_rec;
  der(P_d_3) = (P_t_3 + beta_rec*(P_pv - P_t_3) - P_d_3)/tau_rec;
  der(V_port_a) = Q_a;
  der(V_port_v) = Q_v;
end LiverPortalFlow;
